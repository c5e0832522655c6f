# The drinking scene's table side (drinking.dmd.yaml, drinking_face.dmd.yaml): the floor (what
# falls off the table lands on it), the table,
# arm7 with hand5 at the table's side, and the user's seat frame across (at +x, facing the
# arm). The arm stands beside the table on the user's right (as the DLR arm stood beside the
# participant's wheelchair), so that the way from the bottle to the mouth stays inside its
# workspace: on the workcell's mount the elbow reaches its joint limit halfway to the mouth.
# World frame: origin on the floor below the table's centre, z up.
directives:
- add_model:
    name: floor
    file: package://assistive_drake/floor.sdf
- add_weld:
    parent: world
    child: floor::floor_link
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
      translation: [0.10, -0.50, 0.0]
      rotation: !Rpy {deg: [0.0, 0.0, 90.0]}
- add_model:
    name: arm7
    file: package://assistive_drake/arm7.sdf
    # A guess for the start posture's inverse kinematics (the task replaces it).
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
