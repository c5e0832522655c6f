"""Decoder calibration sessions (Vogel et al. 2015 §5.1, §5.2), run kinematically.

:func:`run_session` simulates one session — a task (:class:`OpenLoopCenterOut` or
:class:`ClosedLoopCenterOut`), the :class:`SimulatedParticipant` watching its cursor and,
optionally, a decoder and trigger classifier — and returns every signal, one row per bin.
:func:`calibrate` is the whole procedure:

1. open loop: the listing's center-out-and-back session; fit the Kalman decoder (D15, D16)
   on the cursor's velocity and the LDA trigger on the grasp-training cue;
2. closed loop: ``closed_loop_runs`` runs in which the participant drives the cursor through
   the decoder and error attenuation (D17, D18), α raised linearly from 0 (first trial of
   the first run) to 1 (last trial of the last run); after every run the decoder and trigger
   are refitted on all data so far, the closed-loop movements labelled with the decoded
   velocity turned toward the target (Gilja et al. 2012's ReFIT labels: what the participant
   is assumed to have meant).

:func:`evaluate` runs a held-out open-loop session through a fitted decoder and trigger and
scores them against the participant's (simulated, so known) intention.
"""

# No `from __future__ import annotations`: CalibrationParams is loaded from scenario YAML.
import dataclasses
import logging
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..validation import check_number
from .center_out_closed_loop import ClosedLoopCenterOut, ClosedLoopParams
from .center_out_open_loop import (PHASE_BACK, PHASE_OUT, CenterOutLayout, OpenLoopCenterOut,
                                   OpenLoopParams)
from .error_attenuation import ErrorAttenuation
from .kalman_model import KalmanDecoderParams, decode_counts, fit_kalman
from .neural_population import NeuralPopulation, NeuralPopulationParams
from .kalman_velocity_decoder import KalmanVelocityDecoder
from .simulated_participant import SimulatedParticipant, SimulatedParticipantParams
from .trigger_classifier import (TriggerClassifier, TriggerModel, TriggerParams, fit_trigger,
                                 score_triggers)

__all__ = ["CalibrationParams", "CalibrationResult", "SessionLog", "run_session",
           "calibrate", "evaluate", "refit_labels", "axis_correlations", "encode_session",
           "decoding_vs_units"]

_log = logging.getLogger(__name__)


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


def _session(seed: int, index: int) -> int:
    """Recording-session number (the spikes' seed) of session ``index`` of a procedure run
    with ``seed``: calibrate uses 0 (open loop), 1… (closed-loop runs), evaluate 999."""
    return 1000 * int(seed) + int(index)


def run_session(task, participant: SimulatedParticipantParams,
                decoder: KalmanDecoderParams | None = None, trigger: TriggerModel | None = None,
                *, steady_state: bool = False, session: int | None = None) -> SessionLog:
    """Simulates one session kinematically and logs it (see the module docstring).

    Args:
        task: an :class:`OpenLoopCenterOut` (runs its whole schedule; a decoder, if given,
            only listens) or a :class:`ClosedLoopCenterOut` (needs ``decoder``: the cursor
            moves with the error-attenuated decoded velocity; runs until all trials are done).
        participant: the participant (seeded: the same params, the same neurons and spikes).
        session: if given, replaces ``participant.population.session`` (new spikes, the same
            neurons).
    """
    if session is not None:
        participant = dataclasses.replace(participant, population=dataclasses.replace(
            participant.population, session=int(session)))
    participant.check()
    bin_s = participant.population.bin_s
    closed = isinstance(task, ClosedLoopCenterOut)
    if closed and decoder is None:
        raise ValueError("run_session: a closed-loop session needs a decoder")
    builder = DiagramBuilder()
    builder.AddNamedSystem("task", task)
    person = builder.AddNamedSystem("participant", SimulatedParticipant(participant))
    for name in ("p_WT", "p_WG", "trigger_cue"):
        builder.Connect(getattr(task, f"get_output_port_{name}")(),
                        getattr(person, f"get_input_port_{name}")())
    ports = {name: getattr(task, f"get_output_port_{name}")() for name in
             (["p_WT", "p_WG", "trigger_cue", "phase"]
              + (["target_direction", "alpha", "progress"] if closed else ["velocity_label"]))}
    ports.update({name: getattr(person, f"get_output_port_{name}")() for name in
                  ("spike_counts", "velocity_intended", "trigger_intended")})
    if decoder is not None:
        if decoder.n_units != participant.population.n_channels or decoder.bin_s != bin_s:
            raise ValueError(f"run_session: the decoder has {decoder.n_units} units at "
                             f"{decoder.bin_s} s bins, the participant "
                             f"{participant.population.n_channels} at {bin_s} s")
        kf = builder.AddNamedSystem("decoder", KalmanVelocityDecoder(decoder, steady_state))
        builder.Connect(person.get_output_port_spike_counts(),
                        kf.get_input_port_spike_counts())
        ports["velocity_decoded"] = kf.get_output_port_velocity()
        if closed:
            ea = builder.AddNamedSystem("attenuation", ErrorAttenuation(decoder.dims))
            builder.Connect(kf.get_output_port_velocity(), ea.get_input_port_velocity())
            builder.Connect(task.get_output_port_target_direction(),
                            ea.get_input_port_target_direction())
            builder.Connect(task.get_output_port_alpha(), ea.get_input_port_alpha())
            builder.Connect(ea.get_output_port_velocity_attenuated(),
                            task.get_input_port_velocity_command())
    if trigger is not None:
        tc = builder.AddNamedSystem("trigger", TriggerClassifier(trigger))
        builder.Connect(person.get_output_port_spike_counts(),
                        tc.get_input_port_spike_counts())
        ports["trigger"] = tc.get_output_port_trigger()
        ports["trigger_posterior"] = tc.get_output_port_trigger_posterior()
    loggers = {name: LogVectorOutput(port, builder, publish_period=bin_s)
               for name, port in ports.items()}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    start = time.perf_counter()
    simulator.Initialize()
    if closed:
        task_context = task.GetMyContextFromRoot(context)
        limit = task.max_duration()
        while (task.get_output_port_progress().Eval(task_context)[3] < 0.5
               and context.get_time() < limit):
            simulator.AdvanceTo(context.get_time() + 10.0)
    else:
        simulator.AdvanceTo(task.schedule.duration)
    _log.info("session of %.0f s simulated in %.2f s", context.get_time(),
              time.perf_counter() - start)
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    t = logs["spike_counts"].sample_times().copy()
    return SessionLog(t, {name: log.data().T.copy() for name, log in logs.items()})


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


def _fit_decoder(params: CalibrationParams, sessions, bin_s: float) -> KalmanDecoderParams:
    """The Kalman decoder fitted on [(velocity labels, counts, cue)] concatenated."""
    d = params.dims
    X = np.vstack([s[0][:, :d] for s in sessions])
    Z = np.vstack([s[1] for s in sessions])
    seg = np.concatenate([np.full(s[1].shape[0], i) for i, s in enumerate(sessions)])
    return fit_kalman(X, Z, bin_s, lag_bins=int(round(params.label_lag_s / bin_s)),
                      step_bins=max(1, int(round(params.fit_step_s / bin_s))), segments=seg)


def _fit(params: CalibrationParams, sessions, bin_s: float):
    """(decoder, trigger) fitted on [(velocity labels, counts, cue)] concatenated."""
    Z = np.vstack([s[1] for s in sessions])
    cue = np.concatenate([s[2] for s in sessions])
    trig_params = dataclasses.replace(params.trigger, bin_s=bin_s)
    trigger = fit_trigger(Z, cue, trig_params,
                          lag_bins=int(round(params.trigger_lag_s / bin_s)),
                          exclude_bins=int(round(params.trigger_exclude_s / bin_s)))
    return _fit_decoder(params, sessions, bin_s), trigger


def calibrate(params: CalibrationParams | None = None,
              participant: SimulatedParticipantParams | None = None,
              seed: int = 0) -> CalibrationResult:
    """The open-loop then closed-loop calibration (module docstring). ``seed`` seeds the
    target orders and the recording sessions' spikes (the participant keeps its own seed,
    ``participant.population.seed``: the same neurons every session)."""
    params = params if params is not None else CalibrationParams()
    participant = participant if participant is not None else SimulatedParticipantParams()
    params.check()
    participant.check()
    start = time.perf_counter()
    bin_s = participant.population.bin_s
    layout = dataclasses.replace(params.layout, dims=params.dims)
    task = OpenLoopCenterOut(layout, dataclasses.replace(params.open_loop, seed=seed), bin_s)
    open_log = run_session(task, participant, session=_session(seed, 0))
    sessions = [(open_log["velocity_label"], open_log["spike_counts"],
                 open_log["trigger_cue"][:, 0])]
    decoder, trigger = _fit(params, sessions, bin_s)
    runs, history = [], []
    R = int(params.closed_loop_runs)
    for r in range(R):
        alpha = [r / R, (r + 1) / R] if params.closed_loop.trials > 1 else [(r + 1) / R] * 2
        cl = dataclasses.replace(params.closed_loop, alpha=alpha, seed=seed * 1000 + r + 1)
        log = run_session(ClosedLoopCenterOut(layout, cl, bin_s), participant, decoder,
                          trigger, steady_state=params.steady_state,
                          session=_session(seed, r + 1))
        runs.append(log)
        progress = log["progress"][-1]
        history.append({
            "run": r, "alpha": alpha, "trials": cl.trials * 2,
            "acquired": int(progress[1]), "timed_out": int(progress[2]),
            "correlation": axis_correlations(log["velocity_decoded"],
                                             log["velocity_intended"]).tolist(),
            "trigger": score_triggers(log["trigger_intended"][:, 0], log["trigger"][:, 0],
                                      bin_s)})
        sessions.append((refit_labels(log, params.dims, cl.target_radius_m),
                         log["spike_counts"], log["trigger_cue"][:, 0]))
        decoder, trigger = _fit(params, sessions, bin_s)
    return CalibrationResult(decoder, trigger, params, participant, open_log, runs, history,
                             time.perf_counter() - start)


def evaluate(decoder: KalmanDecoderParams, trigger: TriggerModel | None,
             participant: SimulatedParticipantParams | None = None, *, dims: int | None = None,
             layout: CenterOutLayout | None = None, open_loop: OpenLoopParams | None = None,
             seed: int = 1_000_000, steady_state: bool = False) -> dict:
    """A held-out open-loop session through the decoder (and trigger): correlations per axis of
    decoded vs intended velocity, and the trigger's sensitivity and false triggers/min.
    ``seed`` seeds its target order and its spikes (a session no calibration records)."""
    participant = participant if participant is not None else SimulatedParticipantParams()
    dims = decoder.dims if dims is None else dims
    layout = dataclasses.replace(layout or CenterOutLayout(), dims=dims)
    ol = dataclasses.replace(open_loop or OpenLoopParams(), seed=seed)
    log = run_session(OpenLoopCenterOut(layout, ol, participant.population.bin_s),
                      participant, decoder, trigger, steady_state=steady_state,
                      session=_session(seed, 999))
    out = {"correlation": axis_correlations(log["velocity_decoded"],
                                            log["velocity_intended"]).tolist(),
           "minutes": log.minutes, "log": log}
    if trigger is not None:
        out["trigger"] = score_triggers(log["trigger_intended"][:, 0], log["trigger"][:, 0],
                                        participant.population.bin_s)
    return out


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


def decoding_vs_units(dims: int, units, *, participant_seeds=(0, 1, 2),
                      params: CalibrationParams | None = None,
                      participant: SimulatedParticipantParams | None = None,
                      held_out_blocks: int = 4) -> list:
    """Held-out decoding correlation per axis vs the number of well-tuned units.

    For each n in ``units`` and each participant seed: the open-loop calibration session
    (``params.open_loop``) and a held-out one (``held_out_blocks`` blocks, another seed) are
    encoded by that population (:func:`encode_session`: the intention is simulated once);
    the decoder is fitted as :func:`calibrate`'s open-loop step and run offline. Closed-loop
    refits are left out (they change the held-out correlation by < 0.005 here, see
    ``benchmarks/bench_decoder.py``). Returns [{"units", "seed", "correlation"}].
    """
    params = params if params is not None else CalibrationParams()
    params = dataclasses.replace(params, dims=dims)
    participant = participant if participant is not None else SimulatedParticipantParams()
    bin_s = participant.population.bin_s
    layout = dataclasses.replace(params.layout, dims=dims)
    train = run_session(OpenLoopCenterOut(layout, dataclasses.replace(params.open_loop, seed=0),
                                          bin_s), participant)
    test = run_session(OpenLoopCenterOut(layout, dataclasses.replace(
        params.open_loop, blocks=held_out_blocks, seed=1_000_000), bin_s), participant)
    out = []
    for n in units:
        for seed in participant_seeds:
            pop = dataclasses.replace(participant.population, n_tuned=int(n), seed=int(seed))
            z_train = encode_session(train, dataclasses.replace(pop, session=_session(0, 0)))
            z_test = encode_session(test, dataclasses.replace(
                pop, session=_session(1_000_000, 999)))
            decoder = _fit_decoder(params, [(train["velocity_label"], z_train, None)], bin_s)
            decoded = decode_counts(decoder, z_test)
            # decode_counts row k = the decoder's output one bin after reading row k.
            corr = axis_correlations(decoded[:-1], test["velocity_intended"][1:])
            out.append({"units": int(n), "seed": int(seed), "correlation": corr.tolist()})
    return out
