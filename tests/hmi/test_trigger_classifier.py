"""TriggerClassifier: LDA posterior = scikit-learn's, debounce and refractory by hand."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from assistive_drake.hmi import (TriggerClassifier, TriggerModel, TriggerParams, fit_trigger,
                                 run_trigger, score_triggers)
from assistive_drake.hmi.trigger_classifier import trigger_events, trigger_features


def toy_counts(seed=0, K=6000, N=10):
    """Poisson counts; channels 0–2 fire more while a trigger is intended (1 s every 5 s)."""
    rng = np.random.default_rng(seed)
    intended = (np.arange(K) % 250) >= 200
    rates = np.full((K, N), 10.0)
    rates[intended, :3] += 25.0
    return rng.poisson(rates * 0.02).astype(float), intended.astype(float)


class Replay(LeafSystem):
    def __init__(self, rows):
        super().__init__()
        self.rows = rows
        self.DeclareVectorOutputPort(name="y", size=rows.shape[1], calc=self.calc)

    def calc(self, ctx, out):
        out.SetFromVector(self.rows[min(int(round(ctx.get_time() / 0.02)), len(self.rows) - 1)])


def test_ports():
    model = TriggerModel(coef=np.ones(5), intercept=0.0, params=TriggerParams())
    tc = TriggerClassifier(model)
    assert tc.get_input_port_spike_counts().get_name() == "spike_counts"
    assert tc.get_input_port_spike_counts().size() == 5
    for name in ("trigger", "trigger_posterior"):
        port = getattr(tc, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == 1


def test_posterior_is_sklearns_lda():
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
    counts, intended = toy_counts()
    params = TriggerParams()
    model = fit_trigger(counts, intended, params)
    F = trigger_features(counts, params)
    keep = np.ones(len(F), dtype=bool)
    keep[:params.bins(params.window_s)] = False
    lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto").fit(F[keep],
                                                                          intended[keep])
    np.testing.assert_allclose(model.posterior(F), lda.predict_proba(F)[:, 1], rtol=1e-10,
                               atol=1e-12)


def test_features_are_the_trailing_window_mean_rate():
    counts = np.arange(12, dtype=float).reshape(6, 2)
    p = TriggerParams(window_s=0.06)  # 3 bins
    F = trigger_features(counts, p)
    np.testing.assert_allclose(F[0], counts[0] / 0.06)
    np.testing.assert_allclose(F[4], counts[2:5].sum(axis=0) / 0.06)


def test_debounce_and_refractory_by_hand():
    """A one-channel model, window 1 bin: 20 counts → rate 1000 Hz → p = σ(10) ≈ 1, 0 counts
    → p = σ(−10) ≈ 0. Debounce 3 bins, refractory 5 bins.

    high on bins 1–10 and 12–14: bins above threshold count 1, 2, 3 → fires at bin 3; the
    count restarts and keeps running through the refractory (bins 4–8: 1…5), so it fires
    at bin 9, the first bin after the refractory; then bin 11 is low, the count restarts,
    and bins 12–14 are still in the refractory of bin 9 (bins 10–14): no third firing."""
    params = TriggerParams(window_s=0.02, threshold=0.9, debounce_s=0.06, refractory_s=0.1)
    model = TriggerModel(coef=[0.02], intercept=-10.0, params=params)
    high, low = 20.0, 0.0
    counts = np.array([low] + [high] * 10 + [low] + [high] * 3)[:, None]
    fired, post = run_trigger(model, counts)
    assert post[1] > 0.9 and post[0] < 0.1
    np.testing.assert_array_equal(np.flatnonzero(fired), [3, 9])


def test_system_equals_offline_run():
    counts, intended = toy_counts(K=1500)
    model = fit_trigger(counts, intended)
    builder = DiagramBuilder()
    src = builder.AddSystem(Replay(counts))
    tc = builder.AddSystem(TriggerClassifier(model))
    builder.Connect(src.get_output_port(0), tc.get_input_port_spike_counts())
    logs = [LogVectorOutput(tc.get_output_port_trigger(), builder, 0.02),
            LogVectorOutput(tc.get_output_port_trigger_posterior(), builder, 0.02)]
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.02 * (len(counts) - 1) + 1e-9)
    trig, post = (log.FindLog(sim.get_context()).data()[0] for log in logs)
    fired, post_off = run_trigger(model, counts)
    np.testing.assert_array_equal(post[1:], post_off[:-1])
    np.testing.assert_array_equal(trig[1:], fired[:-1].astype(float))
    score = score_triggers(intended, fired)
    assert score["sensitivity"] == 1.0 and score["false_triggers"] == 0


def test_score_triggers():
    intended = np.zeros(3000)
    intended[100:150] = intended[1000:1050] = intended[2000:2050] = 1
    fired = np.zeros(3000, dtype=bool)
    fired[[110, 1070, 2500]] = True  # hit, hit 0.4 s late (allowed: 0.5 s), false
    s = score_triggers(intended, fired)
    assert (s["events"], s["detected"], s["false_triggers"]) == (3, 2, 1)
    assert s["false_per_min"] == pytest.approx(1.0)
    assert trigger_events(intended)[1] == (1000, 1049)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=5, max_size=5))
def test_hostile_counts_never_raise(row):
    model = TriggerModel(coef=np.ones(5), intercept=-1.0, params=TriggerParams())
    tc = TriggerClassifier(model)
    ctx = tc.CreateDefaultContext()
    tc.get_input_port_spike_counts().FixValue(ctx, row)
    for _ in range(3):
        ctx.SetDiscreteState(tc.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert tc.get_output_port_trigger().Eval(ctx)[0] in (0.0, 1.0)


def test_bad_inputs():
    with pytest.raises(ValueError, match="both cued and uncued"):
        fit_trigger(np.ones((100, 3)), np.zeros(100))
    with pytest.raises(ValueError, match="threshold"):
        TriggerModel(coef=[1.0], intercept=0.0, params=TriggerParams(threshold=2.0))
    with pytest.raises(ValueError, match="TriggerModel"):
        TriggerClassifier(np.ones(3))
