"""PolicyBlending: the arbitration by confidence, the robot's policy toward the most likely
goal, the blend and the user's share against hand-computed values; a closed loop that
arrives without overshoot; bad parameters."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from assistive_drake.hmi.point_cursor import PointCursor, PointCursorParams
from assistive_drake.planner.policy_blending import PolicyBlending, PolicyBlendingParams
from assistive_drake.validation import ScenarioError

GOALS = [(0.30, 0.00, 0.80), (0.30, 0.10, 0.80), (0.00, 0.30, 0.80)]
HAND = (0.0, 0.0, 0.95)


def evaluate(posterior, velocity=(0.05, 0.02), p_WT=HAND, goals=GOALS, params=None):
    system = PolicyBlending(len(goals), params)
    context = system.CreateDefaultContext()
    system.get_input_port_velocity().FixValue(context, np.asarray(velocity, float))
    system.get_input_port_p_WT().FixValue(context, np.asarray(p_WT, float))
    system.get_input_port_p_WGoals().FixValue(context, np.ravel(goals))
    system.get_input_port_posterior().FixValue(context, np.asarray(posterior, float))
    return {name: getattr(system, f"get_output_port_{name}")().Eval(context).copy()
            for name in ("velocity", "alpha", "user_share", "robot_velocity")}


def test_ports():
    system = PolicyBlending(3)
    for name, size in (("velocity", 2), ("p_WT", 3), ("p_WGoals", 9), ("posterior", 3)):
        port = getattr(system, f"get_input_port_{name}")()
        assert port.get_name() == name and port.size() == size
    for name, size in (("velocity", 2), ("alpha", 1), ("user_share", 1),
                       ("robot_velocity", 2)):
        port = getattr(system, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size
    three = PolicyBlending(2, PolicyBlendingParams(dims=3))
    assert three.get_input_port_velocity().size() == 3
    assert three.get_output_port_robot_velocity().size() == 3
    assert system.params == PolicyBlendingParams() and system.n_goals == 3


@pytest.mark.parametrize("c, expected", [
    (0.40, 0.0),                           # below c_low = 0.5: no help
    (0.50, 0.0),
    (0.60, 0.5 * (0.60 - 0.5) / 0.4),     # linear between: α_max (c − c_low)/(c_high − c_low)
    (0.75, 0.5 * 0.25 / 0.4),
    (0.90, 0.5),                           # from c_high = 0.9 on: α_max = 0.5
    (0.98, 0.5),
])
def test_alpha_is_zero_below_c_low_alpha_max_above_c_high_and_linear_between(c, expected):
    rest = (1 - c) / 2
    out = evaluate([rest, c, rest])
    assert out["alpha"][0] == pytest.approx(expected, abs=1e-12)


def test_the_robot_points_at_the_most_likely_goal_at_v_max_far_and_v_max_d_over_delta_near():
    # Far (d = hypot(0.3, 0.1) > δ): speed v_max = 0.12 along (g − x)/d.
    out = evaluate([0.05, 0.9, 0.05])
    d = math.hypot(0.3, 0.1)
    np.testing.assert_allclose(out["robot_velocity"], [0.12 * 0.3 / d, 0.12 * 0.1 / d])
    # Near (d = 0.025 < δ = 0.04, the height ignored): speed v_max·d/δ = 0.075, toward g.
    near = (0.30 - 0.015, 0.10 - 0.020, 0.95)
    out = evaluate([0.05, 0.9, 0.05], p_WT=near)
    np.testing.assert_allclose(out["robot_velocity"], [0.12 * 0.015 / 0.04, 0.12 * 0.02 / 0.04])
    assert np.linalg.norm(out["robot_velocity"]) == pytest.approx(0.12 * 0.025 / 0.04)
    # At the goal: 0.
    np.testing.assert_allclose(evaluate([0, 1, 0], p_WT=GOALS[1])["robot_velocity"], [0, 0],
                               atol=1e-15)


def test_the_blend_and_the_users_share_by_hand():
    u = np.array([0.05, 0.02])
    d = math.hypot(0.3, 0.1)
    u_r = np.array([0.12 * 0.3 / d, 0.12 * 0.1 / d])
    alpha = 0.5 * (0.8 - 0.5) / 0.4  # 0.375
    out = evaluate([0.1, 0.8, 0.1], velocity=u)
    np.testing.assert_allclose(out["velocity"], (1 - alpha) * u + alpha * u_r)
    a, r = (1 - alpha) * math.hypot(*u), alpha * 0.12
    assert out["user_share"][0] == pytest.approx(a / (a + r))
    # No help: the user's command, share 1; the user still, full help: share 0.
    low = evaluate([0.4, 0.3, 0.3], velocity=u)
    np.testing.assert_allclose(low["velocity"], u)
    assert low["user_share"][0] == 1.0
    still = evaluate([0.0, 1.0, 0.0], velocity=(0.0, 0.0))
    assert still["user_share"][0] == 0.0
    np.testing.assert_allclose(still["velocity"], 0.5 * u_r)
    # Both zero (still, at the goal): share 1.
    assert evaluate([0, 1, 0], velocity=(0, 0), p_WT=GOALS[1])["user_share"][0] == 1.0


def test_nan_goals_nan_velocity_and_no_goal():
    goals = [(np.nan, 0.0, 0.8)] + GOALS[1:]
    # A posterior that (wrongly) favours the NaN goal: that goal is ignored, the next taken.
    out = evaluate([0.7, 0.25, 0.05], goals=goals)
    d = math.hypot(0.3, 0.1)
    np.testing.assert_allclose(out["robot_velocity"], [0.12 * 0.3 / d, 0.12 * 0.1 / d])
    assert out["alpha"][0] == 0.0  # c = 0.25 < c_low
    # A non-finite user command counts as zero.
    out = evaluate([0, 1, 0], velocity=(np.nan, 0.1))
    np.testing.assert_allclose(out["velocity"], 0.5 * out["robot_velocity"])
    # No goal at all: no help.
    out = evaluate([0, 0, 0], velocity=(0.05, 0.02))
    np.testing.assert_allclose(out["velocity"], [0.05, 0.02])
    assert out["alpha"][0] == 0.0 and out["user_share"][0] == 1.0


def test_closed_loop_full_confidence_arrives_without_overshoot():
    """The user still, the belief certain of goal 1: the hand (a cursor that moves at its
    command) goes to the goal at α_max·v_max, then slows within δ and never passes it."""
    goal = np.array(GOALS[1])
    builder = DiagramBuilder()
    blend = builder.AddSystem(PolicyBlending(3))
    cursor = builder.AddSystem(PointCursor(PointCursorParams(alpha=0.0), start=HAND, dims=2))
    for port, value in ((blend.get_input_port_velocity(), [0.0, 0.0]),
                        (blend.get_input_port_p_WGoals(), np.ravel(GOALS)),
                        (blend.get_input_port_posterior(), [0.0, 1.0, 0.0])):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(), port)
    builder.Connect(cursor.get_output_port_p_WT(), blend.get_input_port_p_WT())
    builder.Connect(blend.get_output_port_velocity(), cursor.get_input_port_velocity_command())
    log = LogVectorOutput(cursor.get_output_port_p_WT(), builder, 0.02)
    sim = Simulator(builder.Build())
    sim.AdvanceTo(8.0)
    p = log.FindLog(sim.get_context()).data().T
    along = (p[:, :2] - goal[:2]) @ (goal[:2] - np.asarray(HAND[:2]))
    distance = np.linalg.norm(p[:, :2] - goal[:2], axis=1)
    assert np.all(np.diff(distance) <= 1e-12) and np.all(along <= 1e-12)
    assert distance[-1] < 1e-3
    # Far from the goal it moves at α_max·v_max = 0.06 m/s: 1.2 mm per bin.
    assert distance[1] - distance[2] == pytest.approx(0.06 * 0.02, rel=1e-6)


@pytest.mark.parametrize("change, message", [
    ({"alpha_max": 1.5}, "PolicyBlending: params.alpha_max: expected a finite number >= 0"),
    ({"c_low": -0.1}, "params.c_low"),
    ({"c_low": 0.9, "c_high": 0.6}, r"params.c_high: expected a number > c_low \(0.9\)"),
    ({"v_max": 0.0}, "params.v_max: expected a finite number > 0"),
    ({"delta": math.nan}, "params.delta"),
    ({"dims": 1}, "params.dims: expected 2 or 3, got 1"),
])
def test_bad_parameters_are_one_line_errors(change, message):
    with pytest.raises(ScenarioError, match=message) as e:
        PolicyBlending(3, PolicyBlendingParams(**change))
    assert "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="PolicyBlending: n_goals: expected an integer >= 1"):
        PolicyBlending(0)
