"""Decoder calibration sessions (Vogel et al. 2015 §5.1, §5.2), run kinematically.

:func:`run_session` simulates one session — a task (:class:`OpenLoopCenterOut` or
:class:`ClosedLoopCenterOut`), the :class:`SimulatedParticipant` watching its cursor and,
optionally, a decoder and trigger classifier, composed in a diagram — and returns every
signal, one row per bin. :func:`calibrate` is the whole procedure:

1. open loop: the listing's center-out-and-back session; fit the Kalman decoder (D15, D16)
   on the cursor's velocity and the LDA trigger on the grasp-training cue;
2. closed loop: ``closed_loop_runs`` runs in which the participant drives the cursor through
   the decoder and error attenuation (D17, D18), α raised linearly from 0 (first trial of
   the first run) to 1 (last trial of the last run); after every run the decoder and trigger
   are refitted on all data so far, the closed-loop movements labelled with the decoded
   velocity turned toward the target (:func:`~assistive_drake.hmi.calibration.refit_labels`).

:func:`evaluate` runs a held-out open-loop session through a fitted decoder and trigger and
scores them against the participant's (simulated, so known) intention;
:func:`calibrate_and_save` is ``assistive-drake calibrate``: both, then the decoder file;
:func:`decoding_vs_units` sweeps the number of well-tuned units. The fits and the data they
work on are :mod:`assistive_drake.hmi.calibration`.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..hmi.calibration import (CalibrationParams, CalibrationResult, SessionLog,
                               axis_correlations, encode_session, fit_decoder,
                               fit_decoder_and_trigger, refit_labels, session_number)
from ..hmi.center_out_closed_loop import ClosedLoopCenterOut
from ..hmi.center_out_open_loop import CenterOutLayout, OpenLoopCenterOut, OpenLoopParams
from ..hmi.decoder_file import save_decoder
from ..hmi.error_attenuation import ErrorAttenuation
from ..hmi.kalman_model import KalmanDecoderParams, decode_counts
from ..hmi.kalman_velocity_decoder import KalmanVelocityDecoder
from ..hmi.simulated_participant import SimulatedParticipant, SimulatedParticipantParams
from ..hmi.trigger_classifier import TriggerClassifier, TriggerModel, score_triggers

__all__ = ["calibrate", "calibrate_and_save", "decoding_vs_units", "evaluate", "run_session"]

_log = logging.getLogger(__name__)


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
    open_log = run_session(task, participant, session=session_number(seed, 0))
    sessions = [(open_log["velocity_label"], open_log["spike_counts"],
                 open_log["trigger_cue"][:, 0])]
    decoder, trigger = fit_decoder_and_trigger(params, sessions, bin_s)
    runs, history = [], []
    R = int(params.closed_loop_runs)
    for r in range(R):
        alpha = [r / R, (r + 1) / R] if params.closed_loop.trials > 1 else [(r + 1) / R] * 2
        cl = dataclasses.replace(params.closed_loop, alpha=alpha, seed=seed * 1000 + r + 1)
        log = run_session(ClosedLoopCenterOut(layout, cl, bin_s), participant, decoder,
                          trigger, steady_state=params.steady_state,
                          session=session_number(seed, r + 1))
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
        decoder, trigger = fit_decoder_and_trigger(params, sessions, bin_s)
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
                      session=session_number(seed, 999))
    out = {"correlation": axis_correlations(log["velocity_decoded"],
                                            log["velocity_intended"]).tolist(),
           "minutes": log.minutes, "log": log}
    if trigger is not None:
        out["trigger"] = score_triggers(log["trigger_intended"][:, 0], log["trigger"][:, 0],
                                        participant.population.bin_s)
    return out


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
            z_train = encode_session(train, dataclasses.replace(pop, session=session_number(0, 0)))
            z_test = encode_session(test, dataclasses.replace(
                pop, session=session_number(1_000_000, 999)))
            decoder = fit_decoder(params, [(train["velocity_label"], z_train, None)], bin_s)
            decoded = decode_counts(decoder, z_test)
            # decode_counts row k = the decoder's output one bin after reading row k.
            corr = axis_correlations(decoded[:-1], test["velocity_intended"][1:])
            out.append({"units": int(n), "seed": int(seed), "correlation": corr.tolist()})
    return out


def calibrate_and_save(params: CalibrationParams, participant: SimulatedParticipantParams,
                       path: str | Path, *, seed: int = 0, held_out: bool = True,
                       echo: Callable[[str], None] = print) -> Path:
    """:func:`calibrate`, then (``held_out``) :func:`evaluate` on a held-out session, then the
    decoder file at ``path`` (:func:`~assistive_drake.hmi.save_decoder`), its metadata the
    participant, the parameters, the seed and the scores, so a scenario can load both.

    ``echo`` gets the report line by line as each phase ends (the held-out session takes a
    while, so the calibration's lines come before it). Returns the file written.
    """
    result = calibrate(params, participant, seed=seed)
    metadata = {"participant": participant, "calibration": params, "seed": seed,
                "history": result.history, "open_loop_s": float(result.open_loop.t[-1])}
    echo(f"open loop: {result.open_loop.t[-1]:.0f} s, {result.open_loop.bins} bins "
         f"({len(result.open_loop['spike_counts'][0])} channels)")
    for h in result.history:
        echo(f"closed loop run {h['run'] + 1}: alpha {h['alpha'][0]:.2f} -> "
             f"{h['alpha'][1]:.2f}, acquired {h['acquired']}/{h['trials']}, "
             f"correlation {_fmt(h['correlation'])}")
    if held_out:
        scores = evaluate(result.decoder, result.trigger, participant, dims=params.dims,
                          layout=params.layout, open_loop=dataclasses.replace(params.open_loop))
        score = scores["trigger"]
        metadata["held_out"] = {"correlation": scores["correlation"], "trigger": score}
        echo(f"held out ({scores['minutes']:.1f} min): correlation per axis "
             f"{_fmt(scores['correlation'])}; trigger sensitivity "
             f"{score['detected']}/{score['events']}, {score['false_per_min']:.2f} false/min")
    written = save_decoder(path, result.decoder, result.trigger, metadata)
    echo(f"calibrated in {result.wall_time_s:.1f} s; wrote {written} "
         f"(dims {result.decoder.dims}, {result.decoder.n_units} units, "
         f"bin {1e3 * result.decoder.bin_s:.0f} ms, "
         f"A diag {_fmt(np.diag(result.decoder.A), 4)})")
    return written


def _fmt(values, digits: int = 3) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"
