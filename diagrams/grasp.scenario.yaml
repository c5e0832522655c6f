# Grasping the 7.2 cm bottle with the five-finger hand (DLR/BrainGate2 study, Vogel et al. 2015
# §3.1, Fig. 4): the arm, held by the control kernel's Cartesian impedance, approaches the
# bottle with the hand at a configurable offset, the hand closes with the finger PD cascade,
# the friction-cone grasp check reads the grasp state from the finger torques, the arm lifts;
# once the grasp is valid the bottle's mass is the arm's payload (arm.payload_kg).
#   assistive-drake run grasp --offset-y 0.01
description: grasp the 7.2 cm bottle at an offset, check the grasp, lift it 10 cm
diagram: grasp
directives:
- add_directives:
    file: package://assistive_drake/grasp.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  # Point contact (the default of runs and studies): ≈ 3× faster than hydroelastic with the
  # compliant phalanges and bottle. `--contact hydroelastic` (hydroelastic_with_fallback) is
  # the validation option; tests/scenarios/test_grasp_scenario.py checks that they agree.
  contact_model: point
drivers:
  arm:
    model_instance: arm7
    kernel:
      impedance:
        translational_stiffness: 1500.0   # N/m
        rotational_stiffness: 100.0       # N·m/rad
        damping_ratio: 0.7
      integrator:
        speed_limit: 0.25                 # m/s
      # detector: the kernel's default contact thresholds; the grasped bottle is part of the
      # arm's model through arm.payload_kg (payload: below).
  hand:
    model_instance: hand5
    cascade:
      loop: linear                        # the 1 kHz finger loop in Drake's C++ blocks
      cascade:
        kp: [1.0, 0.5, 0.25]              # N·m/rad: abduction, proximal, distal
        kd: [0.02, 0.016, 0.002]          # N·m·s/rad
        thumb_gain_scale: 4.0             # the thumb opposes four fingers
        k_t: 0.25                         # torque loop (stable against stiff contact)
        k_j: 0.0001                       # s
      drive:
        time_constant: 0.002              # s
      sensor:
        noise_std: 0.001                  # N·m
      driver:
        object_diameter: 0.072            # m: the bottle
        grasp_force: 2.0                  # N per fingertip
        closing_speed: 2.0                # rad/s
        period: 0.005                     # s: 200 Hz
      check:
        gamma_lim_deg: 10.0               # valid cone around the planned force
        f_lim_low: -0.25                  # × ‖f_fd‖
        f_lim_high: 0.35                  # × ‖f_fd‖
        contact_force: 0.6                # N
        min_valid_fingers: 3              # of the four opposing the thumb
        gamma_out_deg: 55.0               # pushed out: this far outside the cone, too weak
        estimate_period: 0.005            # s: 200 Hz
bottle:
  model_instance: bottle
  fill: half
placement:
  offset_x: 0.0                           # m, along the bottle's axis (up)
  offset_y: 0.0                           # m, lateral (toward the four fingers +)
  offset_z: 0.0                           # m, along the approach (+: bottle further out)
  roll_deg: 0.0
  pitch_deg: 0.0
script:
  approach_distance: 0.095                # m
  approach_speed: 0.25                    # m/s
  settle_time: 0.2                        # s
  grasp_force: 2.0                        # N
  check_delay: 0.4                        # s
  lift_height: 0.10                       # m
  lift_speed: 0.10                        # m/s
  hold_time: 0.2                          # s
payload:
  ramp_time: 0.2                          # s: the bottle's weight passes to the arm's model
simulation:
  duration: 2.35
  seed: 0
recording:
  html: true
  publish_period: 0.02
