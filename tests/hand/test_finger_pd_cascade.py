"""FingerPdCascade (D8, D9): hand-computed torques, a step response, poles of the loop."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import FingerPdCascade, FingerPdCascade_, FingerPdCascadeParams

from test_finger_rig import (GAINS, H, continuous_poles, discrete_model, finger_loop,
                             linearize_discrete)

KP, KD, KT, KJ = [0.5, 0.25], [0.01, 0.002], 1.5, 0.002
#: hand5's joint inertias (mass-matrix diagonal): abduction, proximal, distal.
JOINT_INERTIA = (3.8e-4, 3.8e-4, 4.47e-5)


def make():
    return FingerPdCascade(KP, KD, KT, KJ, H)


def test_ports():
    c = make()
    assert c.get_input_port_estimated_state().get_name() == "estimated_state"
    assert c.get_input_port_estimated_state().size() == 4
    assert c.get_input_port_desired_position().get_name() == "desired_position"
    assert c.get_input_port_desired_position().size() == 2
    assert c.get_input_port_measured_torque().get_name() == "measured_torque"
    assert c.get_input_port_measured_torque().size() == 2
    assert c.get_output_port_commanded_torque().get_name() == "commanded_torque"
    assert c.get_output_port_commanded_torque().size() == 2
    assert c.get_output_port_desired_torque().get_name() == "desired_torque"
    # Outputs are state: no direct feedthrough from any input.
    for i in range(c.num_input_ports()):
        for o in range(c.num_output_ports()):
            assert not c.HasDirectFeedthrough(i, o)


@pytest.mark.parametrize("q,v,q_d,tau_f,tau_prev", [
    ([0.1, 0.2], [0.0, 0.0], [0.4, 0.5], [0.0, 0.0], [0.0, 0.0]),
    ([0.3, -0.1], [1.0, -2.0], [0.2, 0.6], [0.12, -0.03], [0.10, 0.01]),
    ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.2, 0.1], [0.25, 0.05]),
])
def test_hand_computed_torques(q, v, q_d, tau_f, tau_prev):
    c = make()
    ctx = c.CreateDefaultContext()
    c.get_input_port_estimated_state().FixValue(ctx, np.r_[q, v])
    c.get_input_port_desired_position().FixValue(ctx, q_d)
    c.get_input_port_measured_torque().FixValue(ctx, tau_f)
    ctx.SetDiscreteState(np.r_[0.0, 0.0, tau_prev, 0.0, 0.0])  # [τ_fm, τ_f(k−1), τ_fd]
    update = c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value()
    q, v, q_d, tau_f, tau_prev = map(np.asarray, (q, v, q_d, tau_f, tau_prev))
    tau_fd = np.asarray(KP) * (q_d - q) - np.asarray(KD) * v
    tau_fm = tau_fd + KT * (tau_fd - tau_f) - KJ * (tau_f - tau_prev) / H
    np.testing.assert_allclose(update[0:2], tau_fm, atol=1e-12)
    np.testing.assert_allclose(update[2:4], tau_f, atol=1e-15)
    np.testing.assert_allclose(update[4:6], tau_fd, atol=1e-12)
    # The outputs show the state, i.e. the previous step's result.
    ctx.SetDiscreteState(update)
    np.testing.assert_allclose(c.get_output_port_commanded_torque().Eval(ctx), tau_fm)
    np.testing.assert_allclose(c.get_output_port_desired_torque().Eval(ctx), tau_fd)


def test_in_contact_at_rest_the_torque_loop_tracks_the_desired_torque():
    """With τ_f = τ_fd the inner loop adds nothing: τ_fm = τ_fd."""
    c = make()
    ctx = c.CreateDefaultContext()
    q, q_d = np.array([0.2, 0.3]), np.array([0.5, 0.7])
    tau_fd = np.asarray(KP) * (q_d - q)
    c.get_input_port_estimated_state().FixValue(ctx, np.r_[q, 0.0, 0.0])
    c.get_input_port_desired_position().FixValue(ctx, q_d)
    c.get_input_port_measured_torque().FixValue(ctx, tau_fd)
    ctx.SetDiscreteState(np.r_[0.0, 0.0, tau_fd, 0.0, 0.0])
    update = c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value()
    np.testing.assert_allclose(update[0:2], tau_fd, atol=1e-12)


def test_bad_arguments():
    with pytest.raises(ValueError, match="same length"):
        FingerPdCascade([1.0, 2.0], [0.1], 1.0, 0.0)
    with pytest.raises(ValueError, match="kp must be finite and >= 0"):
        FingerPdCascade([-1.0], [0.1], 1.0, 0.0)
    with pytest.raises(ValueError, match="k_t must be finite"):
        FingerPdCascade([1.0], [0.1], np.nan, 0.0)
    with pytest.raises(ValueError, match="period"):
        FingerPdCascade([1.0], [0.1], 1.0, 0.0, period=0.0)


def test_params_per_joint():
    p = FingerPdCascadeParams(kp=[1.0, 0.5, 0.25], kd=[0.02, 0.01, 0.002],
                              thumb_gain_scale=4.0)
    kp, kd = p.per_joint(["thumb_abduction", "thumb_proximal", "thumb_distal",
                          "index_abduction", "index_proximal", "index_distal"])
    np.testing.assert_allclose(kp, [4.0, 2.0, 1.0, 1.0, 0.5, 0.25])
    np.testing.assert_allclose(kd, [0.08, 0.04, 0.008, 0.02, 0.01, 0.002])
    with pytest.raises(ValueError, match="not named"):
        p.per_joint(["wrist"])


def test_autodiff_and_linearize_alone():
    c = make()
    assert isinstance(c.ToAutoDiffXd(), FingerPdCascade_[AutoDiffXd])
    ctx = c.CreateDefaultContext()
    c.get_input_port_estimated_state().FixValue(ctx, np.zeros(4))
    c.get_input_port_desired_position().FixValue(ctx, np.zeros(2))
    c.get_input_port_measured_torque().FixValue(ctx, np.zeros(2))
    # B per input port (u = [q, v], q_d, τ_f): the τ_fm rows are the gains of (D8, D9).
    B = np.hstack([Linearize(c, ctx, input_port_index=c.get_input_port(i).get_index()).B()
                   for i in range(3)])
    lin = Linearize(c, ctx)
    kp, kd = np.asarray(KP), np.asarray(KD)
    for j in range(2):
        row = B[j]
        expected = np.zeros(8)
        expected[j] = -(1 + KT) * kp[j]
        expected[2 + j] = -(1 + KT) * kd[j]
        expected[4 + j] = (1 + KT) * kp[j]
        expected[6 + j] = -KT - KJ / H
        np.testing.assert_allclose(row, expected, atol=1e-9)
    # State [τ_fm, τ_f(k−1), τ_fd]: only τ_f(k−1) feeds back, through K_J.
    np.testing.assert_allclose(lin.A()[0, 2:4], [KJ / H, 0.0], atol=1e-12)
    np.testing.assert_allclose(lin.A()[:, [0, 1, 4, 5]], 0.0, atol=1e-12)


# Closed loop: one finger joint with its cascade, drive and sensor --------------------------

def simulate_step(q_step, t_end=0.6, **kw):
    diagram, parts = finger_loop(q_desired=q_step, **kw)
    sim = Simulator(diagram)
    plant = parts["plant"]
    t, q = [], []
    ctx = sim.get_mutable_context()
    sim.Initialize()
    for k in range(int(round(t_end / H))):
        sim.AdvanceTo((k + 1) * H)
        t.append(ctx.get_time())
        q.append(plant.GetPositions(plant.GetMyContextFromRoot(ctx))[0])
    return np.array(t), np.array(q)


#: Documented step response of a finger joint in free motion with the default gains (hand5's
#: inertias): overshoot at most 2 % of the step (measured: 1.4 % on the four fingers'
#: abduction joints, ζ ≈ 0.8; none on every flexion joint and on the thumb), within 2 % of
#: the target after 0.15 s.
STEP_OVERSHOOT = 0.02


@pytest.mark.parametrize("joint", range(3), ids=["abduction", "proximal", "distal"])
@pytest.mark.parametrize("scale", [1.0, 4.0], ids=["finger", "thumb"])
def test_step_settles_without_overshoot(joint, scale):
    p = FingerPdCascadeParams()
    gains = dict(kp=scale * p.kp[joint], kd=scale * p.kd[joint], k_t=p.k_t, k_j=p.k_j)
    step = 0.3
    t, q = simulate_step(step, gains=gains, inertia=JOINT_INERTIA[joint])
    overshoot = max(0.0, q.max() - step) / step
    assert overshoot <= STEP_OVERSHOOT, overshoot
    if joint > 0:  # the flexion joints do not overshoot at all
        assert overshoot < 1e-4
    assert np.all(np.abs(q[t >= 0.15] - step) <= 0.02 * step)
    assert abs(q[-1] - step) < 1e-4


def test_step_against_a_spring_rests_where_the_spring_balances():
    """In contact (k_e) the finger stops at K_P q_d / (K_P + k_e): the torque loop does not
    change the statics, and the measured torque equals τ_fd there."""
    k_e = 2.0
    step = 0.3
    diagram, parts = finger_loop(q_desired=step, k_e=k_e)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    ctx = sim.get_context()
    plant, sensor = parts["plant"], parts["sensor"]
    q = plant.GetPositions(plant.GetMyContextFromRoot(ctx))[0]
    kp = GAINS["kp"]
    assert q == pytest.approx(kp * step / (kp + k_e), abs=1e-6)
    tau_f = sensor.get_output_port_measured_torque().Eval(sensor.GetMyContextFromRoot(ctx))
    assert tau_f[0] == pytest.approx(kp * (step - q), abs=1e-6)


def test_multi_group_linearization_matches_drake_linearize():
    """Drake's Linearize refuses contexts with several discrete state groups, so the loops
    below are linearised by AutoDiff of the one-step map; on a one-group system both agree."""
    c = make()
    ctx = c.CreateDefaultContext()
    c.get_input_port_estimated_state().FixValue(ctx, [0.1, 0.2, 0.0, 0.0])
    c.get_input_port_desired_position().FixValue(ctx, [0.3, 0.3])
    c.get_input_port_measured_torque().FixValue(ctx, [0.05, 0.02])
    lin = Linearize(c, ctx, equilibrium_check_tolerance=np.inf)
    np.testing.assert_allclose(linearize_discrete(c, ctx), lin.A(), atol=1e-12)


@pytest.mark.parametrize("k_e", [0.0, 2.0, 20.0])
def test_linearized_loop_has_the_poles_of_its_gains(k_e):
    diagram, parts = finger_loop(q_desired=0.0, k_e=k_e)
    ctx = diagram.CreateDefaultContext()
    poles = np.linalg.eigvals(linearize_discrete(diagram, ctx))
    assert np.all(np.abs(poles) < 1.0), np.abs(poles)
    # Exactly the hand-written one-step map of the loop (the plant's joint damping implicit).
    A, _ = discrete_model(k_e=k_e)
    expected = np.linalg.eigvals(A)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected), atol=1e-8)


#: Slow gains and a lightly damped joint, where the 2-sample delay and the drive lag are
#: negligible against the loop's period: the poles must then be those of the continuous law.
SLOW = dict(kp=0.05, kd=0.002, k_t=0.25, k_j=0.0001)
SLOW_DAMPING = 0.001


@pytest.mark.parametrize("k_e", [0.0, 0.2])
def test_poles_match_the_continuous_law_when_the_delays_are_negligible(k_e):
    """I s² + (b + (1+K_T) K_D + K_J k_e) s + (1+K_T)(K_P + k_e) = 0: the natural frequency
    of the linearised loop's dominant pair within 3 %, its damping ratio within 15 % (the
    ≈ 3 ms of sample delay and drive lag act as a negative damping ≈ stiffness × delay)."""
    diagram, _ = finger_loop(k_e=k_e, gains=SLOW, damping=SLOW_DAMPING)
    poles = np.linalg.eigvals(linearize_discrete(diagram, diagram.CreateDefaultContext()))
    A, _ = discrete_model(k_e=k_e, gains=SLOW, damping=SLOW_DAMPING)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(np.linalg.eigvals(A)),
                               atol=1e-8)
    dominant = poles[np.argmax(np.abs(poles))]
    s = np.log(complex(dominant)) / H
    s_c = continuous_poles(k_e=k_e, gains=SLOW, damping=SLOW_DAMPING)[0]
    assert abs(s_c.imag) > 0  # an underdamped pair
    assert abs(s) == pytest.approx(abs(s_c), rel=0.03)
    zeta, zeta_c = -s.real / abs(s), -s_c.real / abs(s_c)
    assert zeta == pytest.approx(zeta_c, rel=0.15)
    assert zeta < zeta_c  # the delays take damping away, never add it


def worst_pole(k_t, k_j, stiffnesses):
    """Largest |z| of the one-step map over hand5's joints (default K_P, K_D, the thumb's
    scaled) in contact of each stiffness, the contact implicit as in SAP."""
    p = FingerPdCascadeParams()
    worst = 0.0
    for scale in (1.0, p.thumb_gain_scale):
        for kp, kd, inertia in zip(p.kp, p.kd, JOINT_INERTIA):
            gains = dict(kp=scale * kp, kd=scale * kd, k_t=k_t, k_j=k_j)
            for k_e in stiffnesses:
                A, _ = discrete_model(k_e=k_e, gains=gains, inertia=inertia,
                                      implicit_contact=True)
                worst = max(worst, np.max(np.abs(np.linalg.eigvals(A))))
    return worst


def test_torque_loop_gains_are_limited_by_stiff_contact():
    """The default K_T, K_J keep every finger joint stable in contact from 0 to 1000 N·m/rad
    (the point contact of the pads is ≈ 4·10⁴ N/m, 15–100 N·m/rad at the joints); the
    paper-like K_T = 1 is not: the sensor and controller samples and the drive lag delay the
    torque feedback by ≈ 3 ms."""
    p = FingerPdCascadeParams()
    stiffnesses = np.r_[0.0, np.geomspace(0.5, 1000.0, 40)]
    assert worst_pole(p.k_t, p.k_j, stiffnesses) < 0.98
    assert worst_pole(1.0, p.k_j, stiffnesses) > 1.0


def test_noise_does_not_destabilise_the_loop():
    t, q = simulate_step(0.3, noise_std=0.002)
    assert np.all(np.abs(q[t >= 0.3] - 0.3) < 0.01)
