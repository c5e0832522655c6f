"""ArmVisualServo: e by hand, the law by hand (v = −λ(p − p*), ω = −λ R* θu), Algorithm 3's
thresholds (done; the law keeps converging inside them), Linearize, a kinematic closed loop
ending within 0.01 m / 0.02 rad, hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.primitives import Linearize

from assistive_drake.control.robot_model import quaternion_exp, quaternion_multiply
from assistive_drake.perception import ArmServoParams, ArmVisualServo, ArmVisualServo_
from assistive_drake.perception.arm_visual_servo import hand_error
from assistive_drake.pose import pose_vector

PARAMS = ArmServoParams(gain=1.0, max_speed=10.0, max_angular_speed=10.0)


def law(X, X_goal, params=PARAMS):
    servo = ArmVisualServo(params)
    context = servo.CreateDefaultContext()
    servo.get_input_port_X_WT().FixValue(context, X if np.ndim(X) else pose_vector(X))
    servo.get_input_port_X_WT_goal().FixValue(context, X_goal if np.ndim(X_goal)
                                              else pose_vector(X_goal))
    return (servo.get_output_port_V_WT_commanded().Eval(context),
            servo.get_output_port_done().Eval(context)[0],
            servo.get_output_port_error().Eval(context))


def test_error_by_hand():
    goal = RigidTransform(RotationMatrix.MakeZRotation(np.pi / 2), [1.0, 0.0, 0.5])
    hand = RigidTransform(RotationMatrix.MakeZRotation(np.pi / 2 + 0.3), [1.1, 0.2, 0.5])
    # In the goal frame (turned 90° about z) the world offset (0.1, 0.2, 0) is (0.2, −0.1, 0).
    np.testing.assert_allclose(hand_error(pose_vector(hand), pose_vector(goal)),
                               [0.2, -0.1, 0, 0, 0, 0.3], atol=1e-12)


def test_law_by_hand():
    goal = RigidTransform(RollPitchYaw(0.2, -0.1, 0.5), [0.8, 0.1, 0.9])
    delta = RotationMatrix(RollPitchYaw(0.1, 0.05, -0.2))
    hand = RigidTransform(goal.rotation().multiply(delta), [0.7, 0.15, 0.95])
    V, done, e = law(hand, goal, ArmServoParams(gain=2.0, weights=[1, 1, 0.5, 1, 1, 1],
                                                max_speed=10.0, max_angular_speed=10.0))
    theta_u = delta.ToAngleAxis().axis() * delta.ToAngleAxis().angle()
    np.testing.assert_allclose(e[3:], theta_u, atol=1e-12)
    np.testing.assert_allclose(V[3:], -2.0 * (hand.translation() - goal.translation())
                               * [1, 1, 0.5], atol=1e-12)
    np.testing.assert_allclose(V[:3], -2.0 * goal.rotation().multiply(theta_u), atol=1e-12)
    assert done == 0.0


def test_algorithm_3_thresholds():
    goal = RigidTransform(RollPitchYaw(0.0, 0.0, 0.3), [0.8, 0.0, 0.9])
    near = RigidTransform(goal.rotation().multiply(RotationMatrix.MakeXRotation(0.019)),
                          goal.translation() + [0.0, 0.009, -0.009])
    V, done, e = law(near, goal)
    assert done == 1.0
    # Inside the thresholds the law keeps converging (it does not freeze the kernel's
    # desired pose at the thresholds' edge): v = −λ (p − p*), as outside.
    np.testing.assert_allclose(V[3:], -ArmServoParams().gain * (near.translation()
                                                                 - goal.translation()),
                               atol=1e-12)
    assert np.linalg.norm(V[:3]) > 0
    for X in (RigidTransform(goal.rotation(), goal.translation() + [0.011, 0, 0]),
              RigidTransform(goal.rotation().multiply(RotationMatrix.MakeXRotation(0.021)),
                             goal.translation())):
        assert law(X, goal)[1] == 0.0


def test_speed_limits():
    goal = RigidTransform([1.0, 0.0, 0.0])
    V, _, _ = law(RigidTransform(RotationMatrix.MakeZRotation(1.0), [0.0, 0.0, 0.0]), goal,
                  ArmServoParams())
    assert np.linalg.norm(V[3:]) == pytest.approx(0.15)
    assert np.linalg.norm(V[:3]) == pytest.approx(0.4)


def test_linearize():
    servo = ArmVisualServo(PARAMS)
    assert isinstance(servo.ToAutoDiffXd(), ArmVisualServo_[AutoDiffXd])
    context = servo.CreateDefaultContext()
    goal = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [0.8, 0.0, 0.9])
    servo.get_input_port_X_WT().FixValue(
        context, pose_vector(RigidTransform(goal.rotation(), [0.7, 0.0, 0.9])))
    servo.get_input_port_X_WT_goal().FixValue(context, pose_vector(goal))
    D = Linearize(servo, context).D()  # X_WT → V_WT_commanded
    np.testing.assert_allclose(D[3:, 4:7], -np.eye(3), atol=1e-9)  # ∂v/∂p = −λ I


def test_kinematic_closed_loop_ends_within_algorithm_3_thresholds():
    """Integrating the command (p += v dt, q ← exp(ω dt) q) from 20 cm and 30° off."""
    goal = RigidTransform(RollPitchYaw(np.pi / 2, 0.0, 0.2), [0.85, 0.0, 0.86])
    x = pose_vector(RigidTransform(RotationMatrix(RollPitchYaw(np.pi / 2 - 0.4, 0.2, 0.0)),
                                   [0.60, -0.1, 0.95]))
    dt = 0.01
    for k in range(2000):
        V, done, e = law(x, pose_vector(goal), ArmServoParams())
        if done:
            break
        q = quaternion_multiply(quaternion_exp(V[:3] * dt), x[:4])
        x = np.r_[q / np.linalg.norm(q), x[4:] + V[3:] * dt]
    assert done == 1.0
    assert np.all(np.abs(e[:3]) < 0.01) and np.all(np.abs(e[3:]) < 0.02)
    assert k * dt < 10.0
    # Kept on for 0.3 s more, the hand converges on inside the thresholds (a settle time,
    # as the fetch sequencer's): the error shrinks like exp(−λ t).
    at_done = np.linalg.norm(e[:3])
    for _ in range(30):
        V, done, e = law(x, pose_vector(goal), ArmServoParams())
        q = quaternion_multiply(quaternion_exp(V[:3] * dt), x[:4])
        x = np.r_[q / np.linalg.norm(q), x[4:] + V[3:] * dt]
    assert done == 1.0
    lam = ArmServoParams().gain
    assert np.linalg.norm(e[:3]) == pytest.approx(at_done * (1 - lam * dt) ** 29, rel=0.05)


@settings(max_examples=150, deadline=None)
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=14,
                       max_size=14))
def test_hostile_input_gives_finite_commands(values):
    V, done, e = law(np.array(values[:7]), np.array(values[7:]), ArmServoParams())
    assert np.all(np.isfinite(V)) and np.all(np.isfinite(e))
    assert np.linalg.norm(V[3:]) <= 0.15 + 1e-9
