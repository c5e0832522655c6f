"""Benchmark: the drinking scene vs. the same plant alone under constant actuation.

Prints one JSON line per figure. Timings are only compared within one run (the machines
are shared): the figure to quote is ``wall_ratio_full_vs_plant``.

    python benchmarks/bench_drinking.py [--duration 5] [--builds 3]
"""

import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake import build_diagram, load_scenario
from assistive_drake.station import add_station, make_robot_plant


def emit(**fields):
    print(json.dumps(fields), flush=True)


def run(diagram, context, duration):
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return time.perf_counter() - start


def plant_alone(scenario):
    """The station with constant actuation: the gravity torques of the initial pose."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    robot = make_robot_plant(station)
    rc = robot.CreateDefaultContext()
    q0 = np.concatenate([station.plant.GetPositions(station.plant.CreateDefaultContext(), i)
                         for i in (station.arm, station.hand)])
    robot.SetPositions(rc, q0)
    u = robot.MakeActuationMatrix().T @ -robot.CalcGravityGeneralizedForces(rc)
    n_arm = station.plant.num_actuators(station.arm)
    for name, instance, value in (("arm", station.arm, u[:n_arm]),
                                  ("hand", station.hand, u[n_arm:])):
        source = builder.AddNamedSystem(f"{name}_constant_actuation",
                                        ConstantVectorSource(value))
        builder.Connect(source.get_output_port(),
                        station.plant.get_actuation_input_port(instance))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    return diagram, context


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
