"""``assistive-drake bench``: every benchmark in one run, one JSON line per figure.

    assistive-drake bench [--quick] [--only NAME ...] [--out DIR]

Prints each figure as a JSON line as it comes and writes ``DIR/bench.json`` (all of them) and
``DIR/bench.png`` (the ratios, one bar each); default ``DIR``: ``out/bench``. What runs and
which ratios to quote: :mod:`assistive_drake.experiments.bench`. Exit 1 if a benchmark failed.
"""

from __future__ import annotations

import sys

from ..experiments.bench import BENCHMARKS, benchmarks_dir, run_bench, write_bench

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bench", help="run every benchmark; one JSON line per figure",
        description="Run the benchmarks of benchmarks/ (speed vs. the physics floor, face "
                    "tracker vs. Haar, steady-state vs. full Kalman, 2 vs. 1 study workers) "
                    "and every scenario's simulated/wall-time ratio; write DIR/bench.json "
                    "and DIR/bench.png.")
    p.add_argument("--quick", action="store_true",
                   help="short runs (a smoke test of the benchmarks, not figures to quote)")
    p.add_argument("--only", nargs="+", choices=list(BENCHMARKS), metavar="NAME",
                   help=f"run only these ({', '.join(BENCHMARKS)})")
    p.add_argument("--duration", type=float, default=None,
                   help="simulated seconds per scenario (default 3; 0.5 with --quick)")
    p.add_argument("--out", default="out/bench", metavar="DIR")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    folder = benchmarks_dir()
    if not (folder / "common.py").is_file():
        print(f"error: bench: no benchmarks/ folder at {folder} (it ships with the source "
              f"checkout: install with pip install -e .)", file=sys.stderr)
        return 2
    if args.duration is not None and not args.duration > 0:
        print(f"error: bench: --duration must be > 0, got {args.duration}", file=sys.stderr)
        return 2
    figures = run_bench(args.only or list(BENCHMARKS), quick=args.quick,
                        duration=args.duration, echo=True)
    json_path, png_path = write_bench(figures, args.out)
    failed = [f for f in figures if f.get("figure") == "benchmark_failed"]
    print(f"wrote {json_path} ({len(figures)} figures) and {png_path}")
    return 1 if failed else 0
