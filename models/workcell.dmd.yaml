# The workcell: table, arm7 on the table edge with hand5 on its flange, the user seated
# across the table (facing the arm). Scenes add their objects (drinking.dmd.yaml).
# World frame: origin on the floor below the table's centre, z up; the user sits at +x.
directives:
- add_model:
    name: table
    file: package://assistive_drake/table.sdf
- add_weld:
    parent: world
    child: table::table_link

- add_frame:
    name: arm_mount
    X_PF:
      base_frame: table::top_center
      translation: [0.30, -0.36, 0.0]
      rotation: !Rpy {deg: [0.0, 0.0, 90.0]}
- add_model:
    name: arm7
    file: package://assistive_drake/arm7.sdf
    # A ready pose: the open hand 18 cm before the bottle, palm toward it, at 0.95 m.
    default_joint_positions:
      joint1: [0.264]
      joint2: [1.084]
      joint3: [0.637]
      joint4: [-1.885]
      joint5: [-0.182]
      joint6: [-1.051]
      joint7: [2.572]
- add_weld:
    parent: arm_mount
    child: arm7::base

- add_model:
    name: hand5
    file: package://assistive_drake/hand5.sdf
- add_weld:
    parent: arm7::flange
    child: hand5::mount
# The robot's self-collision is not modelled: arm7.sdf and hand5.sdf each ignore their own
# links' pairs, and this ignores the hand's against the arm's (~6 % of a drinking step).
- add_collision_filter_group:
    name: robot
    member_groups: [arm7::arm_links, hand5::hand_links]
    ignored_collision_filter_groups: [robot]

- add_frame:
    name: user_seat
    X_PF:
      base_frame: world
      translation: [0.95, 0.0, 0.0]
      rotation: !Rpy {deg: [0.0, 0.0, 180.0]}
- add_model:
    name: seated_user
    file: package://assistive_drake/seated_user.sdf
- add_weld:
    parent: user_seat
    child: seated_user::user_body
