# The UCF-MANUS slip-adaptive regrasp (Kim et al., Figs. 4-5): the gripper2 parallel gripper
# holds the 0.5 L bottle on the table with 1.05 N, lifts it at 5 s; the slip sensor reports
# the bottle sliding out, and the adaptive law raises the grip to the smallest force that
# holds it. `assistive-drake run slip --bottle half|full --controller adaptive|fixed|squeeze`.
description: slip-adaptive regrasp of a bottle with a parallel gripper (UCF-MANUS)
diagram: slip
directives:
- add_directives:
    file: package://assistive_drake/slip.dmd.yaml
plant_config:
  time_step: 0.001
  # `similar`: the models' Hunt-Crossley dissipation, solved by Drake's SAP solver. Under
  # `sap` (default relaxation time) a pad sliding along the bottle makes it rattle at 1 ms.
  discrete_contact_approximation: similar
  contact_model: hydroelastic_with_fallback
  stiction_tolerance: 0.00001    # m/s: Drake's regularised stiction; a held bottle creeps at ~0.03 mm/s
drivers:                         # no arm: the gripper hangs from a lift (scenarios/slip.py)
  gripper:
    model_instance: gripper2
    slip_adaptive:               # or `fixed: {law: {force_N: 1.05}}`, `squeeze: {}` (--controller)
      law:                       # SlipAdaptiveGraspParams
        k1: 10.0                 # N·s/m
        k2: 40.0                 # 1/s
        gamma1: 2000.0           # N/m
        gamma2: 20.0
        gamma3: 100.0
        gamma4: 1.0
        initial_force_N: 1.05    # the paper's initial grasp force
        initial_friction: 2.4    # two pads, mu 1.2 as specified
        initial_stiffness: 800.0 # N/m
        initial_theta: [0.0, 0.0]
        friction_min: 0.1
        stiffness_min: 50.0
        time_step: 0.001
        adapt_from_slip: true
        dropout_hold_s: 0.05
      drive:
        finger_kp: 1000.0        # N/m
        finger_kd: 20.0          # N·s/m
        max_speed: 0.02          # m/s: closes 9 mm onto the bottle in 0.45 s, no impact
      force_sensor:
        joint: left_finger_slide
        noise_std_N: 0.01
        gain_bias: 0.0
        offset_N: 0.0
      slip_sensor:
        finger_frame: left_pad
        deadband: 0.0005         # m/s: resolution, 10x the creep of the held bottle
        noise_std: 0.0001        # m/s
        dropout_rate: 0.0
        dropout_duration_s: 0.02
        dropout_windows: []
bottle:
  model_instance: bottle
  fill: half                     # 0.30 kg; full: 0.55 kg (a parameter of the context)
lift:
  base_frame: lift_base
  carriage_mass_kg: 1.0
  kp: 100000.0
  kd: 2000.0
  start_s: 5.0
  height_m: 0.10
  duration_s: 2.0
task:
  settle_s: 0.25
simulation:
  duration: 9.0
  seed: 0
  target_realtime_rate: 0.0
recording:
  html: true
  publish_period: 0.04
