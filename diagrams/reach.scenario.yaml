# The soft-robotics control kernel (DLR paper §3.1) on a scripted reach: toward a target,
# into and along a virtual wall, then down onto the table at 5 cm/s until the momentum
# observer detects the contact and the reflex stops the arm.
description: control kernel on a scripted reach (target, wall, table contact)
diagram: reach
directives:
- add_directives:
    file: package://assistive_drake/workcell.dmd.yaml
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
        elbow_stiffness: 100.0              # N/m, null space
        elbow_damping: 10.0
      walls:
        box_min: [-0.60, -0.30, 0.70]       # world, m
        box_max: [0.55, 0.20, 1.45]
        table_z: 0.76                       # 1 cm above the table top
        head_center: [0.93, 0.0, 1.20]      # keep-out sphere around the user's head
        head_radius: 0.20
      integrator:
        speed_limit: 0.25                   # m/s
        max_command: 2.0                    # m/s: faster commands are rejected as absurd
        max_offset: 0.05                    # m
      observer:
        gain: 150.0                         # 1/s
      detector:
        contact_threshold: [3.0, 3.0, 2.0, 2.0, 1.0, 0.5, 0.5]   # N·m
        collision_factor: 4.0
  hand:
    model_instance: hand5
    hold: {}
profile:
- {name: toward_target, duration: 2.0, velocity: [-0.04, 0.03, 0.0]}
- {name: into_wall, duration: 2.0, velocity: [0.0, 0.06, 0.0]}      # y_max wall at 0.20
- {name: along_wall, duration: 2.0, velocity: [0.05, 0.03, 0.0]}    # slides along it
- {name: down_to_table, duration: 5.0, velocity: [0.0, 0.0, -0.05]} # until contact
- {name: hold, duration: 1.0, velocity: [0.0, 0.0, 0.0]}
simulation:
  duration: 12.0
recording:
  html: true
