# The drinking scene held still: arm7 and hand5 on the table edge, a half-full 0.5 L bottle
# and a glass on the table, the user seated across.
# The arm is held by gravity compensation + joint damping: the physics alone (the drinking task: drinking.scenario.yaml).
description: "the scene held still (arm held, hand open, bottle resting), a physics check"
diagram: scene
directives:
- add_directives:
    file: package://assistive_drake/scene.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  # Point contact: the main job's and studies' default (DESIGN §6: with the bottle held,
  # hydroelastic costs ~12x); hydroelastic_with_fallback is the validation option.
  contact_model: point
drivers:
  arm:
    model_instance: arm7
    hold:
      damping: [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 0.3]   # N·m·s/rad per joint
  hand:
    model_instance: hand5
    hold:
      stiffness: 0.5                                 # N·m/rad, holds the hand open
      damping: 0.005                                 # N·m·s/rad
bottle:
  model_instance: bottle
  fill: half
simulation:
  duration: 10.0
  seed: 0
  target_realtime_rate: 0.0
recording:
  html: true
  publish_period: 0.04
