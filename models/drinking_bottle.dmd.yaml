# The drinking task's object: the bottle on the table (after drinking_table).
directives:
- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
    default_free_body_pose:
      bottle_link:
        base_frame: table::top_center
        translation: [-0.15, 0.25, 0.0]
