"""OpenLoopCenterOut follows the paper's listing: targets, permutations, timing, grasp."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from assistive_drake.hmi import CenterOutLayout, OpenLoopCenterOut, OpenLoopParams, OpenLoopSchedule
from assistive_drake.hmi.center_out_open_loop import PHASE_GRASP, PHASE_OUT


def test_targets_2d_and_3d():
    c = np.array([0.55, 0.0, 0.95])
    t2 = CenterOutLayout(dims=2).targets()
    assert t2.shape == (4, 3)
    np.testing.assert_allclose(np.linalg.norm(t2 - c, axis=1), 0.15)  # equidistant
    np.testing.assert_allclose(t2[:, 2], c[2])                          # in a plane
    np.testing.assert_allclose(t2.mean(axis=0), c)                      # around the center
    t3 = CenterOutLayout(dims=3).targets()
    assert t3.shape == (5, 3)
    np.testing.assert_allclose(t3[4], c + [0, 0, 0.15])                 # the fifth above it


@pytest.mark.parametrize("dims", [2, 3])
def test_schedule_is_the_listing(dims):
    p = OpenLoopParams(blocks=3, move_s=2.0, pause_s=1.0, grasp_s=1.5, start_s=1.0, seed=4)
    s = OpenLoopSchedule(CenterOutLayout(dims=dims), p)
    n = 4 if dims == 2 else 5
    # Every block is a permutation of the targets (Ap = randperm(A)), seeded.
    assert s.order.shape == (3, n)
    for block in s.order:
        assert sorted(block) == list(range(n))
    np.testing.assert_array_equal(OpenLoopSchedule(CenterOutLayout(dims=dims), p).order,
                                  s.order)
    # The body of the loop, in order: out, pause, back, grasp, pause.
    kinds = [seg.kind for seg in s.segments]
    assert kinds == ["rest"] + ["out", "rest", "back", "grasp", "rest"] * (3 * n)
    durations = {"out": 2.0, "back": 2.0, "grasp": 1.5}
    for seg, nxt in zip(s.segments, s.segments[1:]):
        assert nxt.t0 == pytest.approx(seg.t1)  # contiguous
    for seg in s.segments[1:]:
        assert seg.t1 - seg.t0 == pytest.approx(durations.get(seg.kind, 1.0))
    assert s.duration == pytest.approx(1.0 + 3 * n * 7.5)
    # Targets visited in the permutation order; out starts at the center, back ends there.
    targets = CenterOutLayout(dims=dims).targets()
    outs = [seg for seg in s.segments if seg.kind == "out"]
    np.testing.assert_array_equal([seg.target for seg in outs], s.order.reshape(-1))
    for seg in outs:
        np.testing.assert_allclose(seg.end, targets[seg.target])
        np.testing.assert_allclose(seg.start, [0.55, 0.0, 0.95])


def test_without_grasp_training():
    s = OpenLoopSchedule(CenterOutLayout(), OpenLoopParams(blocks=1, grasp_training=False))
    assert "grasp" not in [seg.kind for seg in s.segments]


def test_minimum_jerk_motion():
    s = OpenLoopSchedule(CenterOutLayout(), OpenLoopParams(blocks=1, seed=0))
    out = next(seg for seg in s.segments if seg.kind == "out")
    mid = 0.5 * (out.t0 + out.t1)
    p, goal, cue, v, phase, target = s.at(mid)
    a, b = np.asarray(out.start), np.asarray(out.end)
    np.testing.assert_allclose(p, 0.5 * (a + b), atol=1e-12)           # s(½) = ½
    np.testing.assert_allclose(v, 1.875 * (b - a) / 2.0, atol=1e-12)  # peak 15/8 · Δ/T
    assert phase == PHASE_OUT and cue == 0.0
    np.testing.assert_allclose(goal, b)
    np.testing.assert_allclose(s.at(out.t0)[3], 0.0, atol=1e-12)
    grasp = next(seg for seg in s.segments if seg.kind == "grasp")
    assert s.at(grasp.t0 + 0.1)[2] == 1.0 and s.at(grasp.t0 + 0.1)[4] == PHASE_GRASP


def test_system_outputs_follow_the_schedule():
    task = OpenLoopCenterOut(CenterOutLayout(dims=3), OpenLoopParams(blocks=1, seed=2))
    assert [task.get_output_port(i).get_name() for i in range(task.num_output_ports())] == [
        "p_WT", "p_WG", "trigger_cue", "velocity_label", "phase"]
    builder = DiagramBuilder()
    builder.AddSystem(task)
    log = LogVectorOutput(task.get_output_port_p_WT(), builder, 0.02)
    cue = LogVectorOutput(task.get_output_port_trigger_cue(), builder, 0.02)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(task.schedule.duration)
    data = log.FindLog(sim.get_context())
    t = data.sample_times()
    # Row j is the update at t_{j−1}.
    expected = np.array([task.schedule.at(max(x - 0.02, 0.0))[0] for x in t])
    np.testing.assert_allclose(data.data().T[1:], expected[1:], atol=1e-12)
    # The hand is closed (cue) for GRASP_TIME per target: 5 × 1 s.
    assert cue.FindLog(sim.get_context()).data().sum() * 0.02 == pytest.approx(5.0, abs=0.05)


def test_bad_params():
    with pytest.raises(ValueError, match="dims"):
        OpenLoopSchedule(CenterOutLayout(dims=4), OpenLoopParams())
    with pytest.raises(ValueError, match="move_s"):
        OpenLoopSchedule(CenterOutLayout(), OpenLoopParams(move_s=0.0))
