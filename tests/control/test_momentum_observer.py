"""MomentumObserver: the discrete recursion by hand, and estimates in closed loop."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import Linearize

from assistive_drake.control import (MomentumObserver, MomentumObserver_,
                                     MomentumObserverParams)
from assistive_drake.validation import ScenarioError

from kernel_fixtures import REST_Q, kernel_rig, rest_context, robot_plant


@pytest.fixture(scope="module")
def plant():
    return robot_plant()


def test_ports(plant):
    o = MomentumObserver(plant)
    assert o.get_input_port_estimated_state().get_name() == "estimated_state"
    assert o.get_input_port_estimated_state().size() == 14
    assert o.get_input_port_actuation().get_name() == "actuation"
    assert o.get_output_port_external_torque().get_name() == "external_torque"
    assert o.get_output_port_external_torque().size() == 7


def test_static_recursion_by_hand(plant):
    """At rest (q̇ = 0, p = 0) with τ_m = g − τ_e: the first update starts the observer
    (s₁ = p = 0, r₁ = 0), then s_k = s_{k−1} + h(−τ_e + r_{k−1}), r_k = −K s_k
    ⇒ r_k = τ_e (1 − (1 − K h)^(k−1)) for k ≥ 1."""
    K, h = 150.0, 0.001
    o = MomentumObserver(plant, MomentumObserverParams(gain=K, period=h))
    ctx = o.CreateDefaultContext()
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, REST_Q)
    g = -plant.CalcGravityGeneralizedForces(pc)
    tau_e = np.array([2.0, -1.0, 0.5, 3.0, -0.2, 0.1, 0.05])
    o.get_input_port_estimated_state().FixValue(ctx, np.r_[REST_Q, np.zeros(7)])
    o.get_input_port_actuation().FixValue(ctx, g - tau_e)
    for k in range(1, 40):
        ctx.SetDiscreteState(o.EvalUniquePeriodicDiscreteUpdate(ctx))
        expected = tau_e * (1 - (1 - K * h) ** (k - 1))
        np.testing.assert_allclose(o.get_output_port_external_torque().Eval(ctx), expected,
                                   atol=1e-9)


def test_autodiff_and_linearize(plant):
    o = MomentumObserver(plant)
    assert isinstance(o.ToAutoDiffXd(), MomentumObserver_[AutoDiffXd])
    ctx = o.CreateDefaultContext()
    o.get_input_port_estimated_state().FixValue(ctx, np.r_[REST_Q, np.zeros(7)])
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, REST_Q)
    # Equilibrium: at rest, holding gravity exactly, nothing external.
    o.get_input_port_actuation().FixValue(ctx, -plant.CalcGravityGeneralizedForces(pc))
    state = ctx.get_discrete_state_vector().CopyToVector()
    state[-1] = 1.0  # started (a fresh observer's first update only starts it)
    ctx.SetDiscreteState(state)
    lin = Linearize(o, ctx, input_port_index=o.get_input_port_actuation().get_index())
    # ∂s⁺/∂τ_m = h·I; ∂r⁺/∂r = 0 (r⁺ depends on s, not on r).
    np.testing.assert_allclose(lin.B()[:7], 0.001 * np.eye(7), atol=1e-12)


def test_gain_must_keep_the_discrete_observer_stable():
    with pytest.raises(ScenarioError, match="gain·period < 1"):
        MomentumObserverParams(gain=2000.0, period=0.001).check("f.yaml", "kernel.observer")


class ConstantWrench(LeafSystem):
    """A spatial force at the TCP from time t0 on (the plant's applied-force input)."""

    def __init__(self, plant, force, t0, duration=np.inf):
        super().__init__()
        self._body = plant.GetBodyByName("payload").index()
        self._force, self._t0, self._t1 = np.asarray(force, float), t0, t0 + duration
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc)

    def _calc(self, context, output):
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._body
        f.p_BoBq_B = np.zeros(3)
        on = self._t0 <= context.get_time() < self._t1
        f.F_Bq_W = SpatialForce(np.zeros(3), self._force if on else np.zeros(3))
        output.set_value([f])


def tau_ext_of(plant, q, force):
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                 plant.GetFrameByName("tcp"), np.zeros(3),
                                                 plant.world_frame(), plant.world_frame())
    return Jv.T @ force


@pytest.mark.slow
def test_known_wrench_estimated_within_5_percent_in_50_ms(plant):
    force = np.array([15.0, -10.0, 20.0])
    diagram, sim_plant, kernel, logs = kernel_rig(
        wrench=ConstantWrench(robot_plant(0.001), force, t0=0.2))
    ctx = rest_context(diagram, sim_plant)
    Simulator(diagram, ctx).AdvanceTo(0.2 + 0.05)
    log = logs["external"].FindLog(ctx)
    state = logs["state"].FindLog(ctx).data()
    t = log.sample_times()
    k = np.flatnonzero(t >= 0.25 - 1e-9)[0]
    truth = tau_ext_of(plant, state[:7, k], force)
    error = np.linalg.norm(log.data()[:, k] - truth) / np.linalg.norm(truth)
    assert error <= 0.05, (error, log.data()[:, k], truth)
    # Before the wrench: quiet.
    assert np.abs(log.data()[:, t < 0.2]).max() < 0.05


@pytest.mark.slow
def test_20N_impact_detected_within_10_ms(plant):
    diagram, sim_plant, kernel, logs = kernel_rig(
        wrench=ConstantWrench(robot_plant(0.001), [0.0, -20.0, 0.0], t0=0.1, duration=0.05))
    ctx = rest_context(diagram, sim_plant)
    Simulator(diagram, ctx).AdvanceTo(0.2)
    log = logs["collision"].FindLog(ctx)
    t, level = log.sample_times(), log.data()[0]
    assert not np.any(level[t < 0.1] > 0)
    detected = t[np.flatnonzero(level >= 1)[0]]
    assert detected - 0.1 <= 0.010, detected
