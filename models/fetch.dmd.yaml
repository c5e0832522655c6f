# The fetch scene: the mobile manipulator (mobile_base_planar + arm7 + hand5) at the world
# origin facing +x, 2 m from the table's near edge; the table 30 cm to the left of its path, so
# the base has to turn onto the line to its goal and back (Algorithm 2); the bottle with an
# ArUco fiducial on a flag above its cap on the table; the user (articulated, so a hand can be
# raised) seated on the table's far side, facing the robot.
# World frame: origin on the floor at the base's start, z up.
directives:
- add_model:
    name: mobile_base
    file: package://assistive_drake/mobile_base_planar.sdf
- add_weld:
    parent: world
    child: mobile_base::odom

- add_model:
    name: arm7
    file: package://assistive_drake/arm7.sdf
    # Stowed for driving: the hand 30 cm to the right, out of the camera's line to the bottle,
    # already in the grasp's orientation (x up, approach forward).
    default_joint_positions:
      joint1: [0.174]
      joint2: [0.36]
      joint3: [-1.113]
      joint4: [-1.681]
      joint5: [-1.074]
      joint6: [-1.023]
      joint7: [-1.877]
- add_weld:
    parent: mobile_base::arm_mount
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

- add_model:
    name: table
    file: package://assistive_drake/table.sdf
- add_weld:
    parent: world
    child: table::table_link
    X_PC:
      translation: [2.6, 0.3, 0.0]

- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
    default_free_body_pose:
      bottle_link:
        base_frame: table::top_center
        translation: [-0.40, 0.0, 0.0]
- add_model:
    name: fiducial
    file: package://assistive_drake/aruco_fiducial.sdf
- add_weld:
    parent: bottle::bottle_link
    child: fiducial::fiducial_link
    X_PC:
      # A flag above the cap, marker toward −x, turned 45° about its normal: a diamond, whose
      # edges cross the pixel grid (an axis-aligned marker seen head-on has edges quantised
      # to whole pixels).
      translation: [0.0, 0.0, 0.31]
      rotation: !Rpy {deg: [45.0, 0.0, 0.0]}

- add_frame:
    name: user_seat
    X_PF:
      base_frame: world
      translation: [3.55, 0.3, 0.0]
      rotation: !Rpy {deg: [0.0, 0.0, 180.0]}
- add_model:
    name: seated_user
    file: package://assistive_drake/seated_user_articulated.sdf
- add_weld:
    parent: user_seat
    child: seated_user::user_body
