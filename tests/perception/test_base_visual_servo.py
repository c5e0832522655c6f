"""BaseVisualServo: e by hand, Algorithm 2's branches by hand, L_θu, Linearize, closed loops
with the differential drive ending within Algorithm 2's thresholds, hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from assistive_drake.base import DiffDriveBase, DiffDriveParams
from assistive_drake.perception import BaseServoParams, BaseVisualServo, BaseVisualServo_
from assistive_drake.perception.base_visual_servo import base_error, theta_u_interaction


def law(pose, goal, params=BaseServoParams(gain=0.5)):
    servo = BaseVisualServo(params)
    context = servo.CreateDefaultContext()
    servo.get_input_port_base_pose().FixValue(context, pose)
    servo.get_input_port_base_pose_desired().FixValue(context, goal)
    return (servo.get_output_port_v_command().Eval(context),
            servo.get_output_port_done().Eval(context)[0],
            servo.get_output_port_error().Eval(context))


def test_error_by_hand():
    # Goal at (1, 2) facing +y; base at (1.5, 2.3) heading π: in the goal frame the base is at
    # (0.3, −0.5) and turned by π − π/2.
    np.testing.assert_allclose(base_error([1.5, 2.3, np.pi], [1.0, 2.0, np.pi / 2]),
                               [0.3, -0.5, 0, 0, 0, np.pi / 2], atol=1e-12)
    assert base_error([0, 0, 3.0], [0, 0, -3.0])[5] == pytest.approx(6.0 - 2 * np.pi)


def test_far_from_the_goal_turn_onto_the_line_and_drive():
    """Base 1 m behind the goal (−x), heading 0.3 rad off: e = (−1, 0, …, 0.3);
    e5 ← 0.3 − atan(0/−1) = 0.3; V_m = −λ (Rᵀ t, e5); v = J⁺ V_W = V_m,x."""
    v, done, e = law([-1.0, 0.0, 0.3], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(e, [-1, 0, 0, 0, 0, 0.3], atol=1e-12)
    assert done == 0.0
    np.testing.assert_allclose(v, [0.5 * np.cos(0.3), -0.5 * 0.3], atol=1e-12)


def test_goal_behind_drives_backward_on_the_line():
    """The goal 1 m in front but the base turned around (θ = π): atan(e1/e0) is the line
    modulo π, so the base does not turn, it reverses."""
    v, _, _ = law([-1.0, 0.0, np.pi], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(v, [-0.5, 0.0], atol=1e-12)


def test_at_the_position_turn_to_the_final_heading_then_done():
    v, done, _ = law([0.003, -0.004, 0.2], [0.0, 0.0, 0.0])
    assert done == 0.0
    assert v[1] == pytest.approx(-0.5 * 0.2)
    v, done, _ = law([0.003, -0.004, 0.009], [0.0, 0.0, 0.0])
    assert done == 1.0
    np.testing.assert_array_equal(v, [0.0, 0.0])


def test_weights_scale_the_world_velocity():
    params = BaseServoParams(gain=0.5, weights=[0.5, 1, 1, 1, 1, 2.0])
    v, _, _ = law([-1.0, 0.0, 0.2], [0.0, 0.0, 0.1], params)
    # t = Rz(0.1)ᵀ(−1, 0) = (−cos 0.1, sin 0.1), φ = 0.1; the line's angle atan(e1/e0) = −0.1,
    # so e5 = 0.2 and ω = −λ w6 e5. V_m = −λ Rz(φ)ᵀ t = λ (cos 0.2, −sin 0.2), in the world
    # Rz(0.2) V_m = (λ, 0): weighted (w1 λ, 0), and v = cos θ · w1 λ.
    np.testing.assert_allclose(v, [np.cos(0.2) * 0.5 * 0.5, -0.5 * 2.0 * 0.2], atol=1e-12)


def test_theta_u_interaction_identity():
    for theta_u in ([0.3, -0.2, 0.5], [0.0, 0.0, 2.5], [1e-9, 0, 0]):
        L = theta_u_interaction(theta_u)
        np.testing.assert_allclose(L @ theta_u, theta_u, atol=1e-12)
        np.testing.assert_allclose(np.linalg.pinv(L) @ theta_u, theta_u, atol=1e-9)


def test_linearize():
    servo = BaseVisualServo(BaseServoParams(gain=0.5))
    assert isinstance(servo.ToAutoDiffXd(), BaseVisualServo_[AutoDiffXd])
    context = servo.CreateDefaultContext()
    servo.get_input_port_base_pose().FixValue(context, [-1.0, 0.0, 0.0])
    servo.get_input_port_base_pose_desired().FixValue(context, [0.0, 0.0, 0.0])
    D = Linearize(servo, context).D()  # first input (base_pose) → first output (v_command)
    # v = −λ e0 = −λ x (θ = 0): ∂v/∂x = −λ; ω = −λ (θ − atan(y/x)): ∂ω/∂θ = −λ,
    # ∂ω/∂y = λ ∂atan(y/x)/∂y = λ / x = −λ.
    np.testing.assert_allclose(D[0], [-0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(D[1], [0.0, -0.5, -0.5], atol=1e-12)


def closed_loop(start, goal, seconds=25.0):
    builder = DiagramBuilder()
    base = builder.AddSystem(DiffDriveBase(DiffDriveParams(initial_pose=list(start),
                                                           period=0.01)))
    servo = builder.AddSystem(BaseVisualServo(BaseServoParams()))
    target = builder.AddSystem(ConstantVectorSource(goal))
    builder.Connect(base.get_output_port_base_pose(), servo.get_input_port_base_pose())
    builder.Connect(target.get_output_port(), servo.get_input_port_base_pose_desired())
    builder.Connect(servo.get_output_port_v_command(), base.get_input_port_v_command())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(seconds)
    context = servo.GetMyContextFromRoot(simulator.get_context())
    return (servo.get_output_port_error().Eval(context),
            servo.get_output_port_done().Eval(context)[0])


@pytest.mark.parametrize("start", [(0.0, 0.0, 0.0), (0.2, -0.6, 1.2), (2.0, 0.5, 3.0),
                                   (1.3, 0.02, 0.0)])
def test_closed_loop_ends_within_algorithm_2_thresholds(start):
    e, done = closed_loop(start, [1.32, 0.0, 0.0])
    assert done == 1.0
    assert abs(e[0]) < 0.005 and abs(e[1]) < 0.005 and abs(e[5]) < 0.01


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=6,
                       max_size=6))
def test_hostile_input_gives_finite_commands(values):
    v, done, e = law(values[:3], values[3:])
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(e))
