# The pick-and-place scene: the drinking scene (drinking.dmd.yaml) and a glass on the table,
# the object the pick_place diagram moves. (The drinking tasks' scenes leave it out: nothing
# of theirs touches it, and its 6 DoF and resting contact cost ~9 % of a drinking trial.)
directives:
- add_directives:
    file: package://assistive_drake/drinking.dmd.yaml
- add_model:
    name: glass
    file: package://assistive_drake/glass.sdf
    default_free_body_pose:
      glass_link:
        base_frame: table::top_center
        translation: [-0.40, -0.05, 0.0]
