# The fetch's stages (Mobi, Weng et al. 2022, §2.1, §2.3; DESIGN §5.4), run by FetchSequencer:
# the user's gesture starts the base's visual servo on the bottle's pose (Algorithm 2); the arm
# servoes to the pre-grasp, then to the grasp pose (Algorithm 3); the hand closes and the grasp
# check decides. The sequencer computes the goals (the base goal from the object's estimate,
# the grasp pose); which stages run, in which order and until when, is this file: a new stage
# (say a lift after the grasp: `servo: arm, lift_m: 0.1`) is a new entry here.
description: fetch (gesture, base servo, arm pre-grasp and approach, grasp)
skills:
- name: base_servo
  description: drive until the bottle is at the standoff, inside the arm's workspace
  when: {}                        # the gesture, from waiting
  servo: base
  exits:
  - {condition: base_done, next: arm_pregrasp}
- name: arm_pregrasp
  description: the hand to the pre-grasp pose, back along the approach
  servo: arm
  standoff_m: 0.13                # the fingertips 3 cm short of the bottle
  exits:
  - {condition: arm_done, next: arm_approach}
- name: arm_approach
  description: the hand to the grasp pose; it keeps converging inside the thresholds
  servo: arm
  exits:
  - {condition: arm_done, held_s: 0.3, next: grasp}
- name: grasp
  description: the arm stops, the hand closes; the friction-cone check decides
  hand: grasp
  grasp_force: 2.0
  exits:
  - {condition: grasp_valid, after_s: 0.8, next: done}
  - {condition: grasp_invalid, after_s: 0.8, next: failed}
- name: done
  description: the bottle is in the hand
  outcome: success
- name: failed
  description: the grasp check found no valid grasp
  outcome: failure
