"""Benchmark: the reach diagram (control kernel at 1 kHz) vs. the same plant alone.

The plant alone gets constant actuation (the gravity torques of the start pose). Prints one
JSON line per figure; the figure to quote is ``wall_ratio_kernel_vs_plant`` (target ≤ 1.3).

    python benchmarks/bench_reach.py [--duration 5]
"""

import argparse

from common import emit, plant_alone, run

from assistive_drake import build_diagram, load_scenario


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0)
    args = parser.parse_args()
    scenario = load_scenario("reach")
    built = build_diagram(scenario)
    wall_kernel = run(built.diagram, built.create_context(), args.duration)
    diagram, context = plant_alone(scenario)
    wall_plant = run(diagram, context, args.duration)
    emit(figure="reach_realtime_factor", value=args.duration / wall_kernel,
         sim_s=args.duration, wall_s=wall_kernel)
    emit(figure="plant_constant_actuation_realtime_factor", value=args.duration / wall_plant,
         sim_s=args.duration, wall_s=wall_plant)
    emit(figure="wall_ratio_kernel_vs_plant", value=wall_kernel / wall_plant)


if __name__ == "__main__":
    main()
