# The slip rig (UCF-MANUS regrasp experiment, Kim et al. Figs. 4-5): the gripper2 parallel
# gripper holds the 0.5 L bottle standing on the table, from the side, at mid-height.
# World frame: origin on the floor below the table's centre, z up.
# The gripper hangs from a vertical lift that scenarios/slip.py adds (a prismatic joint
# `lift_z` from the frame `lift_base` to a carriage, the gripper's `mount` welded to the
# carriage): Model directives cannot add a prismatic joint.
directives:
- add_model:
    name: table
    file: package://assistive_drake/table.sdf
- add_weld:
    parent: world
    child: table::table_link

- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
    default_free_body_pose:
      bottle_link:
        base_frame: table::top_center
        translation: [0.0, 0.0, 0.0]

# The lift's base: the gripper's mount 9 cm behind the bottle's axis, its approach axis (z)
# along world +x, the fingers closing along world y, the pad centres (tcp) 10 cm above the
# table, at the bottle's mid-height. Gravity is along the gripper's +x.
- add_frame:
    name: lift_base
    X_PF:
      base_frame: world
      translation: [-0.09, 0.0, 0.85]
      rotation: !Rpy {deg: [0.0, 90.0, 0.0]}
- add_model:
    name: gripper2
    file: package://assistive_drake/gripper2.sdf
    default_joint_positions:
      left_finger_slide: [0.0]
      right_finger_slide: [0.0]
