"""Benchmark: the HMI decoder. Prints one JSON line per figure.

- ``kalman_step_ratio_full_vs_steady``: wall time of the full Kalman decoder over that of the
  steady-state one, both simulated for the same bins in this run (and the same ratio for the
  bare arithmetic, and the covariance form with its N×N inverse for reference);
- ``decoding_correlation_vs_units``: held-out correlation per axis vs. well-tuned units, 2-D
  and 3-D (figure: ``OUT/correlation_vs_units.png``);
- ``calibration``: the default 2-D/3-D calibration — wall time vs. simulated session time,
  held-out correlation (also open loop only, and with A, W fitted by D15 on consecutive
  bins), trigger sensitivity and false triggers per minute.

    python benchmarks/bench_decoder.py [--out out/bench_decoder] [--bins 15000] [--quick]
                                       [--timing-only] [--repeats 3]
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.analysis import save_figure
from assistive_drake.analysis.decoding_plots import plot_correlation_vs_units
from assistive_drake.experiments.calibration import calibrate, decoding_vs_units, evaluate
from assistive_drake.hmi import (CalibrationParams, KalmanVelocityDecoder, OpenLoopParams,
                                 steady_state_covariance)
from assistive_drake.hmi.kalman_model import kalman_step, steady_state_step


def emit(**fields):
    print(json.dumps(fields), flush=True)


def simulated_wall(decoder, steady, counts, bins):
    builder = DiagramBuilder()
    src = builder.AddSystem(ConstantVectorSource(counts))
    kf = builder.AddSystem(KalmanVelocityDecoder(decoder, steady_state=steady))
    builder.Connect(src.get_output_port(), kf.get_input_port_spike_counts())
    sim = Simulator(builder.Build())
    sim.Initialize()
    start = time.perf_counter()
    sim.AdvanceTo(bins * decoder.bin_s)
    return time.perf_counter() - start


def arithmetic_wall(decoder, counts, bins):
    d = decoder.dims
    info = decoder.information()
    K = steady_state_covariance(decoder)[2]
    F = decoder.A - K @ decoder.H @ decoder.A
    xi, P = np.zeros(d), np.zeros((d, d))
    t0 = time.perf_counter()
    for _ in range(bins):
        xi, P = kalman_step(decoder, info, xi, P, counts)
    t1 = time.perf_counter()
    xi = np.zeros(d)
    for _ in range(bins):
        xi = steady_state_step(decoder, F, K, xi, counts)
    t2 = time.perf_counter()
    xi, P = np.zeros(d), np.zeros((d, d))
    A, H, W, Q, c = decoder.A, decoder.H, decoder.W, decoder.Q, decoder.c
    for _ in range(bins):  # covariance form: K = P⁻Hᵀ(HP⁻Hᵀ + Q)⁻¹, an N×N inverse per bin
        xp, Pp = A @ xi, A @ P @ A.T + W
        Kk = Pp @ H.T @ np.linalg.inv(H @ Pp @ H.T + Q)
        xi = xp + Kk @ (counts / decoder.bin_s - c - H @ xp)
        P = (np.eye(d) - Kk @ H) @ Pp
    t3 = time.perf_counter()
    return t1 - t0, t2 - t1, t3 - t2


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/bench_decoder"))
    parser.add_argument("--bins", type=int, default=15000, help="bins timed per decoder")
    parser.add_argument("--quick", action="store_true", help="fewer units and seeds")
    parser.add_argument("--timing-only", action="store_true",
                        help="only the full vs steady-state step time (decoder from a short "
                             "open-loop calibration)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="timings repeated (interleaved), the fastest is kept")
    args = parser.parse_args()

    results = {}
    if args.timing_only:
        results[3] = calibrate(CalibrationParams(dims=3, closed_loop_runs=0,
                                                 open_loop=OpenLoopParams(blocks=2)), seed=0)
    for dims in () if args.timing_only else (2, 3):
        start = time.perf_counter()
        cal = calibrate(CalibrationParams(dims=dims), seed=0)
        wall = time.perf_counter() - start
        simulated = cal.open_loop.t[-1] + sum(log.t[-1] for log in cal.closed_loop)
        held = evaluate(cal.decoder, cal.trigger, cal.participant, dims=dims, seed=123)
        open_only = calibrate(CalibrationParams(dims=dims, closed_loop_runs=0), seed=0)
        held_open = evaluate(open_only.decoder, None, open_only.participant, dims=dims,
                             seed=123)
        as_written = calibrate(CalibrationParams(dims=dims, closed_loop_runs=0,
                                                 fit_step_s=0.02), seed=0)
        held_written = evaluate(as_written.decoder, None, as_written.participant, dims=dims,
                                seed=123)
        emit(figure="calibration", dims=dims, wall_s=wall, simulated_s=float(simulated),
             realtime_factor=float(simulated / wall),
             held_out_correlation=held["correlation"],
             held_out_correlation_open_loop_only=held_open["correlation"],
             held_out_correlation_d15_one_step=held_written["correlation"],
             a_diag_d15_one_step=np.diag(as_written.decoder.A).tolist(),
             a_diag=np.diag(cal.decoder.A).tolist(),
             closed_loop_correlation=[h["correlation"] for h in cal.history],
             trigger=held["trigger"])
        results[dims] = cal

    decoder = results[3].decoder
    counts = results[3].open_loop["spike_counts"][500]
    walls = {False: [], True: []}
    arithmetic = []
    for _ in range(max(1, args.repeats)):
        for steady in (False, True):
            walls[steady].append(simulated_wall(decoder, steady, counts, args.bins))
        arithmetic.append(arithmetic_wall(decoder, counts, args.bins))
    walls = {k: min(v) for k, v in walls.items()}
    full_a, steady_a, cov_a = (min(x) for x in zip(*arithmetic))
    emit(figure="kalman_step_ratio_full_vs_steady", value=walls[False] / walls[True],
         dims=3, units=decoder.n_units, bins=args.bins,
         full_step_us=1e6 * walls[False] / args.bins,
         steady_step_us=1e6 * walls[True] / args.bins,
         arithmetic_ratio=full_a / steady_a,
         covariance_form_vs_steady_arithmetic_ratio=cov_a / steady_a,
         repeats=max(1, args.repeats))
    if args.timing_only:
        return

    units = [1, 2, 4, 8, 15] if args.quick else [1, 2, 4, 6, 8, 12, 15, 20, 30]
    seeds = (0,) if args.quick else (0, 1, 2)
    sweep = {}
    for dims in (2, 3):
        rows = decoding_vs_units(dims, units, participant_seeds=seeds)
        sweep[dims] = rows
        for n in units:
            corr = np.array([r["correlation"] for r in rows if r["units"] == n])
            emit(figure="decoding_correlation_vs_units", dims=dims, units=n,
                 mean=corr.mean(axis=0).round(4).tolist(),
                 min=corr.min(axis=0).round(4).tolist(), seeds=len(seeds))
    path = save_figure(plot_correlation_vs_units(sweep), args.out / "correlation_vs_units.png")
    emit(figure="correlation_vs_units_png", path=str(path))


if __name__ == "__main__":
    main()
