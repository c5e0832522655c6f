# The held scene (scene.scenario.yaml): the workcell (table, arm7 + hand5, seated user) with a bottle and a
# glass on the table.
# World frame: origin on the floor below the table's centre, z up; the user sits at +x.
directives:
- add_directives:
    file: package://assistive_drake/workcell.dmd.yaml

- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
    default_free_body_pose:
      bottle_link:
        base_frame: table::top_center
        translation: [-0.30, 0.22, 0.0]
- add_model:
    name: glass
    file: package://assistive_drake/glass.sdf
    default_free_body_pose:
      glass_link:
        base_frame: table::top_center
        translation: [-0.42, -0.12, 0.0]
