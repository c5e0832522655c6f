"""FetchSequencer: the stages of the ``fetch`` skill library and their causes, the base goal from
the object's pose, the hand goals (pre-grasp, grasp), gating of the commands, a held-for exit,
the failure stage, a stage added by editing the library file, the libraries it refuses,
hostile input; all its memory is in the context (a second simulation of the same diagram
records the same transitions)."""

import dataclasses
import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.hand import GraspState, HandMode
from assistive_drake.planner import (FREE, WAIT, FetchParams, FetchSequencer, Skill,
                                     SkillExit, SkillWhen, Transition, load_library)
from assistive_drake.planner.skills import library_path
from assistive_drake.validation import ScenarioError

X_BC = RigidTransform(RotationMatrix(np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]])),
                      [-0.18, 0.0, 1.28])  # looking forward along the base's x
PARAMS = FetchParams(standoff=[0.88, 0.0], grasp_offset=[0.0, 0.0, 0.1], period=0.01)
SHIPPED = ["base_servo", "arm_pregrasp", "arm_approach", "grasp", "done", "failed"]


def vec(X):
    return np.r_[X.rotation().ToQuaternion().wxyz(), X.translation()]


#: The base at its goal (1.32, 0, 0), done, the object seen 0.88 m ahead.
AT_GOAL = dict(base_pose=[1.32, 0.0, 0.0], base_done=[1.0],
               X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))


def inputs(**overrides):
    """Defaults: no trigger, a valid VVS of the bottle 2.4 m ahead, the base at the origin."""
    X_WO = RigidTransform([2.2, 0.0, 0.75])
    values = dict(trigger=[0.0], X_CO=vec(X_BC.inverse().multiply(X_WO)), X_WO=vec(X_WO),
                  vvs_valid=[1.0], base_pose=[0.0, 0.0, 0.0], base_v_command=[0.3, 0.1],
                  base_done=[0.0], arm_V_WT_commanded=np.arange(6.0), arm_done=[0.0],
                  grasp_state=[0.0])
    values.update(overrides)
    return values


class Run:
    """The sequencer alone, one period at a time, with the inputs of each period fixed."""

    def __init__(self, library=None):
        self.seq = FetchSequencer(X_BC, PARAMS, library=library)
        self.simulator = Simulator(self.seq)
        self.context = self.simulator.get_mutable_context()
        self.t = 0.0

    def step(self, n=1, **overrides):
        for _ in range(n):
            for name, value in inputs(**overrides).items():
                getattr(self.seq, f"get_input_port_{name}")().FixValue(self.context, value)
            self.simulator.AdvanceTo(self.t + 1e-6)  # the update at self.t
            self.t += PARAMS.period

    def until(self, mode, limit=200, **overrides):
        """Steps until the mode changes from ``mode``; the number of steps."""
        for n in range(1, limit + 1):
            self.step(1, **overrides)
            if self.mode != mode:
                return n
        raise AssertionError(f"still {mode} after {limit} steps")

    def out(self, name):
        return getattr(self.seq, f"get_output_port_{name}")().Eval(self.context).copy()

    @property
    def mode(self):
        assert self.seq.mode(self.context) == self.seq.mode_names[int(self.out("mode")[0])]
        return self.seq.mode(self.context)

    def causes(self):
        return [t.cause for t in self.seq.transitions(self.context)]

    def to_approach(self):
        """Trigger, base servo at its goal, pre-grasp done: in ``arm_approach``."""
        self.step(1, trigger=[1.0])
        self.step(1, **AT_GOAL)  # the goal is set
        self.until("base_servo", **AT_GOAL)
        self.until("arm_pregrasp", **AT_GOAL, arm_done=[1.0])
        assert self.mode == "arm_approach"


def test_ports():
    seq = FetchSequencer(X_BC, PARAMS)
    names = ["trigger", "X_CO", "X_WO", "vvs_valid", "base_pose", "base_v_command",
             "base_done", "arm_V_WT_commanded", "arm_done", "grasp_state"]
    assert [seq.get_input_port(i).get_name() for i in range(seq.num_input_ports())] == names
    assert {seq.get_output_port(i).get_name() for i in range(seq.num_output_ports())} == {
        "base_pose_desired", "v_command", "X_WT_goal", "V_WT_commanded", "hand_command",
        "mode"}


def test_the_modes_come_from_the_shipped_library():
    seq = FetchSequencer(X_BC, PARAMS)
    assert seq.library.names == SHIPPED
    assert seq.mode_names == [WAIT] + SHIPPED
    grasp = seq.library.skills[3]  # written as the assisted library's grasp
    assert (grasp.hand, grasp.grasp_force) == ("grasp", 2.0)
    assert [(e.condition, e.after_s, e.next) for e in grasp.exits] == [
        ("grasp_valid", 0.8, "done"), ("grasp_invalid", 0.8, "failed")]


def test_the_whole_sequence():
    run = Run()
    run.step(5)
    assert run.mode == WAIT
    np.testing.assert_array_equal(run.out("v_command"), [0.0, 0.0])  # gated
    run.step(1, trigger=[1.0])
    assert run.mode == "base_servo"
    run.step(1)
    # Goal: the object at (2.2, 0) minus the standoff along heading 0.
    np.testing.assert_allclose(run.out("base_pose_desired"), [1.32, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(run.out("v_command"), [0.3, 0.1])  # passes through
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    # Done far from the goal: not accepted (the goal still follows the estimate).
    run.step(1, base_done=[1.0])
    assert run.mode == "base_servo"
    run.step(1, **AT_GOAL)
    assert run.mode == "arm_pregrasp"
    goal = run.out("X_WT_goal")
    # Pre-grasp in the base frame: the bottle's centre (0.88, 0, 0.85), the library's 13 cm
    # back along +x; hand x up, z forward.
    np.testing.assert_allclose(goal[4:], [0.75, 0.0, 0.85], atol=1e-12)
    R = RotationMatrix(np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]))
    assert abs(goal[:4] @ R.ToQuaternion().wxyz()) == pytest.approx(1.0)
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    np.testing.assert_array_equal(run.out("v_command"), [0.0, 0.0])
    run.step(1, **AT_GOAL, arm_done=[1.0])  # the done flag of the last goal: not yet
    assert run.mode == "arm_pregrasp"
    run.step(2, **AT_GOAL, arm_done=[1.0])  # more than two periods
    assert run.mode == "arm_approach"
    np.testing.assert_allclose(run.out("X_WT_goal")[4:], [0.88, 0.0, 0.85], atol=1e-12)
    run.step(3, **AT_GOAL, arm_done=[1.0])
    assert run.mode == "arm_approach"  # settling inside the thresholds
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    run.until("arm_approach", **AT_GOAL, arm_done=[1.0])
    assert run.mode == "grasp"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    steps = run.until("grasp", **AT_GOAL, grasp_state=[GraspState.VALID])
    assert steps == 80  # after_s: 0.8
    assert run.mode == "done" and run.seq.outcome(run.context) == "success"
    times = run.seq.times(run.context)
    assert times["trigger"] < times["base_done"] < times["arm_done"] < times["done"]
    transitions = run.seq.transitions(run.context)
    assert [t.target for t in transitions] == SHIPPED[:5]
    assert run.causes() == [
        "user: trigger", "sensor: base_done (Algorithm 2's thresholds)",
        "sensor: arm_done (Algorithm 3's thresholds)",
        "sensor: arm_done (Algorithm 3's thresholds) for 0.3 s", "sensor: grasp_valid (VALID)"]
    assert transitions[0].t == times["trigger"] and transitions[-1].t == times["done"]
    assert transitions[1].t == times["base_done"] and transitions[3].t == times["arm_done"]
    run.step(10, **AT_GOAL, grasp_state=[GraspState.NOT_ENCLOSED])  # final: stays
    assert run.mode == "done" and len(run.seq.transitions(run.context)) == 5


def test_a_held_exit_starts_over_when_its_condition_drops():
    run = Run()
    run.to_approach()
    run.step(25, **AT_GOAL, arm_done=[1.0])
    assert run.mode == "arm_approach"
    run.step(1, **AT_GOAL, arm_done=[0.0])  # out of the thresholds again: starts over
    assert run.mode == "arm_approach"
    steps = run.until("arm_approach", **AT_GOAL, arm_done=[1.0])
    assert run.mode == "grasp"
    assert (steps - 1) * PARAMS.period == pytest.approx(0.3)  # held_s from the first period
    assert run.causes()[-1].endswith("for 0.3 s")


def test_an_invalid_grasp_goes_to_the_failure_stage():
    run = Run()
    run.to_approach()
    run.until("arm_approach", **AT_GOAL, arm_done=[1.0])
    run.until("grasp", **AT_GOAL, grasp_state=[GraspState.NOT_ENCLOSED])
    assert run.mode == "failed" and run.seq.outcome(run.context) == "failure"
    assert run.causes()[-1] == "sensor: grasp_invalid (NOT_ENCLOSED)"
    assert run.seq.times(run.context)["done"] == run.seq.transitions(run.context)[-1].t


def test_an_exit_to_free_waits_for_the_trigger_again():
    library = load_library("fetch")
    grasp = library.skills[3]  # an invalid grasp: start over
    library.skills[3] = dataclasses.replace(grasp, exits=[
        grasp.exits[0], dataclasses.replace(grasp.exits[1], next=FREE)])
    run = Run(library)
    run.to_approach()
    run.until("arm_approach", **AT_GOAL, arm_done=[1.0])
    run.until("grasp", **AT_GOAL, grasp_state=[GraspState.NOT_ENCLOSED])
    assert run.mode == WAIT
    run.step(3, **AT_GOAL)
    assert run.mode == WAIT
    run.step(1, trigger=[1.0])
    assert run.mode == "base_servo"


LIFT = """\
- name: lift
  description: lift the grasped bottle 10 cm
  servo: arm
  lift_m: 0.10
  exits:
  - {condition: arm_done, next: done}
  - {condition: timeout, after_s: 5.0, next: failed}
"""


def test_a_stage_added_in_the_library_file_runs_without_code_changes(tmp_path):
    text = library_path("fetch").read_text()
    text = text.replace("{condition: grasp_valid, after_s: 0.8, next: done}",
                        "{condition: grasp_valid, after_s: 0.8, next: lift}")
    path = tmp_path / "fetch_lift.skills.yaml"
    path.write_text(text + LIFT)
    run = Run(load_library(str(path)))
    assert run.seq.mode_names[-1] == "lift"
    run.to_approach()
    run.until("arm_approach", **AT_GOAL, arm_done=[1.0])
    grasp_goal = run.out("X_WT_goal")
    run.until("grasp", **AT_GOAL, grasp_state=[GraspState.VALID])
    assert run.mode == "lift"
    np.testing.assert_allclose(run.out("X_WT_goal")[4:], grasp_goal[4:] + [0, 0, 0.10],
                               atol=1e-12)
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])  # kept
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    run.until("lift", **AT_GOAL, arm_done=[1.0])
    assert run.mode == "done" and run.seq.outcome(run.context) == "success"
    assert [t.target for t in run.seq.transitions(run.context)][-2:] == ["lift", "done"]
    times = run.seq.times(run.context)  # arm_done: the hand closed, not the lift's end
    assert times["arm_done"] == run.seq.transitions(run.context)[3].t


def _refused(change):
    library = load_library("fetch")
    change(library.skills)
    with pytest.raises(ScenarioError) as info:
        FetchSequencer(X_BC, PARAMS, library=library)
    message = str(info.value)
    assert "\n" not in message
    return message


def _set(skills, i, name, value):
    """Skill ``i`` with ``name`` = ``value`` (skills are frozen; the list is not)."""
    skills[i] = dataclasses.replace(skills[i], **{name: value})


@pytest.mark.parametrize("change, message", [
    (lambda s: _set(s, 0, "velocity", [0.1, 0.0, 0.0]),
     "skills[0] (base_servo).velocity: not supported by FetchSequencer (got [0.1, 0.0, 0.0])"),
    (lambda s: _set(s, 3, "orientation", "tilt"),
     "skills[3] (grasp).orientation: not supported by FetchSequencer (got 'tilt')"),
    (lambda s: _set(s, 3, "payload", "set"),
     "skills[3] (grasp).payload: not supported by FetchSequencer (got 'set')"),
    (lambda s: _set(s, 0, "when", SkillWhen(near="object")),
     "skills[0] (base_servo).when.near: not supported by FetchSequencer (got 'object')"),
    (lambda s: s[3].exits.insert(0, SkillExit("contact", "failed")),
     "skills[3] (grasp).exits[0].condition: not supported by FetchSequencer (got 'contact')"),
    (lambda s: s[1].exits.append(SkillExit("trigger", "arm_approach")),
     "skills[1] (arm_pregrasp).exits[1].condition: not supported by FetchSequencer "
     "(got 'trigger')"),
    (lambda s: s.append(Skill(name=WAIT, exits=[SkillExit("timeout", "done")])),
     f"skills[6] ({WAIT}).name: expected a name other than the waiting mode's"),
    # The library's own checks.
    (lambda s: _set(s, 3, "exits", [SkillExit("arm_done", "done")]),
     "skills[3] (grasp).exits[0].condition: arm_done needs servo: arm"),
])
def test_it_refuses_what_it_cannot_run(change, message):
    assert _refused(change) == f"FetchSequencer: {message}"


def test_hostile_vision_does_not_move_the_goal():
    run = Run()
    run.step(2, trigger=[1.0])
    goal = run.out("base_pose_desired")
    run.step(3, X_WO=np.full(7, np.nan), X_CO=np.full(7, np.inf))
    np.testing.assert_array_equal(run.out("base_pose_desired"), goal)
    run.step(3, vvs_valid=[0.0], X_WO=vec(RigidTransform([9.0, 9.0, 0.0])))
    np.testing.assert_array_equal(run.out("base_pose_desired"), goal)
    run.step(1, base_v_command=[np.nan, 1.0])
    np.testing.assert_array_equal(run.out("v_command"), [0.0, 0.0])
    for name in ("base_pose_desired", "X_WT_goal", "hand_command", "mode"):
        assert np.all(np.isfinite(run.out(name)))


def test_an_arm_stage_without_an_object_estimate_keeps_the_arm_still():
    library = load_library("fetch")
    library.skills[0] = dataclasses.replace(library.skills[0], when=None)
    library.skills[1] = dataclasses.replace(library.skills[1], when=SkillWhen())  # the arm
    # first: nothing seen yet
    run = Run(library)
    run.step(1, trigger=[1.0], vvs_valid=[0.0])
    assert run.mode == "arm_pregrasp"
    run.step(5, vvs_valid=[0.0], arm_done=[1.0])
    assert run.mode == "arm_pregrasp"
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    run.step(1, **AT_GOAL, arm_done=[1.0])  # the first estimate sets the goal
    np.testing.assert_allclose(run.out("X_WT_goal")[4:], [0.75, 0.0, 0.85], atol=1e-12)
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    run.step(1, **AT_GOAL, arm_done=[1.0])  # the done flag of the old goal: not yet
    assert run.mode == "arm_pregrasp"
    run.step(2, **AT_GOAL, arm_done=[1.0])  # two periods after the goal
    assert run.mode == "arm_approach"


def test_initial_state_and_abstract_mode():
    seq = FetchSequencer(X_BC, PARAMS)
    context = seq.CreateDefaultContext()
    assert seq.mode(context) == WAIT and seq.outcome(context) == "none"
    assert seq.transitions(context) == ()
    assert context.num_abstract_states() == 2
    assert all(v is None for v in seq.times(context).values())
    np.testing.assert_array_equal(seq.get_output_port_hand_command().Eval(context),
                                  [HandMode.OPEN, 0.0])


def _scripted_diagram():
    """The sequencer fed constants: the trigger up, the object seen at the goal, both servos
    done, a valid grasp — it runs through every stage to done."""
    builder = DiagramBuilder()
    seq = builder.AddNamedSystem("fetch_sequencer", FetchSequencer(X_BC, PARAMS))
    values = inputs(trigger=[1.0], **AT_GOAL, arm_done=[1.0], grasp_state=[GraspState.VALID])
    for name, value in values.items():
        source = builder.AddNamedSystem(name, ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(),
                        getattr(seq, f"get_input_port_{name}")())
    return builder.Build(), seq


def test_simulating_the_same_diagram_twice_gives_identical_transitions():
    diagram, seq = _scripted_diagram()
    records = []
    for _ in range(2):
        simulator = Simulator(diagram)  # a fresh default context of the same diagram
        simulator.AdvanceTo(1.5)
        context = seq.GetMyContextFromRoot(simulator.get_context())
        records.append(seq.transitions(context))
        assert seq.mode(context) == "done"
    assert len(records[0]) == 5
    assert records[0] == records[1]
    assert all(isinstance(t, Transition) for t in records[0])


def test_a_cloned_context_keeps_its_own_record():
    run = Run()
    run.step(2, trigger=[1.0])
    clone = run.context.Clone()
    run.step(1, **AT_GOAL)
    assert run.mode == "arm_pregrasp"
    assert len(run.seq.transitions(run.context)) == 2
    assert len(run.seq.transitions(clone)) == 1
    assert run.seq.mode(clone) == "base_servo"
