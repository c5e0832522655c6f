"""SlipAdaptiveGraspController: the UCF-MANUS law by hand, on its ideal model, under bad input."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import (SlipAdaptiveGraspController, SlipAdaptiveGraspController_,
                                  SlipAdaptiveGraspParams, SlipIdealObject,
                                  SlipIdealObjectParams)
from assistive_drake.hand.slip_adaptive_grasp_controller import (
    ARMED, DESIRED_FORCE, FINGER_VELOCITY, FORCE_ERROR, INVALID_TIME, KAPPA_HAT, MU_HAT,
    NUM_DISCRETE_STATES, SLIP_HELD, THETA1_HAT, THETA2_HAT, W_HAT, slip_lyapunov)

P = SlipAdaptiveGraspParams()


def discrete(params=P, state=None, force=1.05, slip=0.0):
    c = SlipAdaptiveGraspController(params)
    ctx = c.CreateDefaultContext()
    if state is not None:
        ctx.get_mutable_discrete_state(0).SetFromVector(state)
    c.get_input_port_applied_force().FixValue(ctx, [force])
    c.get_input_port_slip_velocity().FixValue(ctx, [slip])
    return c, ctx


def step(c, ctx):
    """One update; the context then holds the new state."""
    x = c.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector()
    ctx.get_mutable_discrete_state(0).SetFromVector(x)
    return x


def rest_state(params=P, armed=1.0):
    """Estimates at their initial values, F_a = F_d, no slip."""
    x = np.zeros(NUM_DISCRETE_STATES)
    x[W_HAT] = params.initial_force_N * params.initial_friction
    x[MU_HAT], x[KAPPA_HAT] = params.initial_friction, params.initial_stiffness
    x[THETA1_HAT], x[THETA2_HAT] = params.initial_theta
    x[DESIRED_FORCE] = params.initial_force_N
    x[ARMED] = armed
    return x


def test_ports_discrete_and_continuous():
    for params in (P, dataclasses.replace(P, time_step=0.0)):
        c = SlipAdaptiveGraspController(params)
        assert c.get_input_port_applied_force().get_name() == "applied_force"
        assert c.get_input_port_slip_velocity().get_name() == "slip_velocity"
        assert c.get_input_port_applied_force().size() == 1
        assert c.get_input_port_slip_velocity().size() == 1
        assert c.get_output_port_finger_velocity().get_name() == "finger_velocity"
        assert c.get_output_port_desired_force().get_name() == "desired_force"
        assert c.get_output_port_estimates().size() == 5
    c = SlipAdaptiveGraspController(P)
    ctx = c.CreateDefaultContext()
    assert ctx.get_discrete_state(0).size() == NUM_DISCRETE_STATES
    np.testing.assert_allclose(ctx.get_discrete_state(0).CopyToVector(), rest_state(armed=0.0))
    # The discrete law's outputs are state outputs: no direct feedthrough.
    assert not c.HasAnyDirectFeedthrough()
    cont = SlipAdaptiveGraspController(dataclasses.replace(P, time_step=0.0))
    np.testing.assert_allclose(cont.CreateDefaultContext().get_continuous_state_vector()
                               .CopyToVector(), rest_state()[:5])


def by_hand(p, W, mu, kappa, th1, th2, F_a, v):
    """The law of DESIGN.md §5.2, written out again."""
    F_d = (W + p.k1 * v) / mu
    F_e = F_a - F_d
    W_dot = p.gamma1 * v
    mu_dot = -p.gamma2 / mu * (W + p.k1 * v) * v
    F_dm = -mu_dot / mu**2 * (W + p.k1 * v) + W_dot / mu
    Y = np.array([p.k1 / mu, -p.k1 / mu * F_a])
    u = v - p.k2 * F_e + Y @ [th1, th2] + F_dm
    return dict(F_d=F_d, F_e=F_e, v_g=u / kappa,
                rates=np.array([W_dot, mu_dot, p.gamma3 / kappa * u * F_e,
                                *(-p.gamma4 * Y * F_e)]))


@pytest.mark.parametrize("F_a,v", [(1.05, 0.0), (0.7, 0.004), (1.6, 0.012), (2.0, -0.003)])
def test_one_discrete_update_by_hand(F_a, v):
    x = rest_state()
    x[THETA1_HAT], x[THETA2_HAT], x[KAPPA_HAT] = 0.4, 0.2, 650.0
    c, ctx = discrete(state=x, force=F_a, slip=v)
    expected = by_hand(P, *x[:5], F_a, v)
    new = step(c, ctx)
    h = P.time_step
    np.testing.assert_allclose(new[:5], x[:5] + h * expected["rates"], rtol=1e-12)
    np.testing.assert_allclose([new[FORCE_ERROR], new[DESIRED_FORCE], new[FINGER_VELOCITY]],
                               [expected["F_e"], expected["F_d"], expected["v_g"]], rtol=1e-12)
    assert new[SLIP_HELD] == v and new[INVALID_TIME] == 0.0
    # The outputs are the new state.
    assert c.get_output_port_finger_velocity().Eval(ctx)[0] == pytest.approx(expected["v_g"])
    assert c.get_output_port_desired_force().Eval(ctx)[0] == pytest.approx(expected["F_d"])
    np.testing.assert_allclose(c.get_output_port_estimates().Eval(ctx), new[:5])


def test_continuous_derivatives_by_hand():
    params = dataclasses.replace(P, time_step=0.0)
    c = SlipAdaptiveGraspController(params)
    ctx = c.CreateDefaultContext()
    x = np.array([3.0, 2.1, 700.0, 0.3, -0.1])
    ctx.SetContinuousState(x)
    c.get_input_port_applied_force().FixValue(ctx, [1.3])
    c.get_input_port_slip_velocity().FixValue(ctx, [0.006])
    expected = by_hand(params, *x, 1.3, 0.006)
    np.testing.assert_allclose(c.EvalTimeDerivatives(ctx).CopyToVector(), expected["rates"],
                               rtol=1e-12)
    assert c.get_output_port_finger_velocity().Eval(ctx)[0] == pytest.approx(expected["v_g"])
    assert c.get_output_port_desired_force().Eval(ctx)[0] == pytest.approx(expected["F_d"])


def test_at_rest_the_desired_force_is_W_over_mu():
    c, ctx = discrete(state=rest_state(), force=1.05, slip=0.0)
    for _ in range(20):
        x = step(c, ctx)
    np.testing.assert_allclose(x[:5], rest_state()[:5])
    assert x[DESIRED_FORCE] == pytest.approx(P.initial_force_N)
    assert x[FINGER_VELOCITY] == pytest.approx(0.0, abs=1e-15)


def test_estimates_frozen_until_the_first_slip_reading():
    c, ctx = discrete(state=rest_state(armed=0.0), force=0.2, slip=0.0)
    x = step(c, ctx)
    np.testing.assert_allclose(x[:5], rest_state()[:5])  # not adapting while holding
    assert x[ARMED] == 0.0
    # Only the force loop acts: v_g = -k2 F_e / kappa.
    assert x[FINGER_VELOCITY] == pytest.approx(P.k2 * (P.initial_force_N - 0.2)
                                               / P.initial_stiffness)
    c.get_input_port_slip_velocity().FixValue(ctx, [0.002])
    x = step(c, ctx)
    assert x[ARMED] == 1.0 and x[W_HAT] > rest_state()[W_HAT]
    c.get_input_port_slip_velocity().FixValue(ctx, [0.0])
    assert step(c, ctx)[ARMED] == 1.0  # stays armed


def test_projection_keeps_mu_and_kappa_positive():
    x = rest_state()
    x[MU_HAT] = P.friction_min * 1.0001
    x[KAPPA_HAT] = P.stiffness_min * 1.0001
    c, ctx = discrete(state=x, force=0.1, slip=0.5)  # huge slip: mu_hat wants to fall
    for _ in range(50):
        x = step(c, ctx)
        assert x[MU_HAT] >= P.friction_min and x[KAPPA_HAT] >= P.stiffness_min
    assert x[MU_HAT] == P.friction_min


def test_bad_parameters():
    for bad, match in ((dict(k1=-1.0), "k1"), (dict(gamma3=0.0), "gamma3"),
                       (dict(initial_friction=0.0), "initial_friction"),
                       (dict(initial_friction=0.05), "initial_friction"),
                       (dict(initial_theta=[1.0]), "initial_theta"),
                       (dict(time_step=math.nan), "time_step"),
                       (dict(stiffness_min=-1.0), "stiffness_min")):
        with pytest.raises(ValueError, match=match):
            SlipAdaptiveGraspController(dataclasses.replace(P, **bad))


def test_autodiff_and_linearize_at_rest():
    c, ctx = discrete(state=rest_state(), force=P.initial_force_N, slip=0.0)
    assert isinstance(c.ToAutoDiffXd(), SlipAdaptiveGraspController_[AutoDiffXd])
    h, mu, W, kappa = P.time_step, P.initial_friction, rest_state()[W_HAT], P.initial_stiffness
    force, slip = c.get_input_port_applied_force(), c.get_input_port_slip_velocity()
    v_g = c.get_output_port_finger_velocity().get_index()
    lin_v = Linearize(c, ctx, input_port_index=slip.get_index(), output_port_index=v_g,
                      equilibrium_check_tolerance=1e-12)
    assert lin_v.time_period() == h
    B = lin_v.B().ravel()
    assert B[W_HAT] == pytest.approx(h * P.gamma1)
    assert B[MU_HAT] == pytest.approx(-h * P.gamma2 * W / mu)
    assert B[FORCE_ERROR] == pytest.approx(-P.k1 / mu)
    # dv_g/dv = (1 + k2 k1/mu + dF_dm/dv)/kappa with dF_dm/dv = gamma2 W²/mu³ + gamma1/mu.
    assert B[FINGER_VELOCITY] == pytest.approx(
        (1 + P.k2 * P.k1 / mu + P.gamma2 * W**2 / mu**3 + P.gamma1 / mu) / kappa)
    np.testing.assert_allclose(lin_v.C()[0], np.eye(NUM_DISCRETE_STATES)[FINGER_VELOCITY])
    lin_F = Linearize(c, ctx, input_port_index=force.get_index(), output_port_index=v_g,
                      equilibrium_check_tolerance=1e-12)
    B = lin_F.B().ravel()
    assert B[FINGER_VELOCITY] == pytest.approx(-P.k2 / kappa)
    assert B[FORCE_ERROR] == pytest.approx(1.0)
    np.testing.assert_allclose(B[[THETA1_HAT, THETA2_HAT]],
                               -h * P.gamma4 * np.array([P.k1 / mu, -P.k1 / mu * W / mu]))
    # The estimates are integrators of the slip and force error: eigenvalues 1 at rest.
    A = lin_F.A()
    np.testing.assert_allclose(np.diag(A)[:5], 1.0)


# The ideal model -------------------------------------------------------------------------------

IDEAL_CASES = [  # (law parameters, true object): several gains, wrong initial estimates
    (dict(), dict()),
    (dict(k1=10.0, k2=20.0, gamma1=200.0, gamma2=5.0, gamma3=1e3, gamma4=10.0),
     dict(mass_kg=0.55, weight_N=0.55 * 9.81, friction=2.18, stiffness=1200.0)),
    (dict(k1=5.0, k2=10.0, gamma1=100.0, gamma2=2.0, gamma3=1e3, gamma4=1.0,
          initial_stiffness=300.0, initial_theta=[2.0, 1.0]),
     dict(mass_kg=0.55, weight_N=5.4, friction=1.5, stiffness=600.0,
          initial_slip_velocity=0.02)),
    (dict(k1=30.0, k2=40.0, gamma1=1000.0, gamma2=100.0, gamma3=1e4, gamma4=10.0),
     dict(mass_kg=0.30, weight_N=2.94, friction=2.4, stiffness=900.0, initial_force_N=0.0)),
]


@pytest.mark.parametrize("law,obj", IDEAL_CASES)
def test_lyapunov_function_never_increases_on_the_ideal_model(law, obj):
    p = dataclasses.replace(P, time_step=0.0, **law)
    o = SlipIdealObjectParams(**obj)
    builder = DiagramBuilder()
    c = builder.AddSystem(SlipAdaptiveGraspController(p))
    plant = builder.AddSystem(SlipIdealObject(o))
    builder.Connect(plant.get_output_port_applied_force(), c.get_input_port_applied_force())
    builder.Connect(plant.get_output_port_slip_velocity(), c.get_input_port_slip_velocity())
    builder.Connect(c.get_output_port_finger_velocity(), plant.get_input_port_finger_velocity())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    cc, oc = c.GetMyContextFromRoot(ctx), plant.GetMyContextFromRoot(ctx)
    simulator = Simulator(diagram, ctx)
    ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.01)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    V = []

    def monitor(root):
        v, F_a = oc.get_continuous_state_vector().CopyToVector()
        e = cc.get_continuous_state_vector().CopyToVector()
        V.append(slip_lyapunov(p, m=o.mass_kg, W=o.weight_N, mu=o.friction, kappa=o.stiffness,
                               v=v, F_a=F_a, W_hat=e[0], mu_hat=e[1], kappa_hat=e[2],
                               theta_hat=e[3:]))
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.AdvanceTo(10.0)
    V = np.array(V)
    assert len(V) > 100
    assert np.max(np.diff(V)) <= 1e-9 * V[0]  # never increases (integration tolerance)
    v, F_a = oc.get_continuous_state_vector().CopyToVector()
    e = cc.get_continuous_state_vector().CopyToVector()
    F_e = F_a - (e[0] + p.k1 * v) / e[1]
    assert abs(v) < 1e-6 and abs(F_e) < 1e-6
    # At rest the law holds the object with the smallest force that can: F_a = W/μ.
    assert F_a == pytest.approx(o.weight_N / o.friction, rel=1e-5)
    assert e[1] > 0 and e[2] > 0


def ideal_loop(p, o):
    builder = DiagramBuilder()
    c = builder.AddSystem(SlipAdaptiveGraspController(p))
    plant = builder.AddSystem(SlipIdealObject(o))
    builder.Connect(plant.get_output_port_applied_force(), c.get_input_port_applied_force())
    builder.Connect(plant.get_output_port_slip_velocity(), c.get_input_port_slip_velocity())
    builder.Connect(c.get_output_port_finger_velocity(), plant.get_input_port_finger_velocity())
    return builder.Build(), c, plant


@pytest.mark.parametrize("law,obj", IDEAL_CASES)
def test_lyapunov_derivative_is_minus_k1_v2_minus_mu_k2_Fe2(law, obj):
    """V̇ = ∇V·ẋ = −k₁v² − μk₂F_e² at random states of the closed loop (DESIGN.md §5.2)."""
    p = dataclasses.replace(P, time_step=0.0, **law)
    o = SlipIdealObjectParams(**obj)
    diagram, c, plant = ideal_loop(p, o)
    ctx = diagram.CreateDefaultContext()
    cc, oc = c.GetMyContextFromRoot(ctx), plant.GetMyContextFromRoot(ctx)

    def V(v, F_a, e):
        return slip_lyapunov(p, m=o.mass_kg, W=o.weight_N, mu=o.friction, kappa=o.stiffness,
                             v=v, F_a=F_a, W_hat=e[0], mu_hat=e[1], kappa_hat=e[2],
                             theta_hat=e[3:])

    rng = np.random.default_rng(5)
    for _ in range(20):
        x_o = np.array([rng.uniform(-0.05, 0.05), rng.uniform(0.0, 4.0)])
        x_c = np.array([rng.uniform(0.5, 6.0), rng.uniform(0.5, 3.0),
                        rng.uniform(200.0, 2000.0), *rng.uniform(-5.0, 5.0, 2)])
        oc.SetContinuousState(x_o)
        cc.SetContinuousState(x_c)
        xdot_o = plant.EvalTimeDerivatives(oc).CopyToVector()
        xdot_c = c.EvalTimeDerivatives(cc).CopyToVector()
        x, xdot = np.r_[x_o, x_c], np.r_[xdot_o, xdot_c]
        grad = np.zeros(x.size)
        for i in range(x.size):  # V is a polynomial of low degree: central differences
            d = 1e-6 * max(1.0, abs(x[i]))
            xp, xm = x.copy(), x.copy()
            xp[i] += d
            xm[i] -= d
            grad[i] = (V(xp[0], xp[1], xp[2:]) - V(xm[0], xm[1], xm[2:])) / (2 * d)
        v, F_a = x_o
        F_e = F_a - (x_c[0] + p.k1 * v) / x_c[1]
        expected = -p.k1 * v**2 - o.friction * p.k2 * F_e**2
        assert grad @ xdot == pytest.approx(expected, rel=1e-5, abs=1e-8)


def test_discrete_law_on_the_ideal_model_holds_with_the_minimum_force():
    p = dataclasses.replace(P, adapt_from_slip=False)
    o = SlipIdealObjectParams(mass_kg=0.55, weight_N=0.55 * 9.81, friction=2.18, stiffness=1000.)
    builder = DiagramBuilder()
    c = builder.AddSystem(SlipAdaptiveGraspController(p))
    plant = builder.AddSystem(SlipIdealObject(o))
    builder.Connect(plant.get_output_port_applied_force(), c.get_input_port_applied_force())
    builder.Connect(plant.get_output_port_slip_velocity(), c.get_input_port_slip_velocity())
    builder.Connect(c.get_output_port_finger_velocity(), plant.get_input_port_finger_velocity())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    Simulator(diagram, ctx).AdvanceTo(5.0)
    v, F_a = plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    assert abs(v) < 1e-5
    assert F_a == pytest.approx(o.weight_N / o.friction, rel=1e-4)


# Bad sensor input ------------------------------------------------------------------------------

def _bursts():
    """Slip readings: bursts of missing ones (NaN, ±inf), each ≤ 50 ms, between valid ones."""
    valid = st.floats(min_value=-0.02, max_value=0.05, allow_nan=False)
    bad = st.sampled_from([math.nan, math.inf, -math.inf])
    segment = st.tuples(bad, st.integers(min_value=1, max_value=50), valid,
                        st.integers(min_value=1, max_value=30))
    return st.lists(segment, min_size=1, max_size=6)


@settings(max_examples=40, deadline=None)
@given(readings=_bursts(), held=st.floats(min_value=0.0, max_value=0.03),
       force=st.floats(min_value=0.5, max_value=3.0))
def test_missing_slip_readings_never_open_the_gripper(readings, held, force):
    x = rest_state()
    x[SLIP_HELD] = held
    c, ctx = discrete(state=x, force=force)
    slip = c.get_input_port_slip_velocity()
    for bad, n_bad, good, n_good in readings:
        for value, count in ((bad, n_bad), (good, n_good)):
            slip.FixValue(ctx, [value])
            for _ in range(count):
                x = step(c, ctx)
                assert np.all(np.isfinite(x))
                assert x[MU_HAT] >= P.friction_min and x[KAPPA_HAT] >= P.stiffness_min
                if not math.isfinite(value):
                    assert x[FINGER_VELOCITY] >= 0.0  # may tighten, never open
                    assert x[INVALID_TIME] <= 0.05 + 1e-9


def test_missing_force_reading_holds_the_fingers():
    x = rest_state()
    for bad in (math.nan, math.inf):
        c, ctx = discrete(state=x, force=bad, slip=0.01)
        new = step(c, ctx)
        assert np.all(np.isfinite(new))
        assert new[FINGER_VELOCITY] == 0.0
        np.testing.assert_allclose(new[:5], x[:5])


def test_a_dropout_holds_the_last_slip_reading_then_counts_it_as_zero():
    x = rest_state()
    c, ctx = discrete(state=x, force=1.05, slip=0.004)
    step(c, ctx)
    c.get_input_port_slip_velocity().FixValue(ctx, [math.nan])
    W = []
    for _ in range(80):
        W.append(step(c, ctx)[W_HAT])
    dW = np.diff(W)
    held = round(P.dropout_hold_s / P.time_step)
    np.testing.assert_allclose(dW[:held - 2], P.time_step * P.gamma1 * 0.004, rtol=1e-9)
    np.testing.assert_allclose(dW[held + 1:], 0.0, atol=1e-15)
