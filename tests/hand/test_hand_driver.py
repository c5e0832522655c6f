"""HandDriver: the planned grasp of the known bottle, the rate-limited desired positions, and
closing that stops against the object."""

import numpy as np
import pytest

from assistive_drake.hand import (FINGERS, FingerPdCascadeParams, HandDriver, HandDriverParams,
                                  HandKinematics, HandMode)
from assistive_drake.robot_plant import make_parser

from test_hand_rig import hand_rig, read, settle

H = HandDriverParams().period  # 200 Hz


@pytest.fixture(scope="module")
def kin():
    return HandKinematics("package://assistive_drake/hand5.sdf")


@pytest.fixture(scope="module")
def kp(kin):
    return FingerPdCascadeParams().per_joint(kin.joint_names)[0]


@pytest.fixture(scope="module")
def driver(kin, kp):
    return HandDriver(kin, kp, HandDriverParams())


def step(driver, command, q_fd=None):
    ctx = driver.CreateDefaultContext()
    driver.get_input_port_hand_command().FixValue(ctx, command)
    if q_fd is not None:
        ctx.get_mutable_discrete_state(0).SetFromVector(q_fd)
    update = driver.EvalUniquePeriodicDiscreteUpdate(ctx)
    return update.get_vector(0).value().copy(), update.get_vector(1).value().copy()


def test_ports(driver):
    assert driver.get_input_port_hand_command().get_name() == "hand_command"
    assert driver.get_input_port_hand_command().size() == 2
    assert driver.get_output_port_desired_position().get_name() == "desired_position"
    assert driver.get_output_port_desired_position().size() == 15
    assert driver.get_output_port_desired_force().get_name() == "desired_force"
    assert driver.get_output_port_desired_force().size() == 15


def test_plan_is_the_stated_formula(driver, kin, kp):
    plan = driver.plan(2.0)
    J_c = kin.tip_jacobians(plan.q_contact)
    J_r = kin.tip_jacobians(plan.q_rest)
    lateral = {f: abs(driver.postures[f].normal[1]) for f in FINGERS}
    thumb_scale = sum(lateral[f] for f in FINGERS[1:]) / lateral["thumb"]
    assert thumb_scale == pytest.approx(4.0, rel=1e-4)  # mirror-symmetric hand
    for i, finger in enumerate(FINGERS):
        iq = kin.finger_q[finger]
        normal = driver.postures[finger].normal
        scale = thumb_scale if finger == "thumb" else 1.0  # the thumb balances four fingers
        np.testing.assert_allclose(plan.f_tip[i], 2.0 * scale * normal, atol=1e-9)
        np.testing.assert_allclose(plan.q_desired[iq],
                                   plan.q_contact[iq] + J_c[finger].T @ plan.f_tip[i] / kp[iq],
                                   atol=1e-12)
        tau = kp[iq] * (plan.q_desired[iq] - plan.q_rest[iq])
        np.testing.assert_allclose(J_r[finger].T @ plan.f_desired[i], tau, atol=1e-12)
    # Lateral balance of the desired pushes: the thumb's against the four fingers'.
    assert plan.f_tip[:, 1].sum() == pytest.approx(0.0, abs=1e-9)


def test_closing_target_stops_short_of_the_joint_limits(driver, kin):
    q_fd = driver.plan(2.0).q_desired
    assert np.all(q_fd <= kin.upper - HandDriverParams().limit_margin + 1e-12)
    # A finger that finds no object closes only a few tenths of a radian past first touch.
    flexion = np.r_[[kin.finger_q[f][1:] for f in FINGERS]].ravel()
    assert np.all(q_fd[flexion] < 0.7)
    assert np.all(q_fd[flexion] > driver.q_contact[flexion])


def test_grasp_force_level_scales_the_push_in(driver):
    p2, p3 = driver.plan(2.0), driver.plan(3.0)
    np.testing.assert_allclose(p3.q_desired - p3.q_contact,
                               1.5 * (p2.q_desired - p2.q_contact), atol=1e-12)
    assert driver.plan(0.0) is driver.plan(HandDriverParams().grasp_force)  # <= 0: default


@pytest.mark.parametrize("mode", list(HandMode))
def test_rate_limited_update(driver, mode):
    q_fd, f_fd = step(driver, [float(mode), 2.0])
    target, forces = driver.target([float(mode), 2.0])
    limit = HandDriverParams().closing_speed * H
    np.testing.assert_allclose(q_fd, np.clip(target, -limit, limit), atol=1e-15)
    np.testing.assert_allclose(f_fd, forces)
    if mode == HandMode.GRASP:
        np.testing.assert_allclose(f_fd, driver.plan(2.0).f_desired.ravel())
        # Near the target it lands on it.
        q_fd, _ = step(driver, [float(mode), 2.0], target - 0.3 * limit)
        np.testing.assert_allclose(q_fd, target, atol=1e-15)
    else:
        assert np.all(f_fd == 0)
    if mode == HandMode.OPEN:
        np.testing.assert_allclose(target, 0.0)
    if mode == HandMode.PRESHAPE:
        np.testing.assert_allclose(target, 0.5 * driver.q_contact)


@pytest.mark.parametrize("command", [[7.0, 2.0], [1.5, 2.0], [np.nan, 2.0], [2.0, np.inf],
                                     [-1.0, 0.0]])
def test_bad_commands_are_refused_with_one_line(driver, command):
    with pytest.raises(ValueError, match="hand_command") as info:
        driver.target(command)
    assert "\n" not in str(info.value)


def test_bad_arguments(kin, kp):
    with pytest.raises(ValueError, match="kp must be 15"):
        HandDriver(kin, kp[:3])
    zero = kp.copy()
    zero[4] = 0.0
    with pytest.raises(ValueError, match="flexion joints must be > 0"):
        HandDriver(kin, zero)
    with pytest.raises(ValueError, match="object_diameter"):
        HandDriver(kin, kp, HandDriverParams(object_diameter=0.0))


def test_closing_on_nothing_stops_at_the_desired_posture(driver):
    """No object: every finger closes to q_fd (not to its limit) and its torque vanishes."""
    diagram, station, hand = hand_rig(None)
    q, tau, _, _ = read(diagram, station, hand, settle(diagram, 0.6))
    q_fd = hand["hand_driver"].plan(2.0).q_desired
    # Gravity (palm x up) pulls the fingers' abduction a little; flexion reaches q_fd.
    flexion = np.r_[[hand["kinematics"].finger_q[f][1:] for f in FINGERS]].ravel()
    np.testing.assert_allclose(q[flexion], q_fd[flexion], atol=0.01)
    assert np.all(np.abs(tau) < 0.01)


def test_closing_stops_against_the_object():
    """Bottle at the tcp: each finger stops on it, short of q_fd, and the joint torque the
    sensor reads is the spring's K_P (q_fd − q) (the torque loop tracks τ_fd)."""
    diagram, station, hand = hand_rig((0.0, 0.0, 0.0))
    q, tau, _, f = read(diagram, station, hand, settle(diagram, 0.6))
    kin = hand["kinematics"]
    plan = hand["hand_driver"].plan(2.0)
    kp = FingerPdCascadeParams().per_joint(kin.joint_names)[0]
    for finger in FINGERS:
        iq = kin.finger_q[finger]
        assert np.all(q[iq[1:]] < plan.q_desired[iq[1:]] - 0.05), finger
        np.testing.assert_allclose(tau[iq[1:]], kp[iq[1:]] * (plan.q_desired[iq[1:]] -
                                                             q[iq[1:]]), rtol=0.05, atol=0.005)
