"""FrictionConeGraspCheck (D10, D11): the force estimate, the four grasp states, hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.systems.analysis import Simulator

from assistive_drake.hand import (FINGERS, FingerPdCascadeParams, FrictionConeGraspCheck,
                                  FrictionConeGraspCheckParams, GraspState, HandDriver,
                                  HandKinematics)
from assistive_drake.hand import grasp_check_jit
from assistive_drake.robot_plant import make_parser

from test_hand_rig import hand_rig, read

PARAMS = FrictionConeGraspCheckParams()


@pytest.fixture(scope="module")
def kin():
    return HandKinematics("package://assistive_drake/hand5.sdf")


@pytest.fixture(scope="module")
def check(kin):
    return FrictionConeGraspCheck(kin, PARAMS)


@pytest.fixture(scope="module")
def plan(kin):
    kp = FingerPdCascadeParams().per_joint(kin.joint_names)[0]
    return HandDriver(kin, kp).plan(2.0)


def rotate_in_flexion_plane(f, angle):
    """Turns each row of f (5 × 3) by ``angle`` about the palm's x axis."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return f @ R.T


def test_ports(check):
    names = [check.get_input_port(i).get_name() for i in range(check.num_input_ports())]
    assert names == ["estimated_state", "measured_torque", "desired_force"]
    assert [check.get_input_port(i).size() for i in range(3)] == [30, 15, 15]
    outputs = {check.get_output_port(i).get_name(): check.get_output_port(i).size()
               for i in range(check.num_output_ports())}
    assert outputs == {"grasp_state": 1, "contact_force": 15, "force_angle": 5,
                       "force_error": 5}
    for i in range(check.num_input_ports()):
        for o in range(check.num_output_ports()):
            assert not check.HasDirectFeedthrough(i, o)
    assert [s.label for s in GraspState] == ["no_contact", "valid", "not_enclosed",
                                             "pushed_out"]


def test_estimate_is_the_inverse_transposed_jacobian(check, kin, plan):
    q = plan.q_rest
    rng = np.random.default_rng(0)
    tau = rng.uniform(-0.2, 0.2, 15)
    f = check.estimate_forces(q, tau)
    J = kin.tip_jacobians(q)
    for i, finger in enumerate(FINGERS):
        exact = np.linalg.solve(J[finger].T, tau[kin.finger_v[finger]])
        # λ = 0.5 mm against a smallest singular value of ≈ 8 mm: within 1 %.
        np.testing.assert_allclose(f[i], exact, rtol=0.01, atol=0.01 * np.linalg.norm(exact))
    no_damping = FrictionConeGraspCheck(kin, FrictionConeGraspCheckParams(regularization=0.0))
    for i, finger in enumerate(FINGERS):
        exact = np.linalg.solve(J[finger].T, tau[kin.finger_v[finger]])
        np.testing.assert_allclose(no_damping.estimate_forces(q, tau)[i], exact, atol=1e-9)


def test_planned_forces_are_valid(check, plan):
    state, gamma, f_tilde = check.classify(plan.f_desired, plan.f_desired)
    assert state == GraspState.VALID
    np.testing.assert_allclose(gamma, 0.0, atol=1e-6)
    np.testing.assert_allclose(f_tilde, 0.0, atol=1e-12)


def test_angle_and_magnitude_error_by_hand(check, plan):
    """(D10) γ̃ is the angle between f_ext and f_fd, (D11) f̃ the difference of norms."""
    f_ext = 0.8 * rotate_in_flexion_plane(plan.f_desired, np.radians(7.0))
    _, gamma, f_tilde = check.classify(f_ext, plan.f_desired)
    np.testing.assert_allclose(np.degrees(gamma), 7.0, atol=1e-9)
    np.testing.assert_allclose(f_tilde, -0.2 * np.linalg.norm(plan.f_desired, axis=1),
                               atol=1e-12)


@pytest.mark.parametrize("name,make,expected", [
    ("no force", lambda f: 0 * f, GraspState.NO_CONTACT),
    ("below the contact threshold", lambda f: 0.02 * f / np.linalg.norm(f, axis=1)[:, None],
     GraspState.NO_CONTACT),
    ("slightly off, within the cone", lambda f: 1.1 * rotate_in_flexion_plane(f, 0.1),
     GraspState.VALID),
    ("turned 20°", lambda f: rotate_in_flexion_plane(f, np.radians(20)),
     GraspState.NOT_ENCLOSED),
    ("too weak", lambda f: 0.6 * f, GraspState.NOT_ENCLOSED),
    ("far outside the cone and weak", lambda f: 0.5 * rotate_in_flexion_plane(f, 1.1),
     GraspState.PUSHED_OUT),
])
def test_states(check, plan, name, make, expected):
    state, _, _ = check.classify(make(plan.f_desired), plan.f_desired)
    assert state == expected, name


def test_one_deviating_finger_is_tolerated_two_are_not(check, plan):
    f = plan.f_desired.copy()
    f[1] *= 1.8                       # the index presses much harder
    assert check.classify(f, plan.f_desired)[0] == GraspState.VALID
    f[4] = 0.0                        # and the little finger has lost contact
    assert check.classify(f, plan.f_desired)[0] == GraspState.NOT_ENCLOSED


def test_no_valid_grasp_without_the_thumb_or_without_the_fingers(check, plan):
    f = plan.f_desired.copy()
    f[0] = 0.0
    assert check.classify(f, plan.f_desired)[0] != GraspState.VALID
    f = plan.f_desired.copy()
    f[1:] = 0.0
    assert check.classify(f, plan.f_desired)[0] != GraspState.VALID


finite = st.floats(-50.0, 50.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.lists(finite, min_size=15, max_size=15), st.integers(0, 2),
       st.floats(0.0, 1.0))
def test_hostile_forces_never_valid_when_the_object_is_not_between(check, plan, values, case,
                                                                   scale):
    """Whatever the other forces, a grasp with no thumb force, or no force from the opposing
    fingers (the object is not between them), is never VALID."""
    f = np.asarray(values).reshape(5, 3)
    small = scale * PARAMS.contact_force * 0.99  # below the contact threshold
    if case == 0:
        f[0] = f[0] / max(np.linalg.norm(f[0]), 1e-12) * small
    elif case == 1:
        f[1:] = f[1:] / np.maximum(np.linalg.norm(f[1:], axis=1), 1e-12)[:, None] * small
    else:
        f[0] = 0.0
        f[1:] = 0.0
    assert check.classify(f, plan.f_desired)[0] != GraspState.VALID


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 1.0]), min_size=15,
                max_size=15))
def test_non_finite_torques_are_never_valid(check, plan, values):
    f = np.asarray(values, dtype=float).reshape(5, 3)
    f[np.isfinite(f)] *= plan.f_desired[np.isfinite(f)]
    if not np.all(np.isfinite(f)):
        assert check.classify(f, plan.f_desired)[0] != GraspState.VALID


def _planned_torques(kin, plan):
    torque = np.zeros(15)
    for finger in FINGERS:  # the torques of the planned grasp
        J = kin.tip_jacobians(plan.q_rest)[finger]
        torque[kin.finger_v[finger]] = J.T @ plan.f_desired[FINGERS.index(finger)]
    return torque


def _fixed(check, kin, plan, torque):
    ctx = check.CreateDefaultContext()
    check.get_input_port_estimated_state().FixValue(ctx, np.r_[plan.q_rest, np.zeros(15)])
    check.get_input_port_measured_torque().FixValue(ctx, torque)
    check.get_input_port_desired_force().FixValue(ctx, plan.f_desired.ravel())
    return ctx


def test_filter_at_1_khz_estimate_at_200_hz(kin, plan):
    """Two declared rates: the torque filter every 1 ms, the estimate every 5 ms with the
    filter's value of its own instant (events at 0, 1, …, 5 ms: six filter steps)."""
    check = FrictionConeGraspCheck(kin, PARAMS)
    torque = _planned_torques(kin, plan)
    ctx = _fixed(check, kin, plan, torque)
    beta = 1 - np.exp(-PARAMS.period / PARAMS.filter_time_constant)
    sim = Simulator(check, ctx)
    sim.AdvanceTo(0.0045)  # five filter steps (0..4 ms), one estimate (at 0, from β τ)
    np.testing.assert_allclose(ctx.get_discrete_state(0).value(),
                               (1 - (1 - beta) ** 5) * torque, rtol=1e-12)
    np.testing.assert_allclose(check.get_output_port_contact_force().Eval(ctx),
                               check.estimate_forces(plan.q_rest, beta * torque).ravel(),
                               rtol=1e-12, atol=1e-15)
    sim.AdvanceTo(0.0055)  # the estimate at 5 ms sees the sixth filter step
    np.testing.assert_allclose(
        check.get_output_port_contact_force().Eval(ctx),
        check.estimate_forces(plan.q_rest, (1 - (1 - beta) ** 6) * torque).ravel(),
        rtol=1e-12, atol=1e-15)
    sim.AdvanceTo(0.1)  # ten filter time constants
    assert GraspState(int(check.get_output_port_grasp_state().Eval(ctx)[0])) == \
        GraspState.VALID
    np.testing.assert_allclose(check.get_output_port_contact_force().Eval(ctx),
                               plan.f_desired.ravel(), rtol=0.02, atol=0.05)


def test_filtered_input_has_only_the_200_hz_event(kin, plan):
    check = FrictionConeGraspCheck(kin, PARAMS, filtered_input=True)
    torque = _planned_torques(kin, plan)
    ctx = _fixed(check, kin, plan, torque)
    assert check.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == \
        PARAMS.estimate_period
    sim = Simulator(check, ctx)
    sim.AdvanceTo(0.001)
    np.testing.assert_allclose(check.get_output_port_contact_force().Eval(ctx),
                               check.estimate_forces(plan.q_rest, torque).ravel(), rtol=1e-12)
    assert GraspState(int(check.get_output_port_grasp_state().Eval(ctx)[0])) == \
        GraspState.VALID


def test_closed_loop_fingertips_on_the_near_side_push_out():
    """In the hand rig, a bottle 70 mm beyond the tcp: the fingertips reach its near side
    and the check says PUSHED_OUT; before the fingers arrive it says NO_CONTACT."""
    diagram, station, hand = hand_rig((0.0, 0.0, 0.07))
    sim = Simulator(diagram)
    sim.AdvanceTo(0.03)
    assert read(diagram, station, hand, sim.get_context())[2] == GraspState.NO_CONTACT
    sim.AdvanceTo(0.6)
    assert read(diagram, station, hand, sim.get_context())[2] == GraspState.PUSHED_OUT


def test_bad_parameters(kin):
    with pytest.raises(ValueError, match="period"):
        FrictionConeGraspCheck(kin, FrictionConeGraspCheckParams(period=0.0))
    with pytest.raises(ValueError, match="min_valid_fingers"):
        FrictionConeGraspCheck(kin, FrictionConeGraspCheckParams(min_valid_fingers=5))
    with pytest.raises(ValueError, match="gamma_lim_deg"):
        FrictionConeGraspCheck(kin, FrictionConeGraspCheckParams(gamma_lim_deg=0.0))


@pytest.mark.skipif(not grasp_check_jit.AVAILABLE, reason="numba is not installed")
def test_the_compiled_path_equals_the_numpy_laws(kin, plan):
    """estimate_and_classify (numba) against estimate_forces + classify on random postures,
    torques and desired forces around the planned grasp (every state, zero and non-finite
    values included), to 1e-10."""
    compiled = FrictionConeGraspCheck(kin, PARAMS, use_jit=True)
    generic = FrictionConeGraspCheck(kin, PARAMS, use_jit=False)
    assert compiled._jit and not generic._jit
    rng = np.random.default_rng(11)
    planned = _planned_torques(kin, plan)
    seen = set()
    for trial in range(400):
        q = plan.q_rest + rng.normal(scale=[0.0, 0.05, 0.3][trial % 3], size=15)
        scale = rng.choice([0.0, 0.5, 1.0, 1.3])
        tau = scale * planned + rng.normal(scale=[0.0, 0.01, 0.1, 1.0][trial % 4], size=15)
        f_fd = plan.f_desired * rng.choice([0.0, 1.0], size=(5, 1)) if trial % 7 == 0 \
            else plan.f_desired + rng.normal(scale=0.3, size=(5, 3)) * (trial % 2)
        if trial % 50 == 0:
            tau[rng.integers(15)] = [np.nan, np.inf, -np.inf][trial % 3]
        state, gamma, f_tilde, f_ext = compiled.estimate_and_classify(q, tau, f_fd)
        f_ref = generic.estimate_forces(q, tau)
        reference = generic.classify(f_ref, f_fd)
        assert state == reference[0], trial
        np.testing.assert_allclose(f_ext, f_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(gamma, reference[1], rtol=0, atol=1e-10)
        np.testing.assert_allclose(f_tilde, reference[2], rtol=1e-10, atol=1e-10)
        seen.add(state)
    assert seen == set(GraspState)


def test_without_numba_the_check_runs_the_numpy_laws():
    import subprocess
    import sys
    code = ("from assistive_drake.hand import FrictionConeGraspCheck, HandKinematics\n"
            "from assistive_drake.hand import grasp_check_jit\n"
            "assert not grasp_check_jit.AVAILABLE\n"
            "kin = HandKinematics('package://assistive_drake/hand5.sdf')\n"
            "assert not FrictionConeGraspCheck(kin)._jit\n")
    env = dict(__import__("os").environ, ASSISTIVE_DRAKE_NO_JIT="1")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
