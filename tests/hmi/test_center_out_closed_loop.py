"""ClosedLoopCenterOut: acquisition, 20 s time limit and repositioning, α ramp, grasp cue."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, MatrixGain

from assistive_drake.hmi import CenterOutLayout, ClosedLoopCenterOut, ClosedLoopParams
from assistive_drake.hmi.center_out_open_loop import PHASE_BACK, PHASE_OUT


def run(params, dims=2, gain=None, command=None):
    """gain: command = gain · target_direction (a perfect user); else a constant command."""
    builder = DiagramBuilder()
    task = builder.AddSystem(ClosedLoopCenterOut(CenterOutLayout(dims=dims), params))
    if gain is not None:
        k = builder.AddSystem(MatrixGain(gain * np.eye(dims)))
        builder.Connect(task.get_output_port_target_direction(), k.get_input_port())
        builder.Connect(k.get_output_port(), task.get_input_port_velocity_command())
    else:
        src = builder.AddSystem(ConstantVectorSource(command))
        builder.Connect(src.get_output_port(), task.get_input_port_velocity_command())
    names = ("p_WT", "p_WG", "alpha", "phase", "progress", "trigger_cue")
    logs = {n: LogVectorOutput(getattr(task, f"get_output_port_{n}")(), builder, 0.02)
            for n in names}
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(task.max_duration())
    return task, {n: log.FindLog(sim.get_context()).data().T for n, log in logs.items()}


def test_ports():
    task = ClosedLoopCenterOut(CenterOutLayout(dims=3))
    assert task.get_input_port_velocity_command().size() == 3
    assert [task.get_output_port(i).get_name() for i in range(task.num_output_ports())] == [
        "p_WT", "p_WG", "trigger_cue", "target_direction", "alpha", "phase", "progress"]
    assert task.get_output_port_target_direction().size() == 3


def test_a_perfect_user_acquires_every_target_and_alpha_rises():
    params = ClosedLoopParams(trials=6, alpha=[0.0, 1.0], seed=3)
    task, log = run(params, gain=3.0)
    progress = log["progress"][-1]
    assert progress[1] == 12 and progress[2] == 0 and progress[3] == 1  # 6 out + 6 back
    alpha = log["alpha"][:, 0]
    assert alpha[0] == 0.0 and alpha[-1] == 1.0 and np.all(np.diff(alpha) >= 0)
    np.testing.assert_allclose(np.unique(alpha), np.linspace(0, 1, 6))
    # Every peripheral target of the seeded order is visited, goals are targets or home.
    targets = CenterOutLayout(dims=2).targets()
    out_goals = log["p_WG"][log["phase"][:, 0] == PHASE_OUT]
    visited = [int(np.argmin(np.linalg.norm(targets - g, axis=1))) for g in
               out_goals[np.r_[True, np.any(np.diff(out_goals, axis=0) != 0, axis=1)]]]
    assert visited == list(task.target_order)
    # Home again, the hand closes for grasp_s (the trigger cue) after every trial.
    assert log["trigger_cue"].sum() * 0.02 == pytest.approx(6 * params.grasp_s, abs=0.05)


def test_time_limit_repositions_exactly_on_the_target():
    params = ClosedLoopParams(trials=2, time_limit_s=3.0, grasp_training=False)
    task, log = run(params, command=[0.0, 0.0])
    progress = log["progress"][-1]
    assert progress[1] == 0 and progress[2] == 4  # every movement timed out
    phase = log["phase"][:, 0]
    # Each movement lasts exactly the time limit (150 bins).
    moving = np.isin(phase, (PHASE_OUT, PHASE_BACK)).astype(int)
    runs = np.diff(np.concatenate([[0], moving, [0]]))
    lengths = np.flatnonzero(runs == -1) - np.flatnonzero(runs == 1)
    np.testing.assert_array_equal(lengths, 150)
    # After a time-out the cursor sits exactly on the goal.
    ends = np.flatnonzero(runs == -1)
    for j in ends:
        np.testing.assert_array_equal(log["p_WT"][j], log["p_WG"][j - 1])


def test_non_finite_commands_do_not_move_the_cursor():
    params = ClosedLoopParams(trials=1, time_limit_s=1.0)
    task, log = run(params, command=[np.nan, np.inf])
    assert np.all(np.isfinite(log["p_WT"]))
    moving = np.isin(log["phase"][:, 0], (PHASE_OUT,))
    np.testing.assert_array_equal(log["p_WT"][moving], np.tile([0.55, 0, 0.95],
                                                                (moving.sum(), 1)))


def test_bad_params():
    with pytest.raises(ValueError, match="alpha"):
        ClosedLoopCenterOut(params=ClosedLoopParams(alpha=[0.0, 2.0]))
    with pytest.raises(ValueError, match="trials"):
        ClosedLoopCenterOut(params=ClosedLoopParams(trials=0))
