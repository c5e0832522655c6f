# Assistance off: the trigger only toggles the hand. No automatic lift, release or drink: the
# user moves the object in 3-D (DLR's comparison condition; UCF-MANUS's manual mode).
description: assistance off (the trigger closes or opens the hand)
skills:
- name: close
  description: close the hand where it is; the grasp check decides whether it holds
  when: {hand_closed: false}
  hand: grasp
  grasp_force: 2.0
  exits:
  - {condition: grasp_valid, after_s: 0.8, next: hold}
  - {condition: grasp_invalid, after_s: 0.8, next: free}
- name: hold
  description: a valid grasp - the object's mass becomes the payload
  payload: set
  release_block: true             # the bottle the hand pushed while aligning is held now
  exits:
  - {condition: timeout, after_s: 0.1, next: free}
- name: open
  description: open the hand; the object's mass leaves the payload
  when: {hand_closed: true}
  hand: open
  payload: clear
  exits:
  - {condition: timeout, after_s: 0.8, next: free}
