"""A population of cosine-tuned motor-cortex units: intention → binned spike counts."""

# No `from __future__ import annotations`: NeuralPopulationParams is loaded from scenario YAML.
import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["NeuralPopulation", "NeuralPopulationParams", "PopulationTuning",
           "sample_tuning", "population_rng"]

#: Stream identifiers of the seeded generators (``default_rng([seed, stream, ...])``).
_TUNING_STREAM = 1
_BIN_STREAM = 2


@dataclasses.dataclass(frozen=True)
class NeuralPopulationParams:
    """The recorded population of the simulated participant (DESIGN.md §5.3).

    Defaults: 96 channels of a Utah array, 15 well-tuned single units (the DLR study found 8–15,
    mean rates 1–30 Hz) with a strong modulation (40 Hz mean depth), the rest noisy channels
    with weak tuning. This is a *good* participant: with the 20 ms bins and the Kalman decoder
    it decodes held-out center-out movements at a correlation ≈ 0.92 per axis in 2-D and
    ≈ 0.91, 0.90, 0.85 (x, y, z) in 3-D; 12 units of 15 Hz depth give ≈ 0.84, 0.81 in 2-D
    (``benchmarks/bench_decoder.py``: correlation vs. units).
    """
    n_channels: int = 96
    """Channels recorded (the decoder sees all of them)."""
    n_tuned: int = 15
    """Well-tuned units among them (the first ``n_tuned`` channels)."""
    baseline_hz: list[float] = dataclasses.field(default_factory=lambda: [1.0, 30.0])
    """Range of the baseline rates b_i (uniform), Hz."""
    modulation_hz: float = 40.0
    """Mean modulation depth m_i of a tuned unit at the full intended speed, Hz (each unit's
    depth is uniform in 0.5–1.5 × this): the signal-to-noise knob."""
    untuned_modulation_hz: float = 1.0
    """Largest depth of the noisy channels (uniform in 0–this), Hz."""
    grasp_modulation_hz: float = 15.0
    """Mean |g_i| of a tuned unit for an intended grasp/trigger (sign random), Hz."""
    velocity_scale_mps: float = 0.12
    """Intended speed that gives the full modulation depth (the participant's usual speed)."""
    noise_hz: float = 2.0
    """Extra Gaussian rate noise per unit and bin (std), Hz, on top of Poisson spiking."""
    drift_hz_per_sqrt_min: float = 0.5
    """Random walk of every unit's baseline and tuning vector (std per √minute), Hz."""
    bin_s: float = 0.02
    """Bin width (the decoder's period), s."""
    seed: int = 0
    """Seeds the tuning: the same seed, the same neurons (the same participant)."""
    session: int = 0
    """Seeds the spikes and the drift of one recording session, with ``seed``: bin k draws
    from ``numpy.random.default_rng([seed, 2, session, k])`` (a new session, new noise)."""

    def check(self, where: str = "NeuralPopulationParams", key: str = "") -> None:
        """One-line :class:`~assistive_drake.ScenarioError` (a ``ValueError``) for a bad value."""
        p = f"{key}." if key else ""
        check_number(where, f"{p}n_channels", self.n_channels, low=1)
        check_number(where, f"{p}n_tuned", self.n_tuned, low=0, high=self.n_channels)
        if len(self.baseline_hz) != 2:
            raise ValueError(f"{where}: {p}baseline_hz: expected [low, high], "
                             f"got {self.baseline_hz!r}")
        check_number(where, f"{p}baseline_hz[0]", self.baseline_hz[0], low=0.0)
        check_number(where, f"{p}baseline_hz[1]", self.baseline_hz[1], low=self.baseline_hz[0])
        for name in ("modulation_hz", "untuned_modulation_hz", "grasp_modulation_hz",
                     "noise_hz", "drift_hz_per_sqrt_min"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0)
        check_number(where, f"{p}velocity_scale_mps", self.velocity_scale_mps, low=0.0,
                     low_open=True)
        check_number(where, f"{p}bin_s", self.bin_s, low=0.0, low_open=True)
        if int(self.n_channels) != self.n_channels or int(self.n_tuned) != self.n_tuned:
            raise ValueError(f"{where}: {p}n_channels and n_tuned must be integers")
        for name in ("seed", "session"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{where}: {p}{name}: expected an integer >= 0, got {value!r}")


@dataclasses.dataclass(frozen=True)
class PopulationTuning:
    """The sampled tuning of every channel: rate = b + M u + g·trigger (Hz), u = v / v_ref."""
    baseline_hz: np.ndarray
    """b, (N,)."""
    tuning_hz: np.ndarray
    """M = m_i d_iᵀ stacked, (N, 3): preferred direction times depth."""
    grasp_hz: np.ndarray
    """g, (N,)."""
    tuned: np.ndarray
    """Boolean mask of the well-tuned units, (N,)."""


def population_rng(seed: int, *stream: int) -> np.random.Generator:
    """The seeded generator of one stream (tuning, or one bin's spikes)."""
    return np.random.default_rng([int(seed), *map(int, stream)])


def sample_tuning(params: NeuralPopulationParams) -> PopulationTuning:
    """Draws the tuning of the population from ``params.seed`` (the same seed, the same units).

    Baselines uniform in ``baseline_hz``; preferred directions uniform on the sphere (a unit
    tuned mostly to z helps little in a 2-D task: that is how 3-D decoding is harder with the
    same cortex); depths of tuned units uniform in 0.5–1.5 × ``modulation_hz``, of noisy ones in
    0–``untuned_modulation_hz``; grasp gains of tuned units ±(0.5–1.5) × ``grasp_modulation_hz``.
    """
    params.check()
    rng = population_rng(params.seed, _TUNING_STREAM)
    n, k = int(params.n_channels), int(params.n_tuned)
    low, high = params.baseline_hz
    baseline = rng.uniform(low, high, n)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    depth = np.empty(n)
    depth[:k] = params.modulation_hz * rng.uniform(0.5, 1.5, k)
    depth[k:] = params.untuned_modulation_hz * rng.uniform(0.0, 1.0, n - k)
    grasp = np.zeros(n)
    grasp[:k] = (params.grasp_modulation_hz * rng.uniform(0.5, 1.5, k)
                 * rng.choice([-1.0, 1.0], k))
    tuned = np.zeros(n, dtype=bool)
    tuned[:k] = True
    return PopulationTuning(baseline, depth[:, None] * d, grasp, tuned)


class NeuralPopulation(LeafSystem):
    """Binned spike counts of cosine-tuned units encoding an intended velocity and trigger.

    .. pydrake_system::

        name: NeuralPopulation
        input_ports:
        - velocity_intended
        - trigger_intended
        output_ports:
        - spike_counts

    Every bin k (period ``bin_s``, default 20 ms), for each channel i (DESIGN.md §5.3, after
    Georgopoulos et al. 1982 / Moran & Schwartz 1999, the model the DLR paper's decoder assumes,
    §4 of Vogel et al. 2015)::

        λ_i = b_i + δb_i + (m_i d_i + δm_i)·v/v_ref + g_i·trigger + σ_noise ε_i     [Hz]
        n_i ~ Poisson(max(λ_i, 0) · bin_s)
        δb_i, δm_i ← random walks (drift), std drift·√(bin_s/60 s) per bin

    with v the intended TCP velocity (3, m/s) and trigger ∈ {0, 1} the intended grasp. The
    counts of bin k are drawn from ``default_rng([seed, 2, session, k])``, so a run is
    reproducible bit
    for bit whatever the simulator does in between, and :meth:`encode` (a whole recorded
    intention at once, for fast offline studies) gives exactly the counts of a simulation.
    The counts are state (output = the last bin), so they lag the intention they encode by one
    bin (20 ms), a physiological latency.

    Not a control law (it is random), so it is a ``float``-only system.
    """

    def __init__(self, params: NeuralPopulationParams | None = None):
        super().__init__()
        self._params = params = params if params is not None else NeuralPopulationParams()
        params.check()
        self._tuning = sample_tuning(params)
        n = int(params.n_channels)
        self._n = n
        self._velocity = self.DeclareVectorInputPort(name="velocity_intended", size=3)
        self._trigger = self.DeclareVectorInputPort(name="trigger_intended", size=1)
        self._counts_state = self.DeclareDiscreteState(num_state_variables=n)
        # Drift offsets: δb (N) then δm (N×3, row-major); then the bin counter.
        self._drift_state = self.DeclareDiscreteState(num_state_variables=4 * n)
        self._bin_state = self.DeclareDiscreteState(num_state_variables=1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.bin_s, offset_sec=0.0, update=self._update)
        self._counts = self.DeclareStateOutputPort(
            name="spike_counts", state_index=self._counts_state)

    @property
    def params(self) -> NeuralPopulationParams:
        return self._params

    @property
    def tuning(self) -> PopulationTuning:
        return self._tuning

    def get_input_port_velocity_intended(self):
        return self._velocity

    def get_input_port_trigger_intended(self):
        return self._trigger

    def get_output_port_spike_counts(self):
        return self._counts

    def rates(self, velocity, trigger, drift=None) -> np.ndarray:
        """λ before noise, Hz, for one intention (velocity (3,), trigger scalar)."""
        t = self._tuning
        u = np.asarray(velocity, dtype=float) / self._params.velocity_scale_mps
        b, m = t.baseline_hz, t.tuning_hz
        if drift is not None:
            b = b + drift[:self._n]
            m = m + drift[self._n:].reshape(self._n, 3)
        return b + m @ u + t.grasp_hz * float(trigger)

    def _step(self, k: int, velocity, trigger, drift):
        """One bin: (counts, new drift). The single place the bin's randomness is drawn."""
        p = self._params
        rng = population_rng(p.seed, _BIN_STREAM, p.session, k)
        lam = self.rates(velocity, trigger, drift)
        lam = lam + p.noise_hz * rng.standard_normal(self._n)
        counts = rng.poisson(np.maximum(lam, 0.0) * p.bin_s).astype(float)
        step = p.drift_hz_per_sqrt_min * np.sqrt(p.bin_s / 60.0)
        new_drift = drift + step * rng.standard_normal(4 * self._n)
        return counts, new_drift

    def _update(self, context, discrete_state):
        k = int(context.get_discrete_state(self._bin_state).GetAtIndex(0))
        drift = context.get_discrete_state(self._drift_state).get_value()
        counts, new_drift = self._step(k, self._velocity.Eval(context),
                                       self._trigger.Eval(context)[0], drift)
        discrete_state.get_mutable_vector(self._counts_state).SetFromVector(counts)
        discrete_state.get_mutable_vector(self._drift_state).SetFromVector(new_drift)
        discrete_state.get_mutable_vector(self._bin_state).SetAtIndex(0, k + 1)

    def encode(self, velocity, trigger) -> np.ndarray:
        """Counts for a whole intention from bin 0, without a simulator (bit-identical).

        Args:
            velocity: (K, 3) intended velocity of bins 0 … K−1; trigger: (K,).
        Returns:
            (K, N) counts: row j encodes row j of the intention (in a simulation, the output
            at bin j + 1).
        """
        velocity = np.asarray(velocity, dtype=float).reshape(-1, 3)
        trigger = np.asarray(trigger, dtype=float).reshape(-1)
        if trigger.size != velocity.shape[0]:
            raise ValueError("NeuralPopulation.encode: velocity and trigger need the same "
                             "number of bins")
        drift = np.zeros(4 * self._n)
        out = np.empty((velocity.shape[0], self._n))
        for j in range(velocity.shape[0]):
            out[j], drift = self._step(j, velocity[j], trigger[j], drift)
        return out
