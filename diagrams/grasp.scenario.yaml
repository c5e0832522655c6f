# Grasping the 7.2 cm bottle with the five-finger hand (DLR/BrainGate2 study, Vogel et al. 2015
# §3.1, Fig. 4): the arm, held by the control kernel's Cartesian impedance, approaches the
# bottle with the hand at a configurable offset, the hand closes with the finger PD cascade,
# the friction-cone grasp check reads the grasp state from the finger torques, the arm lifts.
#   assistive-drake run grasp --offset-y 0.01
description: grasp the 7.2 cm bottle at an offset, check the grasp, lift it 10 cm
diagram: grasp
directives:
- add_directives:
    file: package://assistive_drake/grasp.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  # Point contact: ≈ 3× faster than hydroelastic with the compliant phalanges and bottle
  # (hydroelastic_with_fallback also works; benchmarks/bench_grasp.py compares the two).
  contact_model: point
arm_model: arm7
hand_model: hand5
bottle:
  model_instance: bottle
  fill: half
kernel:
  impedance:
    translational_stiffness: 1500.0     # N/m
    rotational_stiffness: 100.0         # N·m/rad
    damping_ratio: 0.7
  integrator:
    speed_limit: 0.25                   # m/s
  detector:
    # Twice the defaults (wrist 3×): the kernel does not know the grasped bottle (up to
    # 0.55 kg), whose weight the momentum observer reports as an external torque when the arm
    # lifts it (≈ 1.2 N·m on joint 2, 0.5 N·m on joint 6 for the full bottle).
    contact_threshold: [6.0, 6.0, 4.0, 4.0, 2.0, 1.5, 1.5]   # N·m
systems:
  cascade:
    kp: [1.0, 0.5, 0.25]                # N·m/rad: abduction, proximal, distal
    kd: [0.02, 0.016, 0.002]            # N·m·s/rad
    thumb_gain_scale: 4.0               # the thumb opposes four fingers
    k_t: 0.25                           # torque loop (stable against stiff contact)
    k_j: 0.0001                         # s
  drive:
    time_constant: 0.002                # s
  sensor:
    noise_std: 0.001                    # N·m
  driver:
    object_diameter: 0.072              # m: the bottle
    grasp_force: 2.0                    # N per fingertip
    closing_speed: 2.0                  # rad/s
  check:
    gamma_lim_deg: 10.0                 # valid cone around the planned force
    f_lim_low: -0.25                    # × ‖f_fd‖
    f_lim_high: 0.35                    # × ‖f_fd‖
    contact_force: 0.6                  # N
    min_valid_fingers: 3                # of the four opposing the thumb
    gamma_out_deg: 55.0                 # pushed out: this far outside the cone, too weak
placement:
  offset_x: 0.0                         # m, along the bottle's axis (up)
  offset_y: 0.0                         # m, lateral (toward the four fingers +)
  offset_z: 0.0                         # m, along the approach (+: bottle further out)
  roll_deg: 0.0
  pitch_deg: 0.0
script:
  approach_distance: 0.095              # m
  approach_speed: 0.25                  # m/s
  settle_time: 0.2                      # s
  grasp_force: 2.0                      # N
  check_delay: 0.4                      # s
  lift_height: 0.10                     # m
  lift_speed: 0.10                      # m/s
  hold_time: 0.2                        # s
simulation:
  duration: 2.35
  seed: 0
recording:
  html: true
  publish_period: 0.02
