# The drinking task in clutter (issue 28): the bottle stands in a row with a glass and a cup,
# in an order and with spacings drawn from the seed (task.clutter), some close together, so
# the hand's position does not say which one the participant goes for. The participant goes
# for the bottle (task.object); the planner does not know that: a grasp near any of them
# grasps it. Otherwise the drinking task (drinking.scenario.yaml).
#   assistive-drake run drinking_clutter --seed 3
description: the drinking task with a glass and a cup beside the bottle (goal ambiguity)
diagram: assisted_task
directives:
- add_directives:
    file: package://assistive_drake/drinking_clutter.dmd.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  # Point contact: the main job's and studies' default (DESIGN §6: with the bottle held,
  # hydroelastic costs ~12x); hydroelastic_with_fallback is the validation option.
  contact_model: point
  # Outputs computed when read, not stored each step: the plant's step is a discrete update
  # (not an unrestricted one that invalidates every cache), and reaction forces and contact
  # results nobody reads are not computed (~14 % of a trial). The arm driver then holds the
  # net actuation one step for the observer (drivers/arm.py, _applied_actuation).
  use_sampled_output_ports: false
drivers:
  arm:
    model_instance: arm7
    kernel:
      impedance:
        translational_stiffness: 1500.0   # N/m (the grasp scenario's)
        rotational_stiffness: 100.0       # N·m/rad
        damping_ratio: 0.7
      walls:
        box_min: [-0.60, -0.30, 0.70]     # world, m: the table's work space
        box_max: [0.75, 0.40, 1.30]
        table_z: 0.78                     # the TCP stays 3 cm above the table top
        head_center: [0.93, 0.0, 1.20]    # keep-out sphere around the user's head
        head_radius: 0.20
      integrator:
        speed_limit: 0.25                 # m/s
  hand:
    model_instance: hand5
    cascade:
      loop: linear                        # the 1 kHz finger loop in Drake's C++ blocks
      cascade:
        kp: [1.0, 0.5, 0.25]
        kd: [0.02, 0.016, 0.002]
        thumb_gain_scale: 4.0
        k_t: 0.25
        k_j: 0.0001
      drive:
        time_constant: 0.002
      sensor:
        noise_std: 0.001
      driver:
        object_diameter: 0.072            # m: the bottle
        grasp_force: 2.0                  # N per fingertip
        closing_speed: 2.0                # rad/s
        period: 0.005
      check:
        gamma_lim_deg: 10.0
        f_lim_low: -0.25
        f_lim_high: 0.35
        contact_force: 0.6
        min_valid_fingers: 3
        gamma_out_deg: 55.0
        estimate_period: 0.005
bottle:
  model_instance: bottle
  fill: half
hmi:
  participant:
    decoder: decoders/decoder_2d.npz      # assistive-drake calibrate --dims 2 --out diagrams/decoders/
    retry_after_s: 3.0                    # stuck (a contact stops the hand): back off, try again
planner:
  assistance: true                        # false: the trigger only toggles the hand
  params:
    drink_offset: [-0.14, 0.0, -0.11]     # TCP relative to the mouth: the bottle's top at the lips
task:
  object: bottle                          # the one the participant goes for
  start_distance: 0.15                    # m: the open hand starts behind the row's centre
  clutter:                                # placed in a row across the approach, from the seed
    objects:
    - {name: bottle, file: "package://assistive_drake/bottle.sdf", link: bottle_link}
    - {name: glass, file: "package://assistive_drake/glass.sdf", link: glass_link}
    - {name: cup, file: "package://assistive_drake/cup.sdf", link: cup_link}
    center: [-0.15, 0.25]                 # m on the table top: where the drinking bottle stands
    spacing_m: [0.12, 0.17]               # neighbouring centres, m (some close together)
    depth_jitter_m: 0.02
  # The simulated participant's sub-goals, for each skill library (Vogel et al. 2015, §6.3):
  # each is done when the planner enters an `until` mode (or the TCP is `at_m` from the
  # goal, or it has lasted `for_s`); `cue`: trigger once at the goal; `tag`: what kind of
  # sub-goal it is (a participant profile's behaviour may differ per tag).
  subgoals:
    assisted:
    - {name: "align with the bottle, trigger the grasp", tag: grasp, goal: object, via_m: 0.10,
       until: [lift]}
    - {name: "bring it to the mouth, trigger the drink", tag: transport, goal: mouth, until: [drink_tilt]}
    - {name: "drink, then trigger back", tag: drink, goal: mouth, wait_s: 8.0,
       until: [drink_untilt, back_off]}
    - {name: "move above the table, trigger the release", tag: release, goal: place, until: [release]}
    - {name: "done: rest", tag: rest, goal: here, cue: false}
    manual:                               # no assistance: the trigger toggles the hand
    - {name: "align with the bottle, close the hand", tag: grasp, goal: object, via_m: 0.10,
       until: [hold]}
    - {name: "lift it and bring it to the mouth", tag: transport, goal: mouth, cue: false, at_m: 0.03}
    - {name: "hold it there (no drink skill: it stays upright)", tag: drink, goal: mouth, cue: false,
       for_s: 8.0}
    - {name: "put it back on the table, open the hand", tag: release, goal: place, until: [open]}
    - {name: "done: rest", tag: rest, goal: here, cue: false}
  success:                                # besides: every sub-goal reached, nothing dropped
    place_tolerance_m: 0.04               # m: the bottle back where it stood
    max_tilt_deg: 10.0                    # upright
    rest_height_m: 0.02                   # standing on the table, not held above it
    hand_open: true
perception:
  face_tracker: false                     # true: the mouth from the stereo face tracker
simulation:
  duration: 150.0                         # s at most: the run ends when the task is done
  seed: 0
recording:
  html: true
  publish_period: 0.04
