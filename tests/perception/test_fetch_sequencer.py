"""FetchSequencer: the modes and their causes, the base goal from the object's pose, the hand
goals (pre-grasp, grasp), gating of the commands, hostile input."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from assistive_drake.perception.fetch_sequencer import FetchMode, FetchParams, FetchSequencer

from perception_fixtures import FrameRunner

X_BC = RigidTransform(RotationMatrix(np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]])),
                      [-0.18, 0.0, 1.28])  # looking forward along the base's x
PARAMS = FetchParams(standoff=[0.88, 0.0], grasp_offset=[0.0, 0.0, 0.1],
                     pregrasp_distance=0.08, grasp_wait=0.5, period=0.01)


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
    def __init__(self):
        self.seq = FetchSequencer(X_BC, PARAMS)
        self.runner = FrameRunner(self.seq)
        self.t = 0.0

    def step(self, n=1, **overrides):
        for _ in range(n):
            self.runner.feed(self.t, **inputs(**overrides))
            self.t += PARAMS.period

    def out(self, name):
        return self.runner.output(name)

    @property
    def mode(self):
        return FetchMode(int(self.out("mode")[0]))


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
    assert run.mode == FetchMode.GRASP
    np.testing.assert_array_equal(run.out("hand_command"), [2.0, 2.0])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    run.step(60, **at_goal, grasp_state=[1.0])
    assert run.mode == FetchMode.DONE
    times = run.seq.times(run.runner.context)
    assert times["trigger"] < times["base_done"] < times["arm_done"] < times["done"]
    causes = [cause.split(":")[0] for _, _, cause in run.seq.transitions]
    assert causes == ["user", "sensor", "sensor", "sensor", "sensor"]


def test_invalid_grasp_fails():
    run = Run()
    run.step(1, trigger=[1.0])
    at_goal = dict(base_pose=[1.32, 0.0, 0.0], base_done=[1.0], arm_done=[1.0],
                   X_CO=vec(X_BC.inverse().multiply(RigidTransform([0.88, 0.0, 0.75]))))
    run.step(80, **at_goal, grasp_state=[2.0])
    assert run.mode == FetchMode.FAILED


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
