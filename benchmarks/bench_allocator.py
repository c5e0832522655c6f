"""Benchmark: glibc's allocator against mimalloc, for a scenario's diagram and its physics
floor (the plant alone replaying the diagram's actuation, as in ``bench_speed.py``).

An allocator is chosen when a process starts, so each timing is its own process
(``ASSISTIVE_DRAKE_ALLOCATOR=system`` or mimalloc preloaded), the two alternating
``--repeats`` times; the medians and their ratio are reported. This machine's speed drifts
by tens of per cent within minutes, so quote the ratio of the medians, not one run.

    python benchmarks/bench_allocator.py [--scenario drinking] [--duration 5] [--repeats 5]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from common import emit

from assistive_drake.allocator import ENV, active_allocator, preload_value


def child(scenario: str, what: str, duration: float, actuation: str) -> None:
    """Times ``what`` (diagram or floor) in this process; prints one JSON object."""
    import pickle

    from bench_speed import builder_of, physics_floor
    from common import run
    built = builder_of(scenario)()
    if what == "diagram":
        wall = run(built.diagram, built.create_context(), duration)
    else:
        with open(actuation, "rb") as f:
            diagram, context = physics_floor(built.scenario, pickle.load(f))
        wall = run(diagram, context, duration)
    print(json.dumps({"allocator": active_allocator(), "us_per_sim_ms": 1e3 * wall / duration}))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="drinking")
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--child", choices=("diagram", "floor"), help=argparse.SUPPRESS)
    parser.add_argument("--actuation", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args.scenario, args.child, args.duration, args.actuation)
    preload = preload_value()
    if not preload:
        sys.exit("bench_allocator: mimalloc is not installed (pip install cmeel-mimalloc)")
    import pickle
    import tempfile

    from bench_speed import builder_of, record_actuation
    actuation = Path(tempfile.mkdtemp()) / "actuation.pkl"
    with open(actuation, "wb") as f:
        pickle.dump(record_actuation(builder_of(args.scenario), args.duration), f)
    base = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", ENV)}
    envs = {"system": dict(base, **{ENV: "system"}),
            "mimalloc": dict(base, LD_PRELOAD=preload)}
    for what in ("floor", "diagram"):
        times = {name: [] for name in envs}
        for _ in range(args.repeats):
            for name, env in envs.items():
                out = subprocess.run(
                    [sys.executable, __file__, "--child", what, "--scenario", args.scenario,
                     "--duration", str(args.duration), "--actuation", str(actuation)],
                    env=env, capture_output=True, text=True, check=True)
                row = json.loads(out.stdout.strip().splitlines()[-1])
                assert row["allocator"] == name, row
                times[name].append(row["us_per_sim_ms"])
        medians = {name: statistics.median(t) for name, t in times.items()}
        emit(figure=f"{args.scenario}_{what}_mimalloc_vs_system",
             value=medians["mimalloc"] / medians["system"],
             us_per_sim_ms=medians, samples=times, sim_s=args.duration)


if __name__ == "__main__":
    main()
