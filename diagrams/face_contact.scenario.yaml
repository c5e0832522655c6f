# ISO/TS 15066 case (a): the open hand driven into the user's face at the highest speed the
# HMI allows (the kernel's speed limit: 0.25 m/s, and 0.08 in the slow zone around the
# head), with the walls that would keep it away — the head's keep-out sphere and the work
# box's side toward the user — switched off. The
# user leans 10 cm toward the arm; the arm starts where the drinking task carries the bottle
# toward the mouth (TCP 28 cm in front of it) and the command ramps up in 1 s (a step to
# 0.25 m/s trips the detector by the hand's own inertia), then heads straight at the mouth.
# The collision reflexes are on: the momentum observer's contact stops the arm, a collision
# retracts it.
# benchmarks/bench_face_contact.py runs it with the reflexes on and off, and case (b).
#   assistive-drake run face_contact      → peak_contact_force_N (limit: the face, 65 N)
base: reach
diagram: reach
description: "ISO/TS 15066 (a): the hand into the face at 0.25 m/s, head wall off, reflexes on"
directives:                                 # the drinking scene, the user's head on slides
- add_directives:
    file: package://assistive_drake/drinking_face.dmd.yaml
drivers:
  arm:
    kernel:
      walls:                                # the drinking scenario's, but:
        box_min: [-0.60, -0.30, 0.70]
        box_max: [1.20, 0.40, 1.30]         # opened toward the user (x: 0.75 there)
        table_z: 0.78
        head_center: null                   # no keep-out sphere around the head
      integrator:                           # ISO/TS 15066 power and force limiting: within
        slow_center: [0.93, 0.0, 1.20]      # 35 cm of the head's rest centre 0.08 m/s,
        slow_radius: 0.35                   # rising to 0.25 over 10 cm; off, the face
        slow_ramp: 0.10                     # takes the 0.25 m/s touch (the transient, no
        slow_speed: 0.08                    # reflex acts on it: 117 N)
start_positions: [-0.1503, 1.5085, -1.3676, -1.5362, -0.16, -1.9843, -1.7904]
profile:                                    # TCP (0.49, 0.06, 1.06) → the mouth (0.74, 0, 1.16)
- {name: ramp_1, duration: 0.25, velocity: [0.045, -0.0109, 0.0189]}
- {name: ramp_2, duration: 0.25, velocity: [0.0899, -0.0218, 0.0379]}
- {name: ramp_3, duration: 0.25, velocity: [0.1349, -0.0328, 0.0568]}
- {name: ramp_4, duration: 0.25, velocity: [0.1799, -0.0437, 0.0757]}
- {name: toward_face, duration: 3.0, velocity: [0.2248, -0.0546, 0.0947]}
- {name: hold, duration: 1.0, velocity: [0.0, 0.0, 0.0]}
contact_with: [seated_user]
head:                                       # the user leans 10 cm toward the arm (seat
  head_motion:                              # frame +x) in the first 0.5 s: the face is
  - {t: 0.0, q: [0.0, 0.0, 0.0]}            # then within the arm's reach (at rest the
  - {t: 0.5, q: [0.10, 0.0, 0.0]}           # stretched arm stops 2.5 cm short of it)
simulation:
  duration: 5.0
