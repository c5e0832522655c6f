# ISAC's face tracking (paper §III.C) on rendered stereo images: the user's head moves (slow
# sway, then one sudden forward motion toward the arm); the arm, under the impedance kernel,
# holds the open hand 16 cm before and 8 cm below the tracked mouth and backs off while the
# tracker's sudden-motion flag is up.
description: stereo face tracking; the hand follows the mouth and backs off on sudden motion
diagram: face_tracking
directives:
- add_directives:
    file: package://assistive_drake/face_tracking.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
drivers:
  arm:
    model_instance: arm7
    kernel:
      impedance:
        translational_stiffness: 800.0      # N/m
        rotational_stiffness: 40.0          # N·m/rad
        damping_ratio: 0.7
        elbow_stiffness: 100.0
        elbow_damping: 10.0
      walls:
        box_min: [-0.20, -0.50, 0.80]       # world, m
        box_max: [0.75, 0.30, 1.40]         # x_max: the hand never reaches the user's face
        table_z: 0.80
      integrator:
        speed_limit: 0.25
        max_command: 2.0
        max_offset: 0.05
      observer:
        gain: 150.0
      detector:
        contact_threshold: [3.0, 3.0, 2.0, 2.0, 1.0, 0.5, 0.5]
        collision_factor: 4.0
  hand:
    model_instance: hand5
    hold: {}
  cameras:                              # a rectified pair on a bar above the table, 1 m from
    left_camera:                        # the face, 20 cm apart (x_offset: ∓ baseline/2)
      position: [-0.12, 0.0, 1.45]
      look_at: [0.93, 0.0, 1.22]
      x_offset: -0.1
      width: 320
      height: 240
      fov_y_deg: 30.0
    right_camera:
      position: [-0.12, 0.0, 1.45]
      look_at: [0.93, 0.0, 1.22]
      x_offset: 0.1
      width: 320
      height: 240
      fov_y_deg: 30.0
perception:                             # the face tracker part on the two cameras
  cameras: [left_camera, right_camera]
  user_model: seated_user
  tracker:
    mode: isac
    threshold: 60.0                     # grey level: darker is hair
    search_half_window: 16
    velocity_window: 4
    sudden_speed: 0.15                  # m/s toward the arm
    toward_arm: [-1.0, 0.0, 0.0]
    hold_time: 0.6
    period: 0.0333333333333
task:
  mouth_source: tracked                 # or ground_truth (the model's mouth frame)
  servo:
    offset: [-0.16, 0.0, -0.08]         # hand relative to the mouth, world, m
    backoff_offset: [-0.32, 0.0, -0.12] # while the flag is up
    gain: 5.0
    max_speed: 0.25
script:
  model_instance: seated_user
  head_motion:                          # seat frame: +x toward the arm, y to the user's left
  - {t: 0.0, q: [0.0, 0.0, 0.0]}
  - {t: 1.0, q: [0.0, 0.0, 0.0]}
  - {t: 2.0, q: [0.03, 0.05, 0.02]}
  - {t: 3.0, q: [0.0, -0.04, 0.0]}
  - {t: 3.5, q: [0.0, 0.0, 0.0]}
  - {t: 3.7, q: [0.08, 0.0, 0.0]}       # sudden: 0.4 m/s toward the arm for 0.2 s
  - {t: 4.7, q: [0.08, 0.0, 0.0]}
  - {t: 5.7, q: [0.0, 0.0, 0.0]}
log_period: 0.01
simulation:
  duration: 6.5
recording:
  html: true
