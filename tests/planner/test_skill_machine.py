"""The skill machine's core alone: the named state layout (and the runners' layouts cover their
state), the modes table, the exit logic both runners share (``after_s`` on the planner's time
grid, ``held_s`` with a break, grasp and timeout exits, the order of exits), the fault causes,
the hand command and the append-only record."""

import copy
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from assistive_drake.hand import GraspState, HandMode
from assistive_drake.planner import (FREE, FREE_MODES, SAFE_STOP, WAIT, AssistivePlanner,
                                     FetchSequencer, Skill, SkillExit, SkillModes, StateLayout,
                                     Suggestion, Transition, load_library)
from assistive_drake.planner.skill_machine import (RecordLog, fault_cause, first_exit,
                                                   grasp_condition, hand_command)
from assistive_drake.safety import ACTUATOR_FAILURE, SENSOR_FAILURE


def _covers(layout: StateLayout) -> None:
    """The slots are in order, without gaps or overlaps, and end at the vector's end."""
    end = 0
    for name, part in layout.slots.items():
        assert part.start == end, name
        assert part.stop >= part.start, name
        end = part.stop
    assert end == layout.size


def test_layout_names_scalars_and_vectors():
    layout = StateLayout("mode", ("p", 3), "t", ("one", 1), ("none", 0), "last")
    _covers(layout)
    assert layout.size == 7
    assert layout.mode == 0 and layout.t == 4 and layout.last == 6
    assert layout.p == slice(1, 4)
    # A vector slot of size one is still a slice: x[layout.one] is a view, writable.
    assert layout.one == slice(5, 6) and layout.none == slice(6, 6)
    x = np.zeros(layout.size)
    view = x[layout.one]
    view[0] = 7.0
    assert x[5] == 7.0
    assert layout.slots["mode"] == slice(0, 1)
    with pytest.raises(AttributeError, match="no slot 'missing'"):
        _ = layout.missing


def test_layout_vector_sets_named_slots_only():
    layout = StateLayout("a", ("q", 4), "b")
    x = layout.vector(q=[1.0, 0.0, 0.0, 0.0], b=-1.0)
    np.testing.assert_array_equal(x, [0.0, 1.0, 0.0, 0.0, 0.0, -1.0])
    with pytest.raises(AttributeError):
        layout.vector(c=1.0)


@pytest.mark.parametrize("slots", [("a", "a"), ("a", ("a", 2)), ("size",), ("_x",),
                                   (("v", -1),)])
def test_layout_refuses_repeated_reserved_or_negative_slots(slots):
    with pytest.raises(ValueError):
        StateLayout(*slots)


def test_the_runners_layouts_cover_their_discrete_state():
    planner = AssistivePlanner(load_library("assisted"))
    context = planner.CreateDefaultContext()
    layout = planner.state_layout
    _covers(layout)
    x = context.get_discrete_state(0).get_value()
    assert x.size == layout.size == 31  # the last: the candidate grasped (-1: none)
    assert x[layout.suggestion] == Suggestion.NONE
    assert x[layout.grasped] == -1.0
    np.testing.assert_array_equal(x[layout.hand], [HandMode.OPEN, 0.0])
    assert planner.get_output_port_mode().Eval(context)[0] == x[layout.mode]

    fetch = load_library("fetch")
    seq = FetchSequencer(RigidTransform(), library=fetch)
    layout = seq.state_layout
    _covers(layout)
    x = seq.CreateDefaultContext().get_discrete_state(0).get_value()
    n = max(len(s.exits) for s in fetch.skills)
    assert x.size == layout.size == 27 + n
    np.testing.assert_array_equal(x[layout.held], -np.ones(n))
    assert x[layout.t_trigger] == -1.0 and x[layout.t_enter] == 0.0


def test_modes_table():
    modes = SkillModes(FREE_MODES, ["grasp", "lift"], (SAFE_STOP,))
    assert modes.names == ["MOVE", "MOVE_WITH_OBJECT", "grasp", "lift", "SAFE_STOP"]
    assert [modes.is_free(m) for m in range(5)] == [True, True, False, False, False]
    assert [modes.skill(m) for m in range(5)] == [None, None, 0, 1, None]
    assert modes.of_skill(1) == 3 and modes.name(3) == "lift"
    assert modes.free("MOVE_WITH_OBJECT") == 1 and modes.stop(SAFE_STOP) == 4
    assert modes.target(FREE, 1) == 1 and modes.target("lift", 0) == 3
    # Names are looked up in their group: a skill named like the stop mode stays a skill.
    odd = SkillModes((WAIT,), ["SAFE_STOP", "grasp"], (SAFE_STOP,))
    assert odd.stop(SAFE_STOP) == 3 and odd.target(SAFE_STOP, 0) == 1
    assert odd.skill(odd.target("grasp", 0)) == 1


def test_suggestion_and_fault_codes():
    assert [int(s) for s in (Suggestion.NONE, Suggestion.STOPPED, Suggestion.HMI_STALE)] == [
        -1, -2, -3]
    assert fault_cause(float(SENSOR_FAILURE)) == "sensor: sensor failure"
    assert fault_cause(float(ACTUATOR_FAILURE)) == "sensor: actuator failure"
    assert fault_cause(7.0) == "sensor: fault"


def _no_sensing(kind):
    raise AssertionError(f"{kind} asked")


def _no_grasp():
    raise AssertionError("the grasp state was read")


def _run(skill, period, k_enter, sensed=_no_sensing, grasp_state=_no_grasp, held=None,
         steps=200):
    """The step (k, counted from the entry at ``k_enter``) at which ``skill`` first exits, on
    the time grid t = k·period Drake's periodic event uses, and the exit with its cause."""
    t_enter = k_enter * period
    for k in range(steps):
        found = first_exit(skill, (k_enter + k) * period, t_enter, sensed, grasp_state, held)
        if found is not None:
            return k, found
    return None, None


@pytest.mark.parametrize("k_enter", [0, 2, 8, 18, 31])
def test_an_exit_after_after_s_fires_at_its_step_and_not_before(k_enter):
    """0.8 s at 50 Hz is step 40 — whatever the entry's time: 40·0.02 after an entry at
    step 2 is 0.7999999999999999 s in floating point (so are the other entries)."""
    skill = Skill(name="wait", exits=[SkillExit("timeout", FREE, after_s=0.8)])
    k, (e, cause) = _run(skill, 0.02, k_enter)
    assert k == 40
    assert e is skill.exits[0]
    assert cause == "sensor: timeout after 0.80 s"


def test_a_condition_is_asked_only_after_after_s():
    asked = []

    def sensed(kind):
        asked.append(kind)
        return True, ""

    skill = Skill(name="release", exits=[SkillExit("contact", "open", after_s=0.2)])
    k, (e, cause) = _run(skill, 0.02, 3, sensed)
    assert k == 10 and asked == ["contact"] and cause == "sensor: contact"


def test_the_first_exit_that_holds_wins_in_order():
    skill = Skill(name="drink", exits=[SkillExit("sudden_motion", "back_off"),
                                      SkillExit("trigger", "drink_untilt"),
                                      SkillExit("timeout", FREE)])
    found = first_exit(skill, 1.0, 0.5, lambda kind: (kind == "trigger", ""), _no_grasp)
    assert found == (skill.exits[1], "user: trigger")
    found = first_exit(skill, 1.0, 0.5, lambda kind: (True, ""), _no_grasp)
    assert found == (skill.exits[0], "sensor: sudden_motion")
    found = first_exit(skill, 1.0, 0.5, lambda kind: (False, ""), _no_grasp)
    assert found[0] is skill.exits[2]


@pytest.mark.parametrize("state, valid", [(GraspState.VALID, True),
                                          (GraspState.NO_CONTACT, False),
                                          (math.nan, False), (17.0, False)])
def test_grasp_exits(state, valid):
    assert grasp_condition("grasp_valid", state)[0] is valid
    assert grasp_condition("grasp_invalid", state)[0] is (not valid)
    skill = Skill(name="grasp", hand="grasp", exits=[
        SkillExit("grasp_valid", "lift", after_s=0.8),
        SkillExit("grasp_invalid", "open_failed", after_s=0.8)])
    k, (e, cause) = _run(skill, 0.02, 5, grasp_state=lambda: state)
    assert k == 40
    assert e.next == ("lift" if valid else "open_failed")
    name = GraspState(int(state)).name if state in tuple(GraspState) else str(state)
    assert cause == f"sensor: grasp_{'valid' if valid else 'invalid'} ({name})"


def test_held_s_counts_from_when_the_condition_holds_and_restarts_after_a_break():
    """At 100 Hz, done from step 10 on, but not at step 20: 0.3 s held is step 51, not 50
    (the timer restarted at 21), and 0.3 s after step 28's start is reached despite
    0.29999999999999993 s in floating point."""
    skill = Skill(name="approach", servo="arm", exits=[
        SkillExit("arm_done", "grasp", held_s=0.3)])
    held = -np.ones(1)
    fired = None
    for k in range(100):
        found = first_exit(skill, k * 0.01, 0.0,
                           lambda kind, k=k: (k >= 10 and k != 20, "(x)"), _no_grasp, held)
        if k < 10 or k == 20:
            assert held[0] == -1.0
        if found is not None:
            fired = k, found[1]
            break
    assert fired == (51, "sensor: arm_done (x) for 0.3 s")
    held = -np.ones(1)
    k, (e, cause) = _run(skill, 0.01, 28, lambda kind: (True, ""), held=held)
    assert k == 30 and held[0] == 28 * 0.01


def test_hand_command():
    assert hand_command(Skill(name="g", hand="grasp", grasp_force=3.5)) == [
        float(HandMode.GRASP), 3.5]
    assert hand_command(Skill(name="o", hand="open")) == [float(HandMode.OPEN), 0.0]
    assert hand_command(Skill(name="k")) is None


def test_record_log_is_append_only_and_its_own_copy():
    log = RecordLog()
    record = Transition(0.5, "MOVE", "grasp", "user: trigger")
    longer = log + (record,)
    assert isinstance(longer, RecordLog) and longer == (record,) and log == ()
    assert copy.deepcopy(longer) is longer and copy.copy(longer) is longer
