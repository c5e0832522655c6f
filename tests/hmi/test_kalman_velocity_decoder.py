"""KalmanVelocityDecoder: one hand-computed step, full vs steady state, AutoDiff, Linearize."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize, LogVectorOutput

from assistive_drake.hmi import (CenterOutLayout, KalmanVelocityDecoder,
                                 KalmanVelocityDecoder_, NeuralPopulation, OpenLoopParams,
                                 OpenLoopSchedule, decode_counts, fit_kalman,
                                 steady_state_covariance)


def schedule_kinematics(dims, seed, blocks):
    s = OpenLoopSchedule(CenterOutLayout(dims=dims), OpenLoopParams(blocks=blocks, seed=seed))
    t = np.arange(0.0, s.duration, 0.02)
    rows = [s.at(x) for x in t]
    return np.array([r[3] for r in rows]), np.array([r[2] for r in rows])


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def model(request):
    """A decoder fitted on the default population encoding the open-loop kinematics, and
    held-out counts (no simulator: NeuralPopulation.encode gives the same counts)."""
    dims = request.param
    pop = NeuralPopulation()
    v, g = schedule_kinematics(dims, 0, 3)
    params = fit_kalman(v[:, :dims], pop.encode(v, g), step_bins=20)
    v_test, g_test = schedule_kinematics(dims, 1, 1)
    return params, pop.encode(v_test, g_test)


class Replay(LeafSystem):
    """Outputs row k of a table at t_k (zero-order hold)."""

    def __init__(self, rows):
        super().__init__()
        self.rows = rows
        self.DeclareVectorOutputPort(name="y", size=rows.shape[1], calc=self.calc)

    def calc(self, ctx, out):
        k = min(int(round(ctx.get_time() / 0.02)), len(self.rows) - 1)
        out.SetFromVector(self.rows[k])


def simulate(params, counts, steady):
    builder = DiagramBuilder()
    src = builder.AddSystem(Replay(counts))
    kf = builder.AddSystem(KalmanVelocityDecoder(params, steady_state=steady))
    builder.Connect(src.get_output_port(0), kf.get_input_port_spike_counts())
    log = LogVectorOutput(kf.get_output_port_velocity(), builder, 0.02)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.02 * (len(counts) - 1) + 1e-9)
    return log.FindLog(sim.get_context()).data().T


def test_ports(model):
    params, _ = model
    for steady in (False, True):
        kf = KalmanVelocityDecoder(params, steady_state=steady)
        assert kf.get_input_port_spike_counts().get_name() == "spike_counts"
        assert kf.get_input_port_spike_counts().size() == 96
        assert kf.get_output_port_velocity().get_name() == "velocity"
        assert kf.get_output_port_velocity().size() == params.dims
        ctx = kf.CreateDefaultContext()
        assert ctx.num_discrete_state_groups() == 1
        assert ctx.get_discrete_state(0).size() == params.dims * (1 if steady else 1 + params.dims)


def test_one_step_matches_the_covariance_form_by_hand(model):
    """The system (information form) against K = P⁻Hᵀ(HP⁻Hᵀ + Q)⁻¹ computed here."""
    p, counts = model
    d = p.dims
    kf = KalmanVelocityDecoder(p)
    ctx = kf.CreateDefaultContext()
    xi = np.linspace(-0.05, 0.05, d)
    P = np.diag(np.linspace(1e-4, 3e-4, d))
    ctx.SetDiscreteState(0, np.concatenate([xi, P.reshape(-1)]))
    z = counts[40]
    kf.get_input_port_spike_counts().FixValue(ctx, z)
    ctx.SetDiscreteState(kf.EvalUniquePeriodicDiscreteUpdate(ctx))
    Pp = p.A @ P @ p.A.T + p.W
    K = Pp @ p.H.T @ np.linalg.inv(p.H @ Pp @ p.H.T + p.Q)
    xi_new = p.A @ xi + K @ (z / p.bin_s - p.c - p.H @ p.A @ xi)
    P_new = (np.eye(d) - K @ p.H) @ Pp
    np.testing.assert_allclose(kf.get_output_port_velocity().Eval(ctx), xi_new, rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(ctx.get_discrete_state(0).get_value()[d:].reshape(d, d), P_new,
                               rtol=1e-9, atol=1e-15)


def test_steady_step_by_hand(model):
    p, counts = model
    kf = KalmanVelocityDecoder(p, steady_state=True)
    K = steady_state_covariance(p)[2]
    ctx = kf.CreateDefaultContext()
    xi = np.full(p.dims, 0.02)
    ctx.SetDiscreteState(0, xi)
    kf.get_input_port_spike_counts().FixValue(ctx, counts[7])
    ctx.SetDiscreteState(kf.EvalUniquePeriodicDiscreteUpdate(ctx))
    expected = (np.eye(p.dims) - K @ p.H) @ p.A @ xi + K @ (counts[7] / p.bin_s - p.c)
    np.testing.assert_allclose(kf.get_output_port_velocity().Eval(ctx), expected, rtol=1e-12)


def test_simulation_equals_the_offline_decoder(model):
    p, counts = model
    for steady in (False, True):
        sim = simulate(p, counts[:300], steady)
        off = decode_counts(p, counts[:300], steady_state=steady)
        np.testing.assert_allclose(sim[1:], off[:-1], rtol=1e-12, atol=1e-15)


def test_steady_state_agrees_with_the_full_filter_within_1_percent_after_2_s(model):
    """Difference after 2 s (100 bins) at most 1 % of the decoded velocity's RMS."""
    p, counts = model
    full, steady = simulate(p, counts, False), simulate(p, counts, True)
    rms = np.sqrt(np.mean(np.sum(full ** 2, axis=1)))
    diff = np.linalg.norm(full - steady, axis=1)
    assert diff[101:].max() < 0.01 * rms, (diff[101:].max() / rms)
    assert diff[:20].max() > diff[101:].max()  # there was a transient to decay


def test_autodiff_and_linearize_steady_state(model):
    p, counts = model
    kf = KalmanVelocityDecoder(p, steady_state=True)
    assert isinstance(kf.ToAutoDiffXd(), KalmanVelocityDecoder_[AutoDiffXd])
    ctx = kf.CreateDefaultContext()
    # The equilibrium: ξ = 0 with the counts at their baseline (z = c).
    kf.get_input_port_spike_counts().FixValue(ctx, p.c * p.bin_s)
    lin = Linearize(kf, ctx)
    K = steady_state_covariance(p)[2]
    np.testing.assert_allclose(lin.A(), (np.eye(p.dims) - K @ p.H) @ p.A, atol=1e-12)
    np.testing.assert_allclose(lin.B(), K / p.bin_s, atol=1e-12)
    np.testing.assert_allclose(lin.C(), np.eye(p.dims))
    np.testing.assert_allclose(lin.D(), 0.0)
    assert lin.time_period() == pytest.approx(p.bin_s)


def test_linearize_full_filter(model):
    """At a non-equilibrium P (first-order Taylor): ∂ξ⁺/∂z = K_k / bin_s and
    ∂ξ⁺/∂ξ = (I − K_k H)A. At the equilibrium (P = P∞, z = c): Linearize gives K∞ and the
    state matrix is stable (the Riccati map contracts, the filter is (I − K∞H)A)."""
    p, counts = model
    d = p.dims
    kf = KalmanVelocityDecoder(p)
    ctx = kf.CreateDefaultContext()
    P = 2e-4 * np.eye(d)
    ctx.SetDiscreteState(0, np.concatenate([np.zeros(d), P.reshape(-1)]))
    kf.get_input_port_spike_counts().FixValue(ctx, counts[3])
    lin = FirstOrderTaylorApproximation(kf, ctx)
    Pp = p.A @ P @ p.A.T + p.W
    K = Pp @ p.H.T @ np.linalg.inv(p.H @ Pp @ p.H.T + p.Q)
    np.testing.assert_allclose(lin.B()[:d], K / p.bin_s, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(lin.A()[:d, :d], (np.eye(d) - K @ p.H) @ p.A, rtol=1e-8,
                               atol=1e-12)
    np.testing.assert_allclose(lin.B()[d:], 0.0, atol=1e-12)  # P does not see the counts
    P_post, K_inf = steady_state_covariance(p)[1:]
    ctx.SetDiscreteState(0, np.concatenate([np.zeros(d), P_post.reshape(-1)]))
    kf.get_input_port_spike_counts().FixValue(ctx, p.c * p.bin_s)
    lin = Linearize(kf, ctx, equilibrium_check_tolerance=1e-9)
    np.testing.assert_allclose(lin.B()[:d], K_inf / p.bin_s, rtol=1e-6, atol=1e-12)
    assert np.max(np.abs(np.linalg.eigvals(lin.A()))) < 1.0


def test_bad_arguments(model):
    p, _ = model
    with pytest.raises(ValueError, match="KalmanDecoderParams"):
        KalmanVelocityDecoder({"A": 1})
    with pytest.raises(ValueError, match="P0"):
        KalmanVelocityDecoder(p, P0=np.ones(7))
