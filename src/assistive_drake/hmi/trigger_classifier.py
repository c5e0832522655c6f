"""The binary trigger: linear discriminant analysis on binned counts, debounced (paper §4)."""

# No `from __future__ import annotations`: TriggerParams is loaded from scenario YAML.
import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["TriggerClassifier", "TriggerParams", "TriggerModel", "fit_trigger",
           "trigger_features", "run_trigger", "trigger_events", "score_triggers"]


@dataclasses.dataclass(frozen=True)
class TriggerParams:
    """Features and debouncing of the trigger classifier."""
    window_s: float = 0.2
    """The LDA sees the mean rate of every channel over this trailing window."""
    threshold: float = 0.9
    """Posterior probability of "trigger intended" that counts as a vote."""
    debounce_s: float = 0.1
    """The posterior must stay at or above the threshold this long (consecutive bins)…"""
    refractory_s: float = 1.5
    """…then the trigger fires once, and cannot fire again for this long."""
    bin_s: float = 0.02

    def check(self, where: str = "TriggerParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}window_s", self.window_s, low=0.0, low_open=True)
        check_number(where, f"{p}threshold", self.threshold, low=0.0, high=1.0)
        check_number(where, f"{p}debounce_s", self.debounce_s, low=0.0)
        check_number(where, f"{p}refractory_s", self.refractory_s, low=0.0)
        check_number(where, f"{p}bin_s", self.bin_s, low=0.0, low_open=True)

    def bins(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.bin_s)))


@dataclasses.dataclass(frozen=True)
class TriggerModel:
    """A fitted two-class LDA: posterior = σ(coef·f + intercept) (σ the logistic function),
    f the windowed rates (Hz) — scikit-learn's ``predict_proba`` for two classes."""
    coef: np.ndarray
    intercept: float
    params: TriggerParams

    def __post_init__(self):
        coef = np.array(self.coef, dtype=float).reshape(-1)
        if coef.size < 1 or not np.all(np.isfinite(coef)) or not np.isfinite(self.intercept):
            raise ValueError("TriggerModel: coef and intercept must be finite numbers")
        self.params.check()
        coef.setflags(write=False)
        object.__setattr__(self, "coef", coef)
        object.__setattr__(self, "intercept", float(self.intercept))

    @property
    def n_units(self) -> int:
        return self.coef.size

    def posterior(self, features) -> np.ndarray:
        """p for one feature vector (N,) or for every row of (K, N) (row by row, so that the
        arithmetic is the system's, bit for bit)."""
        from scipy.special import expit
        f = np.asarray(features, dtype=float)
        with np.errstate(invalid="ignore", over="ignore"):
            if f.ndim == 1:
                return expit(f @ self.coef + self.intercept)
            return np.array([expit(row @ self.coef + self.intercept) for row in f])


_MAX_COUNT = 1e6


def _clean_counts(counts):
    """Counts as the classifier reads them: rounded, in [0, 1e6], non-finite → 0."""
    z = np.asarray(counts, dtype=float)
    return np.where(np.isfinite(z), np.clip(np.round(z), 0.0, _MAX_COUNT), 0.0)


def trigger_features(counts, params: TriggerParams) -> np.ndarray:
    """(K, N) mean rate (Hz) over the trailing window of every bin (zeros before bin 0).

    Counts are read as integers in [0, 1e6] (non-finite as 0), so these sums are exact and
    equal to the system's (any order of summation).
    """
    Z = _clean_counts(counts)
    w = params.bins(params.window_s)
    padded = np.vstack([np.zeros((w - 1, Z.shape[1])), Z])
    c = np.cumsum(padded, axis=0)
    sums = c[w - 1:] - np.vstack([np.zeros((1, Z.shape[1])), c[:-w]])
    return np.round(sums) / (w * params.bin_s)


def fit_trigger(counts, labels, params: TriggerParams | None = None, *, lag_bins: int = 0,
                exclude_bins: int = 0) -> TriggerModel:
    """Fits the LDA (scikit-learn, Ledoit–Wolf shrinkage) on the windowed rates.

    Args:
        counts: (M, N) spike counts; labels: (M,) 1 where a trigger was cued (grasp training).
        lag_bins: the labels are shifted this many bins later (the response lags the cue).
        exclude_bins: bins this close to a change of the (shifted) label are left out of the
            fit: around an onset nobody knows exactly when the intention started.
    """
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    params = params if params is not None else TriggerParams()
    params.check()
    Z = np.asarray(counts, dtype=float)
    y = (np.asarray(labels, dtype=float).reshape(-1) >= 0.5).astype(int)
    if Z.ndim != 2 or y.size != Z.shape[0]:
        raise ValueError(f"fit_trigger: need counts (M, N) and labels (M,); got {Z.shape}, "
                         f"{y.shape}")
    if lag_bins:
        y = np.concatenate([np.zeros(lag_bins, dtype=int), y[:-lag_bins]])
    keep = np.ones(y.size, dtype=bool)
    if exclude_bins:
        for edge in np.flatnonzero(np.diff(y)) + 1:
            keep[max(0, edge - exclude_bins):edge + exclude_bins] = False
    w = params.bins(params.window_s)
    keep[:w] = False
    F = trigger_features(Z, params)
    if len(set(y[keep])) != 2:
        raise ValueError("fit_trigger: the labels need both cued and uncued bins")
    lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto").fit(F[keep], y[keep])
    return TriggerModel(coef=lda.coef_[0], intercept=float(lda.intercept_[0]), params=params)


def _debounce(params: TriggerParams):
    return params.bins(params.debounce_s) if params.debounce_s > 0 else 1, \
        int(round(params.refractory_s / params.bin_s))


def trigger_step(posterior: float, above: int, refractory: int, debounce: int,
                 refractory_bins: int, threshold: float):
    """(fire, above, refractory) after one bin's posterior: the debounce and refractory."""
    above = above + 1 if posterior >= threshold else 0
    if refractory > 0:
        return False, above, refractory - 1
    if above >= debounce:
        return True, 0, refractory_bins
    return False, above, refractory


def run_trigger(model: TriggerModel, counts):
    """Offline run over recorded counts: (fired (K,) bool, posterior (K,)), the system's
    outputs one bin after each row of counts."""
    p = model.params
    post = model.posterior(trigger_features(counts, p))
    debounce, refractory_bins = _debounce(p)
    w = p.bins(p.window_s)
    fired = np.zeros(post.size, dtype=bool)
    above = refractory = 0
    for k, value in enumerate(post):
        fire, above, refractory = trigger_step(value if k >= w - 1 else 0.0, above,
                                               refractory, debounce, refractory_bins,
                                               p.threshold)
        fired[k] = fire
    return fired, post


def trigger_events(intended) -> list:
    """[(first, last) bin] of every run of intended-trigger bins."""
    x = (np.asarray(intended).reshape(-1) >= 0.5).astype(int)
    edges = np.diff(np.concatenate([[0], x, [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def score_triggers(intended, fired, bin_s: float = 0.02, late_s: float = 0.5) -> dict:
    """Sensitivity and false triggers per minute.

    An intended trigger (a run of ``intended``) is detected if the trigger fires between its
    first bin and ``late_s`` after its last; every other firing is a false trigger.
    """
    fired_bins = np.flatnonzero(np.asarray(fired).reshape(-1))
    late = int(round(late_s / bin_s))
    used = np.zeros(fired_bins.size, dtype=bool)
    events = trigger_events(intended)
    detected, latencies = 0, []
    for first, last in events:
        hit = np.flatnonzero((fired_bins >= first) & (fired_bins <= last + late) & ~used)
        if hit.size:
            detected += 1
            used[hit] = True
            latencies.append((fired_bins[hit[0]] - first) * bin_s)
    minutes = np.asarray(intended).size * bin_s / 60.0
    false = int(np.sum(~used))
    return {"events": len(events), "detected": detected,
            "sensitivity": detected / len(events) if events else float("nan"),
            "false_triggers": false, "false_per_min": false / minutes if minutes else 0.0,
            "minutes": minutes,
            "latency_median_s": float(np.median(latencies)) if latencies else float("nan")}


class TriggerClassifier(LeafSystem):
    """Classifies the binary trigger from spike counts (LDA), debounced, with a refractory.

    .. pydrake_system::

        name: TriggerClassifier
        input_ports:
        - spike_counts
        output_ports:
        - trigger
        - trigger_posterior

    Every bin: f = mean rate of each channel over the last ``window_s`` (a ring buffer of
    counts in the state), posterior p = σ(coef·f + intercept) of the two-class LDA fitted on
    the calibration's grasp training (Vogel et al. 2015 §4: "a binary trigger signal is
    classified from the neural features using a linear discriminant analysis classifier";
    DESIGN.md §5.3). The trigger fires when p ≥ ``threshold`` for ``debounce_s`` of
    consecutive bins and no firing happened in the last ``refractory_s``. ``trigger`` is 1.0
    for the one bin in which it fires (consumers act on its rising edge), else 0.0;
    ``trigger_posterior`` is p. Nothing fires before a full window has been seen. Counts are
    read rounded, clipped to [0, 10⁶], non-finite ones as 0.
    """

    def __init__(self, model: TriggerModel):
        super().__init__()
        if not isinstance(model, TriggerModel):
            raise ValueError("TriggerClassifier: model must be a TriggerModel (fit_trigger), "
                             f"got {type(model).__name__}")
        self._model = model
        p = model.params
        self._window = p.bins(p.window_s)
        self._debounce, self._refractory_bins = _debounce(p)
        n = model.n_units
        self._counts = self.DeclareVectorInputPort(name="spike_counts", size=n)
        self._trigger_state = self.DeclareDiscreteState(num_state_variables=1)
        self._posterior_state = self.DeclareDiscreteState(num_state_variables=1)
        self._buffer_state = self.DeclareDiscreteState(num_state_variables=self._window * n)
        # [bins seen, consecutive bins above threshold, refractory bins left]
        self._counter_state = self.DeclareDiscreteState(num_state_variables=3)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=p.bin_s, offset_sec=0.0,
                                                update=self._update)
        self._trigger = self.DeclareStateOutputPort(name="trigger",
                                                    state_index=self._trigger_state)
        self._posterior = self.DeclareStateOutputPort(name="trigger_posterior",
                                                      state_index=self._posterior_state)

    @property
    def model(self) -> TriggerModel:
        return self._model

    def get_input_port_spike_counts(self):
        return self._counts

    def get_output_port_trigger(self):
        return self._trigger

    def get_output_port_trigger_posterior(self):
        return self._posterior

    def _update(self, context, discrete_state):
        p = self._model.params
        n = self._model.n_units
        seen, above, refractory = (int(x) for x in
                                   context.get_discrete_state(self._counter_state).get_value())
        buffer = context.get_discrete_state(self._buffer_state).get_value().reshape(
            self._window, n).copy()
        buffer[seen % self._window] = _clean_counts(self._counts.Eval(context))
        features = buffer.sum(axis=0) / (self._window * p.bin_s)
        posterior = float(self._model.posterior(features))
        fire, above, refractory = trigger_step(
            posterior if seen >= self._window - 1 else 0.0, above, refractory,
            self._debounce, self._refractory_bins, p.threshold)
        discrete_state.get_mutable_vector(self._buffer_state).SetFromVector(buffer.reshape(-1))
        discrete_state.get_mutable_vector(self._counter_state).SetFromVector(
            [seen + 1, above, refractory])
        discrete_state.get_mutable_vector(self._trigger_state).SetAtIndex(0, float(fire))
        discrete_state.get_mutable_vector(self._posterior_state).SetAtIndex(0, posterior)
