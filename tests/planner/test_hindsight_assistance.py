"""HindsightAssistance: the belief-weighted robot action −k Σ b ∇V against hand-computed values
(symmetric goals: the common direction; a certain belief: that goal's policy), the clip, the
user's share, help before confidence where blending gives none, a closed loop with the goal
inference, bad parameters."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from assistive_drake.hmi.point_cursor import PointCursor, PointCursorParams
from assistive_drake.planner.goal_inference import GoalInference
from assistive_drake.planner.hindsight_assistance import HindsightAssistance, HindsightParams
from assistive_drake.planner.policy_blending import PolicyBlending
from assistive_drake.validation import ScenarioError

# Two goals symmetric about the x axis (the user's path), one behind.
GOALS = [(0.30, 0.10, 0.80), (0.30, -0.10, 0.80), (-0.30, 0.0, 0.80)]
HAND = (0.0, 0.0, 0.95)
K = 0.06


def evaluate(posterior, velocity=(0.08, 0.0), p_WT=HAND, goals=GOALS, params=None,
             system=None):
    system = system or HindsightAssistance(len(goals), params)
    context = system.CreateDefaultContext()
    system.get_input_port_velocity().FixValue(context, np.asarray(velocity, float))
    system.get_input_port_p_WT().FixValue(context, np.asarray(p_WT, float))
    system.get_input_port_p_WGoals().FixValue(context, np.ravel(goals))
    system.get_input_port_posterior().FixValue(context, np.asarray(posterior, float))
    return {name: getattr(system, f"get_output_port_{name}")().Eval(context).copy()
            for name in ("velocity", "alpha", "user_share", "robot_velocity")}


def test_ports():
    system = HindsightAssistance(3)
    for name, size in (("velocity", 2), ("p_WT", 3), ("p_WGoals", 9), ("posterior", 3)):
        port = getattr(system, f"get_input_port_{name}")()
        assert port.get_name() == name and port.size() == size
    for name, size in (("velocity", 2), ("alpha", 1), ("user_share", 1),
                       ("robot_velocity", 2)):
        port = getattr(system, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size
    assert HindsightAssistance(2, HindsightParams(dims=3)).get_input_port_velocity().size() == 3
    assert system.params == HindsightParams() and system.n_goals == 3


def test_two_symmetric_goals_help_along_their_common_direction():
    """b = ½, ½ on goals at (0.3, ±0.1): the unit vectors toward them average to
    (0.3/d, 0), d = hypot(0.3, 0.1): the lateral components cancel."""
    out = evaluate([0.5, 0.5, 0.0])
    d = math.hypot(0.3, 0.1)
    np.testing.assert_allclose(out["robot_velocity"], [K * 0.3 / d, 0.0], atol=1e-15)
    np.testing.assert_allclose(out["velocity"], [0.08 + K * 0.3 / d, 0.0], atol=1e-15)
    assert out["alpha"][0] == pytest.approx(0.3 / d)
    assert out["user_share"][0] == pytest.approx(0.08 / (0.08 + K * 0.3 / d))
    # Blending gives no help at this belief (c = 0.5 ≤ c_low); hindsight already does.
    blend = evaluate([0.5, 0.5, 0.0], system=PolicyBlending(3))
    assert blend["alpha"][0] == 0.0
    np.testing.assert_allclose(blend["velocity"], [0.08, 0.0])
    # Uneven belief, by hand: −k Σ b ∇V = k (0.7 ĝ₀ + 0.2 ĝ₁ + 0.1 ĝ₂).
    out = evaluate([0.7, 0.2, 0.1])
    expected = K * (0.7 * np.array([0.3, 0.1]) / d + 0.2 * np.array([0.3, -0.1]) / d
                    + 0.1 * np.array([-1.0, 0.0]))
    np.testing.assert_allclose(out["robot_velocity"], expected, atol=1e-15)


def test_a_certain_belief_gives_that_goals_policy():
    d = math.hypot(0.3, 0.1)
    out = evaluate([0.0, 1.0, 0.0])
    np.testing.assert_allclose(out["robot_velocity"], [K * 0.3 / d, -K * 0.1 / d])
    assert out["alpha"][0] == pytest.approx(1.0)
    # Within δ = 0.04 (d = 0.02, the height ignored): −k (x − g)/δ, speed k·d/δ.
    near = (0.30 - 0.012, -0.10 + 0.016, 0.95)
    out = evaluate([0.0, 1.0, 0.0], p_WT=near, velocity=(0.0, 0.0))
    np.testing.assert_allclose(out["robot_velocity"], [K * 0.012 / 0.04, -K * 0.016 / 0.04])
    assert out["alpha"][0] == pytest.approx(0.02 / 0.04)
    assert out["user_share"][0] == 0.0


def test_the_command_is_clipped_to_max_speed():
    out = evaluate([0.0, 1.0, 0.0], velocity=(0.12, -0.05))
    d = math.hypot(0.3, 0.1)
    raw = np.array([0.12 + K * 0.3 / d, -0.05 - K * 0.1 / d])
    assert np.linalg.norm(raw) > 0.15
    np.testing.assert_allclose(out["velocity"], raw * 0.15 / np.linalg.norm(raw))
    slow = evaluate([0.0, 1.0, 0.0], velocity=(0.01, 0.0),
                    params=HindsightParams(max_speed=0.03))
    assert np.linalg.norm(slow["velocity"]) == pytest.approx(0.03)
    # Under the limit: the sum itself.
    out = evaluate([0.0, 1.0, 0.0], velocity=(0.0, 0.02))
    np.testing.assert_allclose(out["velocity"], [K * 0.3 / d, 0.02 - K * 0.1 / d])


def test_nan_goals_nan_velocity_and_no_goal():
    goals = [GOALS[0], (np.nan, 0.0, 0.8), GOALS[2]]
    # Belief on the NaN goal is dropped and the rest renormalised: here all on goal 0.
    out = evaluate([0.5, 0.5, 0.0], goals=goals)
    d = math.hypot(0.3, 0.1)
    np.testing.assert_allclose(out["robot_velocity"], [K * 0.3 / d, K * 0.1 / d])
    out = evaluate([0.0, 1.0, 0.0], velocity=(np.inf, 0.0))
    np.testing.assert_allclose(out["velocity"], out["robot_velocity"])
    out = evaluate([0.0, 0.0, 0.0], velocity=(0.05, 0.01))
    np.testing.assert_allclose(out["velocity"], [0.05, 0.01])
    assert out["user_share"][0] == 1.0 and out["alpha"][0] == 0.0
    assert evaluate([0, 0, 0], velocity=(0, 0))["user_share"][0] == 1.0


def test_closed_loop_with_the_goal_inference_helps_toward_the_users_goal():
    """The user pushes at 0.04 m/s at goal 1 (a constant direction from the start); the
    inference's posterior drives the help. The hand gets there sooner than the user alone,
    and the help turns toward goal 1 as the belief does."""
    goal = np.array(GOALS[1])
    direction = (goal[:2] - np.asarray(HAND[:2])) / np.linalg.norm(goal[:2] - HAND[:2])
    user = 0.04 * direction

    def run(assisted: bool):
        builder = DiagramBuilder()
        cursor = builder.AddSystem(PointCursor(PointCursorParams(alpha=0.0), start=HAND,
                                               dims=2))
        source = builder.AddSystem(ConstantVectorSource(user))
        goals = builder.AddSystem(ConstantVectorSource(np.ravel(GOALS)))
        inference = builder.AddSystem(GoalInference(3))
        builder.Connect(source.get_output_port(), inference.get_input_port_velocity())
        builder.Connect(cursor.get_output_port_p_WT(), inference.get_input_port_p_WT())
        builder.Connect(goals.get_output_port(), inference.get_input_port_p_WGoals())
        if assisted:
            help_ = builder.AddSystem(HindsightAssistance(3))
            builder.Connect(source.get_output_port(), help_.get_input_port_velocity())
            builder.Connect(cursor.get_output_port_p_WT(), help_.get_input_port_p_WT())
            builder.Connect(goals.get_output_port(), help_.get_input_port_p_WGoals())
            builder.Connect(inference.get_output_port_posterior(),
                            help_.get_input_port_posterior())
            builder.Connect(help_.get_output_port_velocity(),
                            cursor.get_input_port_velocity_command())
        else:
            builder.Connect(source.get_output_port(), cursor.get_input_port_velocity_command())
        p_log = LogVectorOutput(cursor.get_output_port_p_WT(), builder, 0.02)
        b_log = LogVectorOutput(inference.get_output_port_posterior(), builder, 0.02)
        sim = Simulator(builder.Build())
        sim.AdvanceTo(7.5)  # the user alone is within 5 cm after 6.7 s
        context = sim.get_context()
        return p_log.FindLog(context).data().T, b_log.FindLog(context).data().T

    p_user, _ = run(False)
    p, b = run(True)
    d_user = np.linalg.norm(p_user[:, :2] - goal[:2], axis=1)
    d = np.linalg.norm(p[:, :2] - goal[:2], axis=1)
    t_user = int(np.argmax(d_user < 0.05))
    t = int(np.argmax(d < 0.05))
    assert 0 < t < 0.75 * t_user  # within 5 cm sooner
    assert b[t, 1] > 0.9  # the belief is on goal 1 by then
    assert d.min() < 0.02


@pytest.mark.parametrize("change, message", [
    ({"gain": -0.06}, "HindsightAssistance: params.gain: expected a finite number > 0"),
    ({"max_speed": 0.0}, "params.max_speed: expected a finite number > 0"),
    ({"delta": math.inf}, "params.delta"),
    ({"dims": 4}, "params.dims: expected 2 or 3, got 4"),
])
def test_bad_parameters_are_one_line_errors(change, message):
    with pytest.raises(ScenarioError, match=message) as e:
        HindsightAssistance(3, HindsightParams(**change))
    assert "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="HindsightAssistance: n_goals"):
        HindsightAssistance(-1)
