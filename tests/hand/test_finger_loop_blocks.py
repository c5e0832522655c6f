"""The hand's 1 kHz finger loop from Drake's C++ blocks (``cascade: {loop: linear}``) equals the
Python systems (FingerPdCascade + FingerJointDrive + FingerTorqueSensor, and the grasp
check's own torque filter) on the same inputs."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from assistive_drake.drivers.hand import HandCascadeParams, add_finger_loop
from assistive_drake.hand import (FINGERS, FingerPdCascade, FingerPdCascadeParams,
                                  FingerTorqueSensorParams, FrictionConeGraspCheck, HandDriver,
                                  HandKinematics)
from assistive_drake.hand.finger_loop_blocks import (cascade_state_space, drive_state_space,
                                                     sensor_state_space)
from assistive_drake.hand.finger_loop_rest import FingerLoopRest
from assistive_drake.robot_plant import make_parser

from test_hand_rig import hand_rig, read, settle

DURATION = 0.3


@pytest.fixture(scope="module")
def kin():
    return HandKinematics("package://assistive_drake/hand5.sdf")


def _signal(rng, size, scale, duration=DURATION):
    """A random piecewise-linear signal, knots every 7 ms."""
    times = np.arange(0.0, duration + 0.02, 0.007)
    return PiecewisePolynomial.FirstOrderHold(times, scale * rng.standard_normal((size, len(times))))


def _loop_run(kin, params: HandCascadeParams, seed=5, rest=None):
    """Drives one loop open loop with the same random hand state, q_fd and contact torques
    (large enough to hit the drives' effort limits); logs every 1 ms."""
    n = kin.num_joints
    rng = np.random.default_rng(7)
    builder = DiagramBuilder()
    state = builder.AddSystem(TrajectorySource(_signal(rng, 2 * n, 0.5)))
    contact = builder.AddSystem(TrajectorySource(_signal(rng, n, 0.3)))
    q_fd = builder.AddSystem(TrajectorySource(_signal(rng, n, 1.5)))
    loop = add_finger_loop(builder, params, kin.joint_names, kin.effort, seed,
                           state.get_output_port(), contact.get_output_port(), rest)
    builder.Connect(q_fd.get_output_port(), loop.desired_position)
    kp = params.cascade.per_joint(kin.joint_names)[0]
    plan = HandDriver(kin, kp).plan(2.0)
    check = builder.AddNamedSystem("grasp_check", FrictionConeGraspCheck(
        kin, params.check, filtered_input=params.loop == "linear"))
    builder.Connect(state.get_output_port(), check.get_input_port_estimated_state())
    builder.Connect(loop.check_torque, check.get_input_port_measured_torque())
    f_fd = builder.AddSystem(ConstantVectorSource(plan.f_desired.ravel()))
    builder.Connect(f_fd.get_output_port(), check.get_input_port_desired_force())
    logs = {name: LogVectorOutput(port, builder, 0.001) for name, port in (
        ("actuation", loop.actuation), ("measured_torque", loop.measured_torque),
        ("contact_force", check.get_output_port_contact_force()),
        ("force_angle", check.get_output_port_force_angle()))}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(DURATION)
    context = simulator.get_context()
    return {name: log.FindLog(context).data() for name, log in logs.items()}


@pytest.mark.parametrize("noise_std", [0.0, 0.001])
def test_linear_loop_equals_the_python_systems(kin, noise_std):
    """To 1e-9 over 300 steps of random inputs (commands past the effort limits included);
    with the sensor noise on too, since the C++ sensor adds the Python sensor's samples."""
    params = HandCascadeParams(sensor=FingerTorqueSensorParams(noise_std=noise_std))
    python = _loop_run(kin, dataclasses.replace(params, loop="python"))
    linear = _loop_run(kin, dataclasses.replace(params, loop="linear"))
    effort = np.asarray(kin.effort)[:, None]
    assert np.any(np.isclose(np.abs(python["actuation"]), effort, rtol=0.02)), \
        "the inputs never reach the effort limits"
    for name in python:
        assert python[name].shape == linear[name].shape
        np.testing.assert_allclose(linear[name], python[name], rtol=0, atol=1e-9,
                                   err_msg=name)
    assert np.abs(python["measured_torque"]).max() > 0.1


def test_both_loops_start_from_the_same_rest(kin):
    """Started at rest (the drive's τ, the cascade's τ_fd given), both loops compute the
    same numbers, and their first command is the rest torque."""
    n = kin.num_joints
    tau_fd = 0.01 * np.random.default_rng(3).standard_normal(n)
    rest = FingerLoopRest(q=np.zeros(n), tau_fd=tau_fd, tau=1.25 * tau_fd)
    params = HandCascadeParams()
    python = _loop_run(kin, dataclasses.replace(params, loop="python"), rest=rest)
    linear = _loop_run(kin, dataclasses.replace(params, loop="linear"), rest=rest)
    for name in python:
        np.testing.assert_allclose(linear[name], python[name], rtol=0, atol=1e-9,
                                   err_msg=name)
    np.testing.assert_array_equal(python["actuation"][:, 0], rest.tau)


def test_state_space_by_hand():
    """One joint, numbers written out: K_P 0.5, K_D 0.016, K_T 0.25, K_J 1e-4, h 1 ms."""
    A, B, C, D = cascade_state_space([0.5], [0.016], 0.25, 1e-4, 0.001)
    np.testing.assert_allclose(A, [[0.0, 0.1], [0.0, 0.0]])
    np.testing.assert_allclose(B, [[-0.625, -0.02, 0.625, -0.35], [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(C, [[1.0, 0.0]])
    assert not D.any()
    A, B, _, _ = drive_state_space(1, 0.002, 0.001)
    alpha = 1 - np.exp(-0.5)
    np.testing.assert_allclose([A[0, 0], B[0, 0]], [1 - alpha, alpha])
    _, B, _, _ = sensor_state_space(2, 0.01)
    np.testing.assert_allclose(B, [[-1, 0, 0.01, 0], [0, -1, 0, 0.01]])


def test_the_python_cascade_matches_its_state_space():
    """FingerPdCascade's update on one input equals A x + B u."""
    kp, kd = np.array([1.0, 0.5]), np.array([0.02, 0.016])
    cascade = FingerPdCascade(kp, kd, 0.25, 1e-4, 0.001)
    ctx = cascade.CreateDefaultContext()
    rng = np.random.default_rng(1)
    x0 = rng.standard_normal(6)
    ctx.SetDiscreteState(0, x0)
    u = rng.standard_normal(8)
    cascade.get_input_port_estimated_state().FixValue(ctx, u[:4])
    cascade.get_input_port_desired_position().FixValue(ctx, u[4:6])
    cascade.get_input_port_measured_torque().FixValue(ctx, u[6:])
    x1 = cascade.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).value()
    A, B, _, _ = cascade_state_space(kp, kd, 0.25, 1e-4, 0.001)
    np.testing.assert_allclose(x1[:4], A @ x0[:4] + B @ u, atol=1e-14)


@pytest.mark.parametrize("offset,expected", [((0.0, 0.0, 0.07), "pushed_out"),
                                             ((0.0, 0.0, 0.0), None)])
def test_rig_verdicts_agree_between_the_loops(offset, expected):
    """Closed loop on the hand rig (bottle welded): the same grasp state and forces within
    1 mN (the contact solver sees inputs equal to rounding)."""
    out = {}
    for loop in ("python", "linear"):
        diagram, station, hand = hand_rig(offset, cascade=HandCascadeParams(loop=loop))
        _, _, state, f = read(diagram, station, hand, settle(diagram))
        out[loop] = (state, f)
    assert out["python"][0] == out["linear"][0]
    if expected is not None:
        assert out["linear"][0].label == expected
    np.testing.assert_allclose(out["linear"][1], out["python"][1], atol=1e-3)


def test_linear_loop_names_and_periods(kin):
    diagram, station, hand = hand_rig(None)
    names = {s.get_name() for s in station.diagram.GetSystems()}
    assert {"finger_pd_cascade", "finger_drive_limit", "finger_joint_drive",
            "finger_torque_sensor", "finger_torque_filter", "finger_torque_noise",
            "hand_driver", "grasp_check"} <= names
    assert type(hand["finger_pd_cascade"]).__name__ == "LinearSystem"
    assert type(hand["finger_drive_limit"]).__name__ == "Saturation"
    # The two rates: the loop at 1 kHz, the hand driver and the grasp check at 200 Hz.
    for name in ("finger_pd_cascade", "finger_joint_drive", "finger_torque_sensor",
                 "finger_torque_filter"):
        assert hand[name].time_period() == 0.001
    for name in ("hand_driver", "grasp_check"):
        attr = hand[name].GetUniquePeriodicDiscreteUpdateAttribute()
        assert attr.period_sec() == 0.005 and attr.offset_sec() == 0.0
    assert len(FINGERS) * 3 == kin.num_joints


def test_unknown_loop_is_a_one_line_error():
    from assistive_drake.scenario import ScenarioError
    with pytest.raises(ScenarioError, match="loop: expected one of linear, python"):
        HandCascadeParams(loop="matlab").check_values("f.yaml", "drivers.hand.cascade")
    with pytest.raises(ScenarioError, match="periods"):
        HandCascadeParams(cascade=FingerPdCascadeParams(period=0.002)).check_values(
            "f.yaml", "drivers.hand.cascade")
