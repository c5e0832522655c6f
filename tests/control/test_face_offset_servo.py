"""FaceOffsetServo: v = k (p_M + o − p_T) by hand, speed limit, back-off on the flag, zero on
non-finite input, Linearize, a closed loop onto the offset, hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, Integrator,
                                        Linearize, Multiplexer)

from assistive_drake.control.face_offset_servo import (FaceOffsetServo, FaceOffsetServo_,
                                                      FaceOffsetServoParams)
from assistive_drake.validation import ScenarioError

PARAMS = FaceOffsetServoParams(offset=[-0.16, 0.0, -0.08], backoff_offset=[-0.32, 0.0, -0.12],
                               gain=5.0, max_speed=0.25)


def command(mouth, flag, p_T, params=PARAMS):
    servo = FaceOffsetServo(params)
    context = servo.CreateDefaultContext()
    servo.get_input_port_p_WMouth().FixValue(context, mouth)
    servo.get_input_port_sudden_motion().FixValue(context, [flag])
    servo.get_input_port_X_WT().FixValue(context, np.r_[1.0, 0, 0, 0, p_T])
    return servo.get_output_port_V_WT_commanded().Eval(context)


def test_ports():
    servo = FaceOffsetServo(PARAMS)
    assert [servo.get_input_port(i).get_name() for i in range(3)] == [
        "p_WMouth", "sudden_motion", "X_WT"]
    assert servo.get_output_port_V_WT_commanded().size() == 6


def test_offset_law_by_hand():
    mouth, p_T = np.array([0.84, 0.0, 1.16]), np.array([0.67, 0.01, 1.07])
    expected = 5.0 * (mouth + [-0.16, 0.0, -0.08] - p_T)  # (0.05, −0.05, 0.05): 0.087 m/s
    np.testing.assert_allclose(command(mouth, 0.0, p_T), np.r_[0, 0, 0, expected], atol=1e-12)


def test_backoff_and_speed_limit():
    mouth, p_T = np.array([0.84, 0.0, 1.16]), np.array([0.68, 0.0, 1.08])
    v = command(mouth, 1.0, p_T)[3:]
    raw = 5.0 * (mouth + [-0.32, 0.0, -0.12] - p_T)  # (−0.8, 0, −0.2): above 0.25 m/s
    np.testing.assert_allclose(v, raw / np.linalg.norm(raw) * 0.25, atol=1e-12)
    assert v[0] < 0  # away from the face


def test_non_finite_input_commands_zero():
    np.testing.assert_array_equal(command([np.nan, 0, 1], 0.0, [0.6, 0, 1]), np.zeros(6))
    np.testing.assert_array_equal(command([0.8, 0, 1], np.inf, [0.6, 0, 1]), np.zeros(6))


def test_linearize():
    servo = FaceOffsetServo(PARAMS)
    assert isinstance(servo.ToAutoDiffXd(), FaceOffsetServo_[AutoDiffXd])
    context = servo.CreateDefaultContext()
    servo.get_input_port_p_WMouth().FixValue(context, [0.84, 0.0, 1.16])
    servo.get_input_port_sudden_motion().FixValue(context, [0.0])
    servo.get_input_port_X_WT().FixValue(context, [1.0, 0, 0, 0, 0.68, 0.0, 1.08])
    D_mouth = Linearize(servo, context, input_port_index=servo.get_input_port_p_WMouth()
                        .get_index()).D()
    D_pose = Linearize(servo, context, input_port_index=servo.get_input_port_X_WT()
                       .get_index()).D()
    np.testing.assert_allclose(D_mouth[3:], 5.0 * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(D_pose[3:, 4:7], -5.0 * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(D_pose[:, :4], 0.0, atol=1e-12)
    np.testing.assert_allclose(D_mouth[:3], 0.0, atol=1e-12)


def test_closed_loop_settles_on_the_offset():
    """A kinematic TCP (ṗ = v) under the servo reaches mouth + offset."""
    builder = DiagramBuilder()
    servo = builder.AddSystem(FaceOffsetServo(PARAMS))
    mouth = builder.AddSystem(ConstantVectorSource([0.84, 0.0, 1.16]))
    flag = builder.AddSystem(ConstantVectorSource([0.0]))
    split = builder.AddSystem(Demultiplexer([3, 3]))
    integrator = builder.AddSystem(Integrator(3))
    quaternion = builder.AddSystem(ConstantVectorSource([1.0, 0.0, 0.0, 0.0]))
    pose = builder.AddSystem(Multiplexer([4, 3]))
    builder.Connect(mouth.get_output_port(), servo.get_input_port_p_WMouth())
    builder.Connect(flag.get_output_port(), servo.get_input_port_sudden_motion())
    builder.Connect(servo.get_output_port_V_WT_commanded(), split.get_input_port())
    builder.Connect(split.get_output_port(1), integrator.get_input_port())
    builder.Connect(quaternion.get_output_port(), pose.get_input_port(0))
    builder.Connect(integrator.get_output_port(), pose.get_input_port(1))
    builder.Connect(pose.get_output_port(), servo.get_input_port_X_WT())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    integrator.set_integral_value(integrator.GetMyMutableContextFromRoot(
        simulator.get_mutable_context()), [0.5, 0.2, 1.0])
    simulator.AdvanceTo(3.0)
    p = integrator.get_output_port().Eval(integrator.GetMyContextFromRoot(
        simulator.get_context()))
    np.testing.assert_allclose(p, [0.68, 0.0, 1.08], atol=1e-4)


@settings(max_examples=200, deadline=None)
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=7,
                       max_size=7))
def test_hostile_input_gives_finite_bounded_commands(values):
    V = command(values[:3], values[3], values[4:7])
    assert np.all(np.isfinite(V))
    assert np.linalg.norm(V[3:]) <= 0.25 + 1e-9


def test_bad_params():
    with pytest.raises(ScenarioError, match="offset"):
        FaceOffsetServoParams(offset=[0.0, 0.0]).check("f.yaml", "servo")
    with pytest.raises(ScenarioError, match="gain"):
        FaceOffsetServoParams(gain=0.0).check("f.yaml", "servo")
