"""ApproachGoals: each goal moved onto its approach line, ``lookahead`` ahead of the hand."""

import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from assistive_drake.planner.approach_goals import ApproachGoals, approach_points
from assistive_drake.validation import ScenarioError


def hand(p, yaw_deg=0.0):
    """A hand whose approach (z) is horizontal along yaw (0: world +x)."""
    R = RotationMatrix.MakeZRotation(math.radians(yaw_deg)) @ RotationMatrix.MakeYRotation(
        math.pi / 2)
    return np.r_[R.ToQuaternion().wxyz(), p]


def test_points_by_hand():
    X = hand([0.0, 0.0, 0.9])  # approach +x
    goals = [[0.20, 0.10, 0.8], [0.02, -0.05, 0.8], [np.nan, 0.0, 0.0]]
    got = approach_points(X, goals, 0.03)
    # 0.20 along: the line point 0.03 ahead of the hand's projection (x = 0) is x = 0.03.
    np.testing.assert_allclose(got[0], [0.03, 0.10, 0.8], atol=1e-12)
    # Only 0.02 along (< lookahead): the goal itself.
    np.testing.assert_allclose(got[1], [0.02, -0.05, 0.8], atol=1e-12)
    assert np.isnan(got[2, 0])


def test_turned_hand():
    X = hand([0.1, 0.1, 0.9], yaw_deg=90.0)  # approach +y
    got = approach_points(X, [[0.15, 0.50, 0.8]], 0.05)
    np.testing.assert_allclose(got[0], [0.15, 0.15, 0.8], atol=1e-12)


def test_system_and_errors():
    system = ApproachGoals(2, 0.03)
    c = system.CreateDefaultContext()
    system.get_input_port_X_WT().FixValue(c, hand([0.0, 0.0, 0.9]))
    system.get_input_port_p_WGoals().FixValue(c, [0.2, 0.1, 0.8, 0.2, -0.1, 0.8])
    np.testing.assert_allclose(system.get_output_port_p_WApproach().Eval(c),
                               [0.03, 0.1, 0.8, 0.03, -0.1, 0.8], atol=1e-12)
    with pytest.raises(ScenarioError, match="n_goals"):
        ApproachGoals(0)
    with pytest.raises(ScenarioError, match="lookahead_m"):
        ApproachGoals(1, -0.1)


def test_following_the_points_lines_up_before_it_arrives():
    """A hand moved at 0.1 m/s toward its point starts 10 cm off the line; it is on the line
    (< 2 mm) before it is within 6 cm of the goal along it (where a bottle's fingers close)."""
    g = np.array([0.30, 0.10, 0.8])
    p = np.array([0.0, 0.0, 0.8])
    for _ in range(1000):
        target = approach_points(hand(p), [g], 0.03)[0]
        e = target - p
        d = np.linalg.norm(e)
        if d < 1e-4:
            break
        p = p + e / d * min(0.1 * 0.02, d)
        if g[0] - p[0] < 0.06:
            assert abs(p[1] - g[1]) < 0.002
    assert np.linalg.norm(p - g) < 1e-3
