# The drinking scene's objects: a bottle and a glass on the table (after drinking_table).
directives:
- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
    default_free_body_pose:
      bottle_link:
        base_frame: table::top_center
        translation: [-0.15, 0.25, 0.0]
- add_model:
    name: glass
    file: package://assistive_drake/glass.sdf
    default_free_body_pose:
      glass_link:
        base_frame: table::top_center
        translation: [-0.40, -0.05, 0.0]
