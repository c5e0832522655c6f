"""Benchmark: realtime factor of each scenario's diagram vs. its physics floor, and where the
time goes.

The physics floor is the same station without drivers (same plant, same contact model) with
the actuation of the diagram's own run replayed into it (a ``TrajectorySource``, zero-order
hold at 1 ms), so the plant does the same contact work. Diagram and floor are timed
interleaved, ``--repeats`` times each; the median is reported. Then one cProfile run gives
the µs per simulated millisecond of each of our modules (the rest is Drake: plant, events,
bindings). One JSON line per figure.

    python benchmarks/bench_speed.py [--scenarios reach grasp drinking]
                                     [--duration 3] [--repeats 3] [--no-profile]

Run directly, it uses the allocator the interpreter started with (glibc's);
``env $(assistive-drake allocator --preload) python benchmarks/bench_speed.py`` (or
``assistive-drake bench``) runs it with mimalloc, as ``assistive-drake run`` does.
"""

import argparse
import cProfile
import dataclasses
import pstats
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
from common import emit, run
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from assistive_drake import build_diagram, load_scenario
from assistive_drake.drivers import Drivers
from assistive_drake.station import make_station


def _actuated(station):
    from pydrake.multibody.tree import ModelInstanceIndex
    plant = station.plant
    return [plant.GetModelInstanceName(ModelInstanceIndex(i))
            for i in range(1, plant.num_model_instances())
            if plant.num_actuated_dofs(ModelInstanceIndex(i))]


def builder_of(name):
    """``build()`` → a BuiltDiagram for a shipped scenario."""
    scenario = load_scenario(name)
    return lambda: build_diagram(scenario)


def record_actuation(build, duration):
    """Runs the diagram once (untimed) and returns {instance: (times, applied actuation)},
    read after every step from the station's ``<instance>.net_actuation`` outputs."""
    from pydrake.systems.framework import EventStatus
    built = build()
    scenario, station = built.scenario, built.station
    ports = {n: station.output(f"{n}.net_actuation") for n in _actuated(station)}
    context = built.create_context()
    station_context = station.diagram.GetMyContextFromRoot(context)
    samples = {n: [] for n in ports}
    times = []

    def monitor(root):
        times.append(root.get_time())
        for n, port in ports.items():
            samples[n].append(port.Eval(station_context).copy())
        return EventStatus.Succeeded()
    simulator = built.make_simulator(context)
    simulator.set_monitor(monitor)
    simulator.AdvanceTo(duration)
    # Sampled, the torque read at t_k was applied over the step that ended at t_k; computed
    # when read, it is the one of the step that starts at t_k.
    lag = scenario.plant_config.time_step if station.plant.has_sampled_output_ports() else 0.0
    t = np.asarray(times) - lag
    return {n: (t, np.asarray(u).T) for n, u in samples.items()}


def physics_floor(scenario, recorded):
    """The station without drivers, replaying the recorded actuation."""
    station = make_station(dataclasses.replace(scenario, drivers=Drivers()))
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    for name, (t, u) in recorded.items():
        source = builder.AddNamedSystem(f"{name}_replay", TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold(np.r_[t, t[-1] + 1.0], np.c_[u, u[:, -1:]])))
        builder.Connect(source.get_output_port(), station.input(f"{name}.actuation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    return diagram, context


def profile_table(build, duration):
    """µs of wall time per simulated ms, by module of ours (tottime), and the rest."""
    built = build()
    scenario = built.scenario
    context = built.create_context()
    profiler = cProfile.Profile()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    profiler.enable()
    simulator.AdvanceTo(duration)
    profiler.disable()
    stats = pstats.Stats(profiler)
    steps = duration / scenario.plant_config.time_step
    by_module = defaultdict(float)
    for (path, _, _), (_, _, tottime, _, _) in stats.stats.items():
        name = Path(path).stem if "assistive_drake" in path else None
        by_module[name or "drake + numpy + interpreter"] += tottime
    wall = sum(by_module.values())
    return {k: 1e6 * v / steps for k, v in sorted(by_module.items(), key=lambda kv: -kv[1])
            if 1e6 * v / steps >= 1.0}, 1e6 * wall / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["reach", "grasp", "drinking"])
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-profile", action="store_true")
    args = parser.parse_args()
    for name in args.scenarios:
        build = builder_of(name)
        built = build()
        scenario = built.scenario
        duration = min(args.duration, scenario.simulation.duration)
        recorded = record_actuation(build, duration)
        walls, floors, builds = [], [], []
        for _ in range(args.repeats):
            built = build()
            builds.append(built.build_time_s)
            walls.append(run(built.diagram, built.create_context(), duration))
            diagram, context = physics_floor(scenario, recorded)
            floors.append(run(diagram, context, duration))
        wall, floor = statistics.median(walls), statistics.median(floors)
        emit(figure=f"{name}_realtime_factor", value=duration / wall, sim_s=duration,
             wall_s=walls)
        emit(figure=f"{name}_physics_floor_realtime_factor", value=duration / floor,
             sim_s=duration, wall_s=floors)
        emit(figure=f"{name}_build_time_s", value=min(builds), samples=builds)
        emit(figure=f"{name}_diagram_vs_floor", value=wall / floor,
             us_per_sim_ms=1e3 * wall / duration, floor_us_per_sim_ms=1e3 * floor / duration)
        if not args.no_profile:
            table, total = profile_table(build, duration)
            emit(figure=f"{name}_profile_us_per_sim_ms", value=total, by_module=table,
                 note="cProfile tottime; profiling inflates Python time")


if __name__ == "__main__":
    main()
