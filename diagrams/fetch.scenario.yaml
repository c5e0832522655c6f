# The Mobi fetch (Weng et al. 2022, §2.1, §2.3) with our arm and hand: the mobile manipulator
# waits 2 m from the table; the user raises a hand (gesture trigger); the base servoes on the
# bottle's pose from virtual visual servoing of its ArUco fiducial (Algorithm 2) until the
# bottle is in the arm's workspace; the arm servoes to the pre-grasp pose, then the grasp pose
# (Algorithm 3); the hand closes and the grasp check confirms.
description: gesture, base and arm visual servoing to the bottle, grasp
diagram: fetch
directives:
- add_directives:
    file: package://assistive_drake/fetch.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: point                  # as the grasp scenario (faster, same grasp)
drivers:
  arm:
    model_instance: arm7
    kernel:                             # the kernel's world is the base's frame
      impedance:
        translational_stiffness: 1500.0 # N/m
        rotational_stiffness: 100.0     # N·m/rad
        damping_ratio: 0.7
      walls:
        box_min: [-0.30, -0.60, 0.40]   # base frame, m
        box_max: [1.20, 0.60, 1.40]
        table_z: 0.80                   # the TCP stays 5 cm above the table top (z is world z)
      integrator:
        speed_limit: 0.25
      # The detector's default thresholds: the kernel's model includes the base's motion
      # (base_motion_torque), so a turning, braking base is not a contact.
  hand:
    model_instance: hand5
    cascade:
      cascade:
        kp: [1.0, 0.5, 0.25]
        kd: [0.02, 0.016, 0.002]
        thumb_gain_scale: 4.0
        k_t: 0.25
        k_j: 0.0001
      driver:
        object_diameter: 0.072
        grasp_force: 2.0
  base:
    model_instance: mobile_base
    diff_drive:
      wheel_radius: 0.10
      track_width: 0.56
      max_speed: 0.4                    # m/s
      max_angular_speed: 0.8            # rad/s
      max_acceleration: 0.3             # m/s²
      max_angular_acceleration: 0.8     # rad/s²
      period: 0.01
  cameras:
    base_camera:                        # on the mast, in the chassis frame
      parent: mobile_base::chassis
      position: [-0.18, 0.0, 1.28]
      look_at: [1.0, 0.0, 1.093]        # 9° down
      width: 640
      height: 480
      fov_y_deg: 40.0
bottle:
  model_instance: bottle
  fill: half
perception:
  camera: base_camera
  fiducial_model: fiducial
  vvs:
    gain: 1.0
    threshold_px: 0.0001
    max_iterations: 100
    max_residual_px: 2.0
    period: 0.1                         # 10 Hz: each frame is a 640 × 480 render
  pose_estimator:
    noise_px: 2.0
    dropout: 0.05
hmi:
  gesture:
    similarity_threshold: 10
    vote_frames: 15
    min_votes: 10
planner:
  skills: fetch                         # the stages: planner/fetch.skills.yaml (or a path)
  sequencer:                            # the geometry the stages' goals come from
    standoff: [0.88, 0.0]               # the bottle 0.73 m before the arm's base
    approach_heading: 0.0
    goal_freeze_distance: 0.10
    grasp_offset: [0.0, 0.0, 0.10]      # the bottle's centre
  base_servo:
    gain: 1.5
    weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    position_threshold: 0.005           # Algorithm 2
    orientation_threshold: 0.01
  arm_servo:
    gain: 1.5
    weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    position_threshold: 0.01            # Algorithm 3
    orientation_threshold: 0.02
    max_speed: 0.2
    max_angular_speed: 0.5
script:
  model_instance: seated_user           # (the user the pose estimator sees)
  user_motion:                          # right shoulder, elbow (rad)
  - {t: 0.0, q: [0.0, 0.0]}
  - {t: 0.5, q: [0.0, 0.0]}
  - {t: 1.2, q: [2.0, 0.0]}             # the hand above the shoulder
  - {t: 3.0, q: [2.0, 0.0]}
  - {t: 4.0, q: [0.0, 0.0]}
log_period: 0.01
simulation:
  duration: 15.0
recording:
  html: true
