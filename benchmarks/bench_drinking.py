"""Benchmark: the drinking scene vs. the same plant alone under constant actuation.

Prints one JSON line per figure. Timings are only compared within one run (the machines
are shared): the figure to quote is ``wall_ratio_full_vs_plant``.

    python benchmarks/bench_drinking.py [--duration 5] [--builds 3]
"""

import argparse

from common import emit, plant_alone, run

from assistive_drake import build_diagram, load_scenario


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--builds", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario("drinking")

    build_times = []
    for _ in range(args.builds):
        built = build_diagram(scenario)
        build_times.append(built.build_time_s)
    emit(figure="drinking_build_time_s", value=min(build_times), samples=build_times)

    wall_full = run(built.diagram, built.create_context(), args.duration)
    emit(figure="drinking_realtime_factor", value=args.duration / wall_full,
         sim_s=args.duration, wall_s=wall_full, time_step_s=scenario.plant_config.time_step)

    diagram, context = plant_alone(scenario)
    wall_plant = run(diagram, context, args.duration)
    emit(figure="plant_constant_actuation_realtime_factor", value=args.duration / wall_plant,
         sim_s=args.duration, wall_s=wall_plant)
    emit(figure="wall_ratio_full_vs_plant", value=wall_full / wall_plant)


if __name__ == "__main__":
    main()
