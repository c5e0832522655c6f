"""Calibration (open loop → closed loop with error attenuation) and the decoder it gives, at
the default participant: held-out correlations, trigger sensitivity and false triggers."""

import dataclasses

import numpy as np
import pytest

from assistive_drake.experiments.calibration import calibrate, evaluate, run_session
from assistive_drake.hmi import (CalibrationParams, ClosedLoopParams, OpenLoopCenterOut,
                                 OpenLoopParams, SimulatedParticipantParams)
from assistive_drake.hmi.center_out_open_loop import PHASE_GRASP, OpenLoopSchedule


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def calibrated(request):
    params = CalibrationParams(dims=request.param)
    result = calibrate(params, seed=0)
    held_out = evaluate(result.decoder, result.trigger, result.participant,
                        dims=request.param, seed=123)
    return result, held_out


def quick(**kw):
    return CalibrationParams(open_loop=OpenLoopParams(blocks=1),
                             closed_loop=ClosedLoopParams(trials=2), closed_loop_runs=1, **kw)


@pytest.mark.slow
def test_held_out_correlation(calibrated):
    """Decoded vs intended velocity on a held-out center-out session, per axis: ≥ 0.9 in 2-D,
    ≥ 0.8 in 3-D (the issue's bar for the default participant)."""
    result, held_out = calibrated
    corr = np.array(held_out["correlation"])
    bar = 0.9 if result.params.dims == 2 else 0.8
    assert corr.size == result.params.dims
    assert np.all(corr >= bar), corr


@pytest.mark.slow
def test_trigger_sensitivity_and_false_triggers(calibrated):
    """≥ 95 % of intended triggers detected, ≤ 1 false trigger per minute, on the held-out
    session and over the whole closed-loop phase (where the cursor wanders: harder)."""
    result, held_out = calibrated
    score = held_out["trigger"]
    assert score["events"] >= 30
    assert score["sensitivity"] >= 0.95, score
    assert score["false_per_min"] <= 1.0, score
    events = sum(h["trigger"]["events"] for h in result.history)
    detected = sum(h["trigger"]["detected"] for h in result.history)
    false = sum(h["trigger"]["false_triggers"] for h in result.history)
    minutes = sum(h["trigger"]["minutes"] for h in result.history)
    assert detected / events >= 0.95 and false / minutes <= 1.0


@pytest.mark.slow
def test_open_loop_follows_the_listing_and_alpha_rises(calibrated):
    result, _ = calibrated
    p = result.params
    schedule = OpenLoopSchedule(dataclasses.replace(p.layout, dims=p.dims),
                                dataclasses.replace(p.open_loop, seed=0))
    log = result.open_loop
    assert log.t[-1] == pytest.approx(schedule.duration, abs=0.02)
    assert schedule.duration <= 5 * 60  # "usually did not exceed five minutes"
    # The logged phases are the schedule's (row j: the update at t_{j−1}).
    expected = [schedule.at(max(t - 0.02, 0.0))[4] for t in log.t[1:]]
    np.testing.assert_array_equal(log["phase"][1:, 0], expected)
    grasp_s = np.sum(log["phase"][:, 0] == PHASE_GRASP) * 0.02
    n = 4 if p.dims == 2 else 5
    assert grasp_s == pytest.approx(p.open_loop.blocks * n * p.open_loop.grasp_s, abs=0.05)
    # α: from 0 at the first closed-loop trial to 1 at the last, never decreasing.
    alpha = np.concatenate([run["alpha"][:, 0] for run in result.closed_loop])
    assert alpha[0] == 0.0 and alpha[-1] == 1.0 and np.all(np.diff(alpha) >= 0)
    assert [h["alpha"] for h in result.history] == [[0.0, 0.25], [0.25, 0.5], [0.5, 0.75],
                                                    [0.75, 1.0]]
    # The participant got to the targets in closed loop.
    acquired = sum(h["acquired"] for h in result.history)
    assert acquired >= 0.9 * sum(h["trials"] for h in result.history)


def test_calibration_is_reproducible_bit_for_bit():
    a, b = calibrate(quick(), seed=5), calibrate(quick(), seed=5)
    for name in ("A", "H", "W", "Q", "c"):
        np.testing.assert_array_equal(getattr(a.decoder, name), getattr(b.decoder, name))
    np.testing.assert_array_equal(a.trigger.coef, b.trigger.coef)
    np.testing.assert_array_equal(a.open_loop["spike_counts"], b.open_loop["spike_counts"])


def test_bad_params():
    with pytest.raises(ValueError, match="dims"):
        calibrate(CalibrationParams(dims=4))
    with pytest.raises(ValueError, match="fit_step_s"):
        calibrate(CalibrationParams(fit_step_s=0.0))


def test_session_starts_at_rest():
    """The participant sees the cursor at home from the first bin: no intention before the
    first target is shown (1 s) and perceived (+ 0.3 s reaction time) — but for a tiny pull
    back home when it sees the cursor start to leave (0.2 s visual delay) before it has
    perceived the new target."""
    log = run_session(OpenLoopCenterOut(params=OpenLoopParams(blocks=1)),
                      SimulatedParticipantParams())
    np.testing.assert_array_equal(log["velocity_intended"][log.t < 1.2], 0.0)
    assert np.abs(log["velocity_intended"][log.t < 1.3]).max() < 1e-4
    assert np.abs(log["velocity_intended"][log.t < 2.0]).max() > 0.01
