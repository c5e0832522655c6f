"""The skill library as data: the shipped libraries load, and every mistake in a library gives a
one-line ScenarioError (unknown exit target, repeated names, a bad condition, no skill a trigger
could start, a servo exit without its servo, a final skill with exits, an unknown YAML key, an
unknown library name); a runner refuses what it cannot run (the assistive planner: servos, held
exits, final skills)."""

import copy
from dataclasses import replace

import pytest

from assistive_drake.planner import (FREE, AssistivePlanner, Skill, SkillExit, SkillLibrary,
                                     SkillWhen, load_library)
from assistive_drake.planner.skills import EXIT_KINDS, library_path
from assistive_drake.validation import ScenarioError


def raises(match, fn, *args, **kwargs):
    """``fn`` raises a one-line ScenarioError matching ``match``; returns its message."""
    with pytest.raises(ScenarioError, match=match) as info:
        fn(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message, message
    return message


def exit_changed(skill, i, **changes):
    """``skill`` with its exit ``i`` changed (skills and exits are frozen)."""
    return replace(skill, exits=[replace(e, **changes) if j == i else e
                                 for j, e in enumerate(skill.exits)])


def small_library():
    return SkillLibrary(description="two skills", skills=[
        Skill(name="grab", when=SkillWhen(holding=False, near="object"), hand="grasp",
              exits=[SkillExit("grasp_valid", "carry", 0.8), SkillExit("grasp_invalid", FREE,
                                                                      0.8)]),
        Skill(name="carry", payload="set", velocity=[0.0, 0.0, 0.05], distance=0.1,
              exits=[SkillExit("position", FREE), SkillExit("timeout", FREE, 3.0)]),
    ])


def test_the_shipped_libraries_load():
    assisted = load_library("assisted")
    assert assisted.names == ["grasp", "open_failed", "lift", "drink_tilt", "drink",
                              "drink_untilt", "back_off", "release", "open", "retract"]
    assert load_library("manual").names == ["close", "hold", "open"]
    fetch = load_library("fetch")
    assert fetch.names == ["base_servo", "arm_pregrasp", "arm_approach", "grasp", "done",
                           "failed"]
    assert fetch.edges() == [
        ("free", "base_servo", "trigger"), ("base_servo", "arm_pregrasp", "base_done"),
        ("arm_pregrasp", "arm_approach", "arm_done"), ("arm_approach", "grasp", "arm_done"),
        ("grasp", "done", "grasp_valid"), ("grasp", "failed", "grasp_invalid")]
    assert [s.outcome for s in fetch.skills[-2:]] == ["success", "failure"]
    # The same file by its path.
    assert load_library(str(library_path("assisted"))).names == assisted.names
    edges = assisted.edges()
    assert ("MOVE", "grasp", "trigger near object") in edges
    assert ("MOVE_WITH_OBJECT", "drink_tilt", "trigger near mouth") in edges
    assert ("MOVE_WITH_OBJECT", "release", "trigger near place") in edges
    assert ("grasp", "lift", "grasp_valid") in edges
    assert ("retract", FREE, "position") in edges
    # Every exit of every shipped skill is a known kind, to a known skill or free.
    for library in (assisted, load_library("manual"), fetch):
        for skill in library.skills:
            for e in skill.exits:
                assert e.condition in EXIT_KINDS
                assert e.next == FREE or e.next in library.names


def test_causes():
    skill = load_library("assisted").skills[0]
    assert skill.cause(SkillExit("trigger", FREE)) == "user: trigger"
    assert skill.cause(SkillExit("contact", FREE)) == "sensor: contact"
    assert skill.cause(SkillExit("timeout", FREE), "after 1.00 s") == \
        "sensor: timeout after 1.00 s"


def test_an_exit_to_an_unknown_skill():
    library = small_library()
    library.skills[0] = exit_changed(library.skills[0], 0, next="crry")
    message = raises(r"no skill named 'crry'", library.check, "lib.yaml")
    assert message == ("lib.yaml: skills[0] (grab).exits[0].next: no skill named 'crry' "
                       "(skills: carry, grab, free)")
    # The planner checks its library too.
    raises(r"^AssistivePlanner: skills\[0\] \(grab\)\.exits\[0\]\.next: no skill named",
           AssistivePlanner, library)


def test_repeated_names():
    library = small_library()
    library.skills.append(copy.deepcopy(library.skills[1]))
    assert raises("repeat", library.check, "lib.yaml") == \
        "lib.yaml: skills: skill names repeat: carry"
    library.skills[2] = replace(library.skills[2], name=FREE)
    raises(r"skills\[2\] \(free\)\.name: expected a skill name other than 'free'",
           library.check, "lib.yaml")
    library.skills[2] = replace(library.skills[2], name="")
    raises(r"skills\[2\] \(\?\)\.name", library.check, "lib.yaml")
    # A runner's own mode's name would alias that mode in every log and figure.
    for mode in ("MOVE", "MOVE_WITH_OBJECT", "SAFE_STOP"):
        library.skills[2] = replace(library.skills[2], name=mode)
        raises(rf"skills\[2\] \({mode}\)\.name: expected a skill name other than",
               library.check, "lib.yaml")


def test_a_bad_condition():
    library = small_library()
    library.skills[1] = exit_changed(library.skills[1], 0, condition="arrived")
    message = raises(r"skills\[1\] \(carry\)\.exits\[0\]\.condition: expected one of",
                     library.check, "lib.yaml")
    assert message.endswith("got 'arrived'")
    for kind in EXIT_KINDS:
        assert kind in message


def test_no_skill_a_trigger_could_start():
    library = small_library()
    library.skills[0] = replace(library.skills[0], when=None)
    raises(r"^lib\.yaml: skills: no skill has a 'when'", library.check, "lib.yaml")
    raises("expected at least one skill", SkillLibrary().check, "lib.yaml")


@pytest.mark.parametrize("change, match", [
    (lambda s: replace(s, exits=[]), r"\(carry\)\.exits: a skill needs at least one exit"),
    (lambda s: replace(s, velocity=[0.0, 0.0]), r"velocity and tilt_axis need 3 numbers"),
    (lambda s: replace(s, velocity=[0.0, 0.0, 1.0]), r"\.velocity\[2\]: expected"),
    (lambda s: replace(s, frame="base"), r"\.frame: expected one of world, tcp"),
    (lambda s: replace(s, hand="close"), r"\.hand: expected one of keep, open, grasp"),
    (lambda s: replace(s, payload="add"), r"\.payload: expected one of keep, set, clear"),
    (lambda s: replace(s, orientation="level"), r"\.orientation: expected one of"),
    (lambda s: replace(s, orientation="tilt", tilt_axis=[0, 0, 0]),
     r"\.tilt_axis: expected a non-zero axis"),
    (lambda s: replace(s, tilt_deg=200.0), r"\.tilt_deg: expected"),
    (lambda s: replace(s, distance=-0.1), r"\.distance: expected"),
    (lambda s: replace(s, when=SkillWhen(near="table")), r"\.when\.near: expected one of"),
    (lambda s: replace(s, when=SkillWhen(radius=0.0)), r"\.when\.radius: expected"),
    (lambda s: exit_changed(s, 1, after_s=float("nan")), r"\.exits\[1\]\.after_s"),
    (lambda s: exit_changed(s, 1, held_s=-1.0), r"\.exits\[1\]\.held_s: expected"),
    (lambda s: replace(s, servo="wheels"), r"\.servo: expected one of none, base, arm"),
    (lambda s: replace(s, standoff_m=0.1), r"\(carry\)\.standoff_m: only for servo: arm"),
    (lambda s: replace(s, servo="arm", lift_m=0.9), r"\.lift_m: expected"),
    (lambda s: exit_changed(s, 0, condition="base_done"),
     r"\.exits\[0\]\.condition: base_done needs servo: base"),
    (lambda s: exit_changed(replace(s, servo="base"), 0, condition="arm_done"),
     r"\.exits\[0\]\.condition: arm_done needs servo: arm"),
    (lambda s: replace(s, outcome="maybe"), r"\.outcome: expected one of none, success"),
    (lambda s: replace(s, outcome="success"),
     r"\(carry\)\.exits: a skill with an outcome is final: no exits"),
])
def test_other_mistakes_in_a_skill(change, match):
    library = small_library()
    library.skills[1] = change(library.skills[1])
    raises(match, library.check, "lib.yaml")


def test_a_final_skill_needs_no_exit():
    library = small_library()
    library.skills.append(Skill(name="end", outcome="failure"))
    library.skills[0] = exit_changed(library.skills[0], 1, next="end")
    library.check("lib.yaml")


@pytest.mark.parametrize("change, message", [
    (lambda lib: lib.skills.__setitem__(1, Skill(name="carry", servo="arm", exits=[
        SkillExit("arm_done", FREE)])), "skills[1] (carry).servo: not supported by "
                                        "AssistivePlanner (got 'arm')"),
    (lambda lib: lib.skills.__setitem__(1, exit_changed(lib.skills[1], 1, held_s=0.3)),
     "skills[1] (carry).exits[1].held_s: not supported by AssistivePlanner (got 0.3)"),
    (lambda lib: (lib.skills.append(Skill(name="end", outcome="success")),
                  lib.skills.__setitem__(0, exit_changed(lib.skills[0], 0, next="end"))),
     "skills[2] (end).outcome: not supported by AssistivePlanner (got 'success')"),
])
def test_the_assistive_planner_refuses_what_it_cannot_run(change, message):
    library = small_library()
    change(library)
    assert raises("not supported", AssistivePlanner, library) == f"AssistivePlanner: {message}"


def test_the_assistive_planner_refuses_the_fetch_library():
    raises(r"^AssistivePlanner: skills\[0\] \(base_servo\)\.servo: not supported by "
           r"AssistivePlanner \(got 'base'\)$", AssistivePlanner, load_library("fetch"))


def test_an_unknown_library_lists_the_shipped_ones():
    message = raises("no skill library 'nonexistent'", load_library, "nonexistent")
    assert "shipped: assisted, fetch, manual" in message
    message = raises("no skill library", load_library, "/nowhere/x.skills.yaml",
                     where="scenario.yaml")
    assert message.startswith("scenario.yaml: planner.skills: ")


GOOD = """\
description: a small library
skills:
- name: grab
  when: {holding: false, near: object}
  hand: grasp
  exits:
  - {condition: grasp_valid, after_s: 0.8, next: free}
  - {condition: grasp_invalid, after_s: 0.8, next: free}
"""


def test_a_library_file_in_tmp_path(tmp_path):
    path = tmp_path / "small.skills.yaml"
    path.write_text(GOOD)
    library = load_library(str(path))
    assert library.names == ["grab"]
    assert library.skills[0].when == SkillWhen(holding=False, near="object", radius=0.05)


@pytest.mark.parametrize("text, match", [
    # An unknown key (a typo of "velocity").
    (GOOD + "  velocty: [0.0, 0.0, 0.1]\n",
     r"skills\[0\]\.velocty: unknown key \(expected one of: name, description, when, "),
    (GOOD.replace("near: object", "near: object, radius: 0.05, far: 1"),
     r"skills\[0\]\.when\.far: unknown key"),
    (GOOD.replace("{condition: grasp_valid, after_s: 0.8, next: free}",
                  "{condition: grasp_valid, after_s: 0.8, nxt: free}"),
     r"skills\[0\]\.exits\[0\]\.nxt: unknown key"),
    ("skils: []\n", r"skils: unknown key"),
    # Wrong types.
    (GOOD.replace("after_s: 0.8, next: free}\n  - {condition: grasp_invalid",
                  "after_s: soon, next: free}\n  - {condition: grasp_invalid"),
     r"skills\[0\]\.exits\[0\]\.after_s: expected a number, got"),
    (GOOD.replace("hand: grasp", "hand: grasp\n  velocity: 0.1"),
     r"skills\[0\]\.velocity: expected a list"),
    # A mistake the library's own check finds, from a file.
    (GOOD.replace("after_s: 0.8, next: free}\n  - {condition: grasp_invalid",
                  "after_s: 0.8, next: carry}\n  - {condition: grasp_invalid"),
     r"no skill named 'carry'"),
])
def test_mistakes_in_a_library_file(tmp_path, text, match):
    path = tmp_path / "bad.skills.yaml"
    path.write_text(text)
    message = raises(match, load_library, str(path))
    assert message.startswith(str(path) + ": ")
