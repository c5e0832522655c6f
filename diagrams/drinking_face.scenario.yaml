# The drinking task with the stereo face tracker (ISAC §III.C; DESIGN §5.4's reflex): the
# mouth target comes from two rendered cameras instead of the model's mouth frame, and a
# sudden head motion toward the arm makes the planner back off. Everything else is the
# drinking scenario's (base: drinking). The HMI is the ideal one (the participant's
# intention itself), so that the scripted head motion falls into the drink: the bottle is
# at the mouth and tilting from 12.2 s to 14.2 s; the head moves 8 cm toward the arm at
# 13.0 s (0.4 m/s for 0.2 s).
#   assistive-drake run drinking_face
base: drinking
diagram: assisted_task
description: the drinking task, mouth from the stereo face tracker, a sudden head motion
directives:
- add_directives:
    file: package://assistive_drake/drinking_face.dmd.yaml
drivers:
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
hmi:
  participant: null                     # --hmi participant: the simulated BCI participant
  ideal: {}
perception:
  face_tracker: true
  tracker:
    cameras: [left_camera, right_camera]
    user_model: seated_user
    tracker:
      mode: isac
      threshold: 60.0                   # grey level: darker is hair
      search_half_window: 16
      velocity_window: 4
      sudden_speed: 0.15                # m/s toward the arm
      toward_arm: [-1.0, 0.0, 0.0]
      hold_time: 0.6
      period: 0.0333333333333
  head:
    model_instance: seated_user
    head_motion:                        # seat frame: +x toward the arm
    - {t: 0.0, q: [0.0, 0.0, 0.0]}
    - {t: 13.0, q: [0.0, 0.0, 0.0]}
    - {t: 13.2, q: [0.08, 0.0, 0.0]}    # sudden: 0.4 m/s toward the arm for 0.2 s
    - {t: 14.2, q: [0.08, 0.0, 0.0]}
    - {t: 15.2, q: [0.0, 0.0, 0.0]}
