"""The decoder calibration's data and fits (Vogel et al. 2015 §5.1, §5.2): what a session
logs, and how the Kalman decoder (D15, D16) and the LDA trigger are fitted on it.

The sessions themselves — the task, the participant and the decoder composed in a diagram
and simulated — and the whole procedure are
:mod:`assistive_drake.experiments.calibration`. Here: :class:`CalibrationParams` (the
procedure), :class:`SessionLog` (a session's signals), :func:`fit_decoder_and_trigger` on
sessions, :func:`refit_labels` (Gilja et al. 2012's ReFIT labels of a closed-loop run: the
decoded velocity turned toward the target, what the participant is assumed to have meant),
:func:`axis_correlations` (the score) and :func:`encode_session` (another population's
counts of an open-loop session, without simulating it again).
"""

# No `from __future__ import annotations`: CalibrationParams is loaded from scenario YAML.
import dataclasses

import numpy as np

from ..validation import check_number
from .center_out_closed_loop import ClosedLoopParams
from .center_out_open_loop import PHASE_BACK, PHASE_OUT, CenterOutLayout, OpenLoopParams
from .kalman_model import KalmanDecoderParams, fit_kalman
from .neural_population import NeuralPopulation, NeuralPopulationParams
from .simulated_participant import SimulatedParticipantParams
from .trigger_classifier import TriggerModel, TriggerParams, fit_trigger

__all__ = ["CalibrationParams", "CalibrationResult", "SessionLog", "axis_correlations",
           "encode_session", "fit_decoder", "fit_decoder_and_trigger", "refit_labels",
           "session_number"]



@dataclasses.dataclass(frozen=True)
class CalibrationParams:
    """The calibration procedure (defaults: the paper's session, a few minutes per phase)."""
    dims: int = 2
    """2 (four targets in a plane) or 3 (and one above the center)."""
    layout: CenterOutLayout = dataclasses.field(default_factory=CenterOutLayout)
    """Where the targets are; its ``dims`` is overridden by ``dims``."""
    open_loop: OpenLoopParams = dataclasses.field(default_factory=OpenLoopParams)
    closed_loop: ClosedLoopParams = dataclasses.field(default_factory=ClosedLoopParams)
    """One closed-loop run (its ``alpha`` is set by the procedure)."""
    closed_loop_runs: int = 4
    """Closed-loop runs, each followed by a refit (0: open loop only)."""
    label_lag_s: float = 0.24
    """Neural activity is paired with the kinematics this much earlier (the participant sees
    the cursor 0.2 s late and reacts): ``fit_kalman(lag_bins=...)``."""
    fit_step_s: float = 0.4
    """Time scale of the fit of A and W (``fit_kalman(step_bins=...)``; 0.02 = D15 as written,
    which gives a sluggish filter on smooth kinematics)."""
    trigger: TriggerParams = dataclasses.field(default_factory=TriggerParams)
    trigger_lag_s: float = 0.3
    """The grasp cue's labels are shifted this much later for the LDA."""
    trigger_exclude_s: float = 0.2
    """Bins this close to a change of the shifted label are left out of the LDA fit."""
    steady_state: bool = False
    """Run the closed loop with the steady-state decoder (the result is the same model)."""

    def check(self, where: str = "CalibrationParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        if self.dims not in (2, 3):
            raise ValueError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")
        self.layout.check(where, f"{p}layout")
        self.open_loop.check(where, f"{p}open_loop")
        self.closed_loop.check(where, f"{p}closed_loop")
        check_number(where, f"{p}closed_loop_runs", self.closed_loop_runs, low=0)
        for name in ("label_lag_s", "trigger_lag_s", "trigger_exclude_s"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0, high=5.0)
        check_number(where, f"{p}fit_step_s", self.fit_step_s, low=0.0, low_open=True)
        self.trigger.check(where, f"{p}trigger")


@dataclasses.dataclass
class SessionLog:
    """Every logged signal of a session, one row per bin (row j: the states after j updates)."""
    t: np.ndarray
    signals: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    @property
    def bins(self) -> int:
        return self.t.size

    @property
    def minutes(self) -> float:
        return float(self.t[-1] - self.t[0]) / 60.0 if self.t.size > 1 else 0.0


def session_number(seed: int, index: int) -> int:
    """Recording-session number (the spikes' seed) of session ``index`` of a procedure run
    with ``seed``: the calibration uses 0 (open loop), 1… (closed-loop runs), its held-out
    evaluation 999."""
    return 1000 * int(seed) + int(index)


def axis_correlations(decoded, intended) -> np.ndarray:
    """Pearson correlation per axis of decoded vs intended velocity (same bins)."""
    d = np.asarray(decoded, dtype=float)
    v = np.asarray(intended, dtype=float)[:, :d.shape[1]]
    return np.array([np.corrcoef(d[:, i], v[:, i])[0, 1] for i in range(d.shape[1])])


def refit_labels(log: SessionLog, dims: int, radius_m: float) -> np.ndarray:
    """Training velocities of a closed-loop run: while moving and outside the target, the
    decoded velocity turned toward the target (its speed kept); zero otherwise."""
    r = (log["p_WG"] - log["p_WT"])[:, :dims]
    dist = np.linalg.norm(r, axis=1)
    speed = np.linalg.norm(log["velocity_decoded"], axis=1)
    moving = np.isin(log["phase"][:, 0], (PHASE_OUT, PHASE_BACK)) & (dist > radius_m)
    labels = np.zeros((log.bins, dims))
    labels[moving] = r[moving] / dist[moving, None] * speed[moving, None]
    return labels


@dataclasses.dataclass
class CalibrationResult:
    """What the calibration procedure gives
    (:func:`assistive_drake.experiments.calibration.calibrate`): the fitted decoder and
    trigger, and every session it ran."""
    decoder: KalmanDecoderParams
    trigger: TriggerModel
    params: CalibrationParams
    participant: SimulatedParticipantParams
    open_loop: SessionLog
    closed_loop: list
    """SessionLog of every closed-loop run."""
    history: list
    """Per closed-loop run: α range, acquisitions, correlation of decoded vs intended."""
    wall_time_s: float = 0.0


def fit_decoder(params: CalibrationParams, sessions, bin_s: float) -> KalmanDecoderParams:
    """The Kalman decoder fitted on [(velocity labels, counts, cue)] concatenated."""
    d = params.dims
    X = np.vstack([s[0][:, :d] for s in sessions])
    Z = np.vstack([s[1] for s in sessions])
    seg = np.concatenate([np.full(s[1].shape[0], i) for i, s in enumerate(sessions)])
    return fit_kalman(X, Z, bin_s, lag_bins=int(round(params.label_lag_s / bin_s)),
                      step_bins=max(1, int(round(params.fit_step_s / bin_s))), segments=seg)


def fit_decoder_and_trigger(params: CalibrationParams, sessions, bin_s: float):
    """(decoder, trigger) fitted on [(velocity labels, counts, cue)] concatenated."""
    Z = np.vstack([s[1] for s in sessions])
    cue = np.concatenate([s[2] for s in sessions])
    trig_params = dataclasses.replace(params.trigger, bin_s=bin_s)
    trigger = fit_trigger(Z, cue, trig_params,
                          lag_bins=int(round(params.trigger_lag_s / bin_s)),
                          exclude_bins=int(round(params.trigger_exclude_s / bin_s)))
    return fit_decoder(params, sessions, bin_s), trigger


def encode_session(log: SessionLog, population: NeuralPopulationParams) -> np.ndarray:
    """The counts another population would have recorded in an open-loop session.

    In open loop the cursor does not depend on the neurons, so the intention of ``log`` is
    the same for every population: this gives, without simulating again, exactly (bit for
    bit) the ``spike_counts`` a session with ``population`` would log (row 0 is the initial
    zero state; row j encodes the intention of row j − 1).
    """
    v, trig = log["velocity_intended"], log["trigger_intended"][:, 0]
    counts = NeuralPopulation(population).encode(v[:-1], trig[:-1])
    return np.vstack([np.zeros((1, counts.shape[1])), counts])
