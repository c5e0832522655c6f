"""NeuralPopulation: cosine tuning, Poisson counts from the seeded per-bin generator."""

import dataclasses
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from assistive_drake.hmi import NeuralPopulation, NeuralPopulationParams
from assistive_drake.hmi.neural_population import population_rng, sample_tuning


def test_ports():
    pop = NeuralPopulation(NeuralPopulationParams(n_channels=10, n_tuned=4))
    assert pop.get_input_port_velocity_intended().get_name() == "velocity_intended"
    assert pop.get_input_port_velocity_intended().size() == 3
    assert pop.get_input_port_trigger_intended().get_name() == "trigger_intended"
    assert pop.get_input_port_trigger_intended().size() == 1
    assert pop.get_output_port_spike_counts().get_name() == "spike_counts"
    assert pop.get_output_port_spike_counts().size() == 10


def test_tuning_follows_the_params():
    p = NeuralPopulationParams(n_channels=96, n_tuned=15, modulation_hz=20.0,
                               untuned_modulation_hz=1.0, grasp_modulation_hz=10.0)
    t = sample_tuning(p)
    depth = np.linalg.norm(t.tuning_hz, axis=1)
    assert t.tuned.sum() == 15 and t.tuned[:15].all()
    assert np.all((depth[:15] >= 10.0) & (depth[:15] <= 30.0))
    assert np.all(depth[15:] <= 1.0)
    assert np.all((t.baseline_hz >= 1.0) & (t.baseline_hz <= 30.0))
    assert np.all(np.abs(t.grasp_hz[:15]) >= 5.0) and np.all(t.grasp_hz[15:] == 0.0)
    # Same seed, same neurons; another seed, other neurons.
    np.testing.assert_array_equal(sample_tuning(p).tuning_hz, t.tuning_hz)
    p = dataclasses.replace(p, seed=1)
    assert not np.allclose(sample_tuning(p).tuning_hz, t.tuning_hz)


def test_counts_are_the_hand_computed_poisson_draws():
    """One update = λ from the cosine model, then the draws of default_rng([seed, 2, k])."""
    p = NeuralPopulationParams(n_channels=8, n_tuned=3, noise_hz=2.0, drift_hz_per_sqrt_min=0.0,
                               seed=7)
    pop = NeuralPopulation(p)
    ctx = pop.CreateDefaultContext()
    v, trig = np.array([0.06, -0.03, 0.02]), 1.0
    pop.get_input_port_velocity_intended().FixValue(ctx, v)
    pop.get_input_port_trigger_intended().FixValue(ctx, [trig])
    t = pop.tuning
    lam = t.baseline_hz + t.tuning_hz @ (v / p.velocity_scale_mps) + t.grasp_hz * trig
    for k in range(3):
        rng = population_rng(7, 2, 0, k)
        lam_k = lam + p.noise_hz * rng.standard_normal(8)
        expected = rng.poisson(np.maximum(lam_k, 0.0) * p.bin_s)
        ctx.SetDiscreteState(pop.EvalUniquePeriodicDiscreteUpdate(ctx))
        np.testing.assert_array_equal(pop.get_output_port_spike_counts().Eval(ctx), expected)


def test_mean_counts_match_the_rates():
    p = NeuralPopulationParams(n_channels=20, n_tuned=5, noise_hz=0.0,
                               drift_hz_per_sqrt_min=0.0)
    pop = NeuralPopulation(p)
    v = np.tile([0.1, 0.0, 0.0], (8000, 1))
    counts = pop.encode(v, np.zeros(8000))
    lam = np.maximum(pop.rates([0.1, 0, 0], 0.0), 0.0) * p.bin_s
    # Poisson: the standard error of the mean of 8000 bins is sqrt(λ/8000); 5 of them.
    np.testing.assert_array_less(np.abs(counts.mean(axis=0) - lam), 5 * np.sqrt(lam / 8e3) + 1e-9)


def test_simulation_is_bit_identical_to_encode_and_reproducible():
    p = NeuralPopulationParams(n_channels=12, n_tuned=4, seed=3)
    builder = DiagramBuilder()
    pop = builder.AddSystem(NeuralPopulation(p))
    v = builder.AddSystem(ConstantVectorSource([0.05, 0.02, -0.01]))
    g = builder.AddSystem(ConstantVectorSource([1.0]))
    builder.Connect(v.get_output_port(), pop.get_input_port_velocity_intended())
    builder.Connect(g.get_output_port(), pop.get_input_port_trigger_intended())
    log = LogVectorOutput(pop.get_output_port_spike_counts(), builder, publish_period=p.bin_s)
    diagram = builder.Build()
    runs = []
    for _ in range(2):
        sim = Simulator(diagram)
        sim.AdvanceTo(2.0)
        runs.append(log.FindLog(sim.get_context()).data().T.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    K = runs[0].shape[0] - 1
    offline = NeuralPopulation(p).encode(np.tile([0.05, 0.02, -0.01], (K, 1)), np.ones(K))
    np.testing.assert_array_equal(runs[0][1:], offline)  # the output lags by one bin
    # Another session of the same participant: the same neurons, other spikes.
    other = NeuralPopulation(NeuralPopulationParams(n_channels=12, n_tuned=4, seed=3, session=1))
    np.testing.assert_array_equal(other.tuning.tuning_hz, NeuralPopulation(p).tuning.tuning_hz)
    assert not np.array_equal(
        other.encode(np.tile([0.05, 0.02, -0.01], (K, 1)), np.ones(K)), offline)


def test_drift_moves_the_tuning():
    p = NeuralPopulationParams(n_channels=30, n_tuned=5, noise_hz=0.0,
                               drift_hz_per_sqrt_min=6.0)
    pop = NeuralPopulation(p)
    ctx = pop.CreateDefaultContext()
    pop.get_input_port_velocity_intended().FixValue(ctx, np.zeros(3))
    pop.get_input_port_trigger_intended().FixValue(ctx, [0.0])
    sim = Simulator(pop, ctx)
    sim.AdvanceTo(60.0)
    drift = ctx.get_discrete_state(1).get_value()
    # A random walk of 6 Hz/√min after one minute: std ≈ 6 Hz over 120 offsets.
    assert 4.5 < np.std(drift) < 7.5


@pytest.mark.parametrize("field,value,fragment", [
    ("n_tuned", 97, "n_tuned"), ("modulation_hz", -1.0, "modulation_hz"),
    ("bin_s", 0.0, "bin_s"), ("baseline_hz", [5.0], "baseline_hz"),
    ("velocity_scale_mps", float("nan"), "velocity_scale_mps"), ("seed", -1, "seed"),
    ("session", 1.5, "session"),
])
def test_bad_params_are_one_line_errors(field, value, fragment):
    p = dataclasses.replace(NeuralPopulationParams(), **{field: value})
    with pytest.raises(ValueError, match=fragment) as info:
        NeuralPopulation(p)
    assert "\n" not in str(info.value)
