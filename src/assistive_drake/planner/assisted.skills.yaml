# The assistive planner's skills for the drinking and pick-and-place tasks (Vogel et al. 2015,
# Figs. 6, 7; DESIGN §5.4). The user drives the TCP parallel to the table and triggers; which
# skill a trigger starts depends on the situation (`when`). Each skill runs to a sensor exit
# (grasp check, contact, position, timeout, face tracker) or a user trigger. A new skill is a
# new entry here: no planner code changes.
description: assisted drinking / pick-and-place (grasp, lift, drink, release, open, retract)
skills:
- name: grasp
  description: the arm stops, the hand closes; the friction-cone check decides
  when: {holding: false, near: object, radius: 0.05}
  hand: grasp
  grasp_force: 2.0
  exits:
  - {condition: grasp_valid, after_s: 0.8, next: lift}
  - {condition: grasp_invalid, after_s: 0.8, next: open_failed}
- name: open_failed
  description: an invalid grasp - open the hand, back to free control
  hand: open
  exits:
  - {condition: timeout, after_s: 0.8, next: free}
- name: lift
  description: the valid grasp lifts the object straight up; its mass becomes the payload
  payload: set
  release_block: true             # the bottle the hand pushed while aligning is held now
  velocity: [0.0, 0.0, 0.08]
  distance: 0.20
  exits:
  - {condition: position, next: free}
  - {condition: timeout, after_s: 6.0, next: free}
- name: drink_tilt
  description: near the mouth, tilt the bottle toward the user
  when: {holding: true, near: mouth, radius: 0.05}
  orientation: tilt
  tilt_deg: 50.0
  tilt_axis: [0.0, 1.0, 0.0]
  angular_speed: 0.6
  exits:
  - {condition: sudden_motion, next: back_off}
  - {condition: position, next: drink}
  - {condition: timeout, after_s: 5.0, next: drink}
- name: drink
  description: hold the tilted bottle at the mouth until the user triggers
  exits:
  - {condition: sudden_motion, next: back_off}
  - {condition: trigger, next: drink_untilt}
- name: drink_untilt
  description: turn the bottle upright again
  orientation: upright
  exits:
  - {condition: position, next: free}
  - {condition: timeout, after_s: 5.0, next: free}
- name: back_off
  description: the head moved toward the arm - move away from the user, bottle upright
  velocity: [-0.10, 0.0, 0.0]
  distance: 0.08
  orientation: upright
  angular_speed: 1.2
  exits:
  - {condition: position, next: free}
  - {condition: timeout, after_s: 3.0, next: free}
- name: release
  description: above the place target, move down until the observer feels the table
  when: {holding: true, near: place, radius: 0.05}
  velocity: [0.0, 0.0, -0.04]
  exits:
  - {condition: contact, after_s: 0.2, next: open}
  - {condition: timeout, after_s: 8.0, next: open}
- name: open
  description: open the hand; the object's mass leaves the payload
  hand: open
  payload: clear
  exits:
  - {condition: timeout, after_s: 0.8, next: retract}
- name: retract
  description: move back along the approach and a little up, out of the object's way
  velocity: [0.03, 0.0, -0.06]   # hand axes: x up, z the approach
  frame: tcp
  distance: 0.10
  exits:
  - {condition: position, next: free}
  - {condition: timeout, after_s: 4.0, next: free}
