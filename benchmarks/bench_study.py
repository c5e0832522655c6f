"""Benchmark: study throughput with 2 Dask workers against 1 on the same trials, in one run.

    python benchmarks/bench_study.py [--trials 4] [--duration 8] [--repeats 1]

The trials are the drinking task with the ideal HMI (no calibration), assistance on and off,
``--trials`` per cell. One JSON line per run and one with the ratio (goal ≥ 1.8 on 2 cores).
"""

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from common import emit

from assistive_drake.experiments.study import load_study, run_study


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=4, help="trials per cell (2 cells)")
    parser.add_argument("--duration", type=float, default=8.0)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    walls = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.study.yaml"
        path.write_text(f"scenario: drinking\ngrid: {{assistance: [true, false], hmi: [ideal]}}\n"
                        f"trials_per_cell: {args.trials}\nduration: {args.duration}\n")
        study = load_study(str(path))
        for r in range(args.repeats):
            for workers in (1, 2):
                start = time.perf_counter()
                lines = run_study(study, Path(tmp) / f"out_{workers}_{r}", workers=workers,
                                  progress=False)
                wall = time.perf_counter() - start
                walls[workers].append(wall)
                emit(figure="study_wall_s", workers=workers, trials=len(lines), value=wall,
                     trial_wall_s=sum(line["wall_time_s"] for line in lines))
    one, two = statistics.median(walls[1]), statistics.median(walls[2])
    emit(figure="study_throughput_2_vs_1_workers", value=one / two, wall_1_s=one, wall_2_s=two)


if __name__ == "__main__":
    main()
