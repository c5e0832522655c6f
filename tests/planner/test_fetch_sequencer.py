"""FetchSequencer: the modes and their causes, the base goal from the object's pose, the hand
goals (pre-grasp, grasp), gating of the commands, hostile input; all its memory is in the
context (a second simulation of the same diagram records the same transitions)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.hand import GraspState, HandMode
from assistive_drake.planner import FetchMode, FetchParams, FetchSequencer, Transition

X_BC = RigidTransform(RotationMatrix(np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]])),
                      [-0.18, 0.0, 1.28])  # looking forward along the base's x
PARAMS = FetchParams(standoff=[0.88, 0.0], grasp_offset=[0.0, 0.0, 0.1],
                     pregrasp_distance=0.08, grasp_wait=0.5, settle_time=0.05, period=0.01)


def vec(X):
    return np.r_[X.rotation().ToQuaternion().wxyz(), X.translation()]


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

    def __init__(self):
        self.seq = FetchSequencer(X_BC, PARAMS)
        self.simulator = Simulator(self.seq)
        self.context = self.simulator.get_mutable_context()
        self.t = 0.0

    def step(self, n=1, **overrides):
        for _ in range(n):
            for name, value in inputs(**overrides).items():
                getattr(self.seq, f"get_input_port_{name}")().FixValue(self.context, value)
            self.simulator.AdvanceTo(self.t + 1e-6)  # the update at self.t
            self.t += PARAMS.period

    def out(self, name):
        return getattr(self.seq, f"get_output_port_{name}")().Eval(self.context).copy()

    @property
    def mode(self):
        assert self.seq.mode(self.context) == FetchMode(int(self.out("mode")[0]))
        return self.seq.mode(self.context)

    def causes(self):
        return [t.cause.split(":")[0] for t in self.seq.transitions(self.context)]


def test_ports():
    seq = FetchSequencer(X_BC, PARAMS)
    names = ["trigger", "X_CO", "X_WO", "vvs_valid", "base_pose", "base_v_command",
             "base_done", "arm_V_WT_commanded", "arm_done", "grasp_state"]
    assert [seq.get_input_port(i).get_name() for i in range(seq.num_input_ports())] == names
    assert {seq.get_output_port(i).get_name() for i in range(seq.num_output_ports())} == {
        "base_pose_desired", "v_command", "X_WT_goal", "V_WT_commanded", "hand_command",
        "mode"}


def test_the_whole_sequence():
    run = Run()
    run.step(5)
    assert run.mode == FetchMode.WAIT_FOR_GESTURE
    np.testing.assert_array_equal(run.out("v_command"), [0.0, 0.0])  # gated
    run.step(1, trigger=[1.0])
    assert run.mode == FetchMode.BASE_SERVO
    run.step(1)
    # Goal: the object at (2.2, 0) minus the standoff along heading 0.
    np.testing.assert_allclose(run.out("base_pose_desired"), [1.32, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(run.out("v_command"), [0.3, 0.1])  # passes through
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    # Done far from the goal: not accepted (the goal still follows the estimate).
    run.step(1, base_done=[1.0])
    assert run.mode == FetchMode.BASE_SERVO
    # At the goal: the object is 0.88 m ahead in the base frame.
    at_goal = dict(base_pose=[1.32, 0.0, 0.0], X_WO=vec(RigidTransform([2.2, 0, 0.75])),
                   X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
    run.step(1, **at_goal, base_done=[1.0])
    assert run.mode == FetchMode.ARM_PREGRASP
    goal = run.out("X_WT_goal")
    # Pre-grasp in the base frame: the bottle's centre (0.88, 0, 0.85), 8 cm back along +x;
    # hand x up, z forward.
    np.testing.assert_allclose(goal[4:], [0.80, 0.0, 0.85], atol=1e-12)
    R = RotationMatrix(np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]))
    assert abs(goal[:4] @ R.ToQuaternion().wxyz()) == pytest.approx(1.0)
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    np.testing.assert_array_equal(run.out("v_command"), [0.0, 0.0])
    run.step(3, **at_goal, arm_done=[1.0])
    assert run.mode == FetchMode.ARM_APPROACH
    np.testing.assert_allclose(run.out("X_WT_goal")[4:], [0.88, 0.0, 0.85], atol=1e-12)
    run.step(3, **at_goal, arm_done=[1.0])
    assert run.mode == FetchMode.ARM_APPROACH  # settling inside the thresholds
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.arange(6.0))
    run.step(5, **at_goal, arm_done=[1.0])
    assert run.mode == FetchMode.GRASP
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    run.step(60, **at_goal, grasp_state=[GraspState.VALID])
    assert run.mode == FetchMode.DONE
    times = run.seq.times(run.context)
    assert times["trigger"] < times["base_done"] < times["arm_done"] < times["done"]
    assert run.causes() == ["user", "sensor", "sensor", "sensor", "sensor"]
    transitions = run.seq.transitions(run.context)
    assert [t.mode for t in transitions] == [
        FetchMode.BASE_SERVO, FetchMode.ARM_PREGRASP, FetchMode.ARM_APPROACH, FetchMode.GRASP,
        FetchMode.DONE]
    assert transitions[0].t == times["trigger"] and transitions[-1].t == times["done"]
    assert transitions[-1].cause == "sensor: grasp state VALID"


def test_the_hand_closes_after_settle_time_within_the_thresholds():
    run = Run()
    run.step(1, trigger=[1.0])
    at_goal = dict(base_pose=[1.32, 0.0, 0.0], base_done=[1.0],
                   X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
    run.step(1, **at_goal)
    run.step(4, **at_goal, arm_done=[1.0])
    assert run.mode == FetchMode.ARM_APPROACH
    run.step(4, **at_goal, arm_done=[1.0])
    run.step(1, **at_goal, arm_done=[0.0])  # out of the thresholds again: starts over
    assert run.mode == FetchMode.ARM_APPROACH
    steps = 0
    while run.mode == FetchMode.ARM_APPROACH:
        run.step(1, **at_goal, arm_done=[1.0])
        steps += 1
    assert run.mode == FetchMode.GRASP
    assert PARAMS.settle_time <= (steps - 1) * PARAMS.period + 1e-9 <= PARAMS.settle_time + 0.011
    assert run.seq.transitions(run.context)[-1].cause.endswith("for 0.05 s")


def test_invalid_grasp_fails():
    run = Run()
    run.step(1, trigger=[1.0])
    at_goal = dict(base_pose=[1.32, 0.0, 0.0], base_done=[1.0], arm_done=[1.0],
                   X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
    run.step(80, **at_goal, grasp_state=[GraspState.NOT_ENCLOSED])
    assert run.mode == FetchMode.FAILED
    assert run.seq.transitions(run.context)[-1].cause == "sensor: grasp state NOT_ENCLOSED"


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


def test_initial_state_and_abstract_mode():
    seq = FetchSequencer(X_BC, PARAMS)
    context = seq.CreateDefaultContext()
    assert seq.mode(context) == FetchMode.WAIT_FOR_GESTURE
    assert seq.transitions(context) == ()
    assert context.num_abstract_states() == 2
    assert all(v is None for v in seq.times(context).values())
    np.testing.assert_array_equal(seq.get_output_port_hand_command().Eval(context),
                                  [HandMode.OPEN, 0.0])


def _scripted_diagram():
    """The sequencer fed constants: the trigger up, the object seen at the goal, both servos
    done, a valid grasp — it runs through every mode to DONE."""
    builder = DiagramBuilder()
    seq = builder.AddNamedSystem("fetch_sequencer", FetchSequencer(X_BC, PARAMS))
    values = inputs(trigger=[1.0], base_pose=[1.32, 0.0, 0.0], base_done=[1.0],
                    arm_done=[1.0], grasp_state=[GraspState.VALID],
                    X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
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
        assert seq.mode(context) == FetchMode.DONE
    assert len(records[0]) == 5
    assert records[0] == records[1]
    assert all(isinstance(t, Transition) for t in records[0])


def test_a_cloned_context_keeps_its_own_record():
    run = Run()
    run.step(2, trigger=[1.0])
    clone = run.context.Clone()
    run.step(1, base_pose=[1.32, 0.0, 0.0], base_done=[1.0],
             X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
    assert run.mode == FetchMode.ARM_PREGRASP
    assert len(run.seq.transitions(run.context)) == 2
    assert len(run.seq.transitions(clone)) == 1
    assert run.seq.mode(clone) == FetchMode.BASE_SERVO
