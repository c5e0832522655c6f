"""Benchmark: the slip diagram vs. the same plant with a constant gripper command.

Both run the slip rig (plant, lift and its trajectory); the baseline replaces the sensors,
the grasp law and the drive by a constant finger set point (the one that presses 1.05 N), so
the ratio is the cost of the 1 kHz Python systems and their logs. Prints one JSON line per
figure; the figure to quote is ``wall_ratio_slip_vs_plant`` (same run, same machine), with
``cpu_ratio_slip_vs_plant`` beside it (process CPU time, less sensitive to other load).

    python benchmarks/bench_slip.py [--duration 7] [--bottle full] [--controller adaptive]
"""

import argparse
import dataclasses
import time

import numpy as np
from common import emit
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource

from assistive_drake import build_diagram, load_scenario
from assistive_drake.drivers import Drivers
from assistive_drake.scenarios import slip
from assistive_drake.bottle import BOTTLE_RADIUS_M
from assistive_drake.station import make_station


def run(diagram, context, duration):
    """(wall, CPU) seconds of simulating ``duration`` (CPU time is robust to a shared machine)."""
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    return time.perf_counter() - wall, time.process_time() - cpu


def plant_with_constant_gripper_command(scenario):
    """The slip rig's station without drivers (plant and lift), the lift trajectory and
    feed-forward; the fingers' PD servos held at a fixed set point."""
    name = scenario.drivers.gripper.model_instance
    drive = scenario.drivers.gripper.params.drive

    def pre_finalize(plant, parser):
        slip.add_lift(scenario)(plant, parser)
        for i in plant.GetJointActuatorIndices():  # (before Finalize: filter the full list)
            actuator = plant.get_joint_actuator(i)
            if plant.GetModelInstanceName(actuator.model_instance()) == name:
                actuator.set_controller_gains(PdControllerGains(p=drive.finger_kp,
                                                                d=drive.finger_kd))

    # Undriven PD-actuated instances (lift, gripper) export <instance>.desired_state.
    station = make_station(dataclasses.replace(scenario, drivers=Drivers()),
                           pre_finalize=pre_finalize)
    plant = station.plant
    gripper = plant.GetModelInstanceByName(name)
    n = plant.num_actuators(gripper)
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    # Pads touch the bottle at q = gap/2 - r; press 1.05 N through the servo stiffness.
    open_half_gap = 0.045
    q = open_half_gap - BOTTLE_RADIUS_M + 1.05 / drive.finger_kp
    carried = scenario.lift.carriage_mass_kg + sum(plant.get_body(i).default_mass()
                                                   for i in plant.GetBodyIndices(gripper))
    g = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    for port, source in (
            (f"{name}.desired_state", ConstantVectorSource(np.r_[np.full(n, q), np.zeros(n)])),
            ("lift.desired_state", TrajectorySource(slip.lift_trajectory(scenario.lift),
                                                    output_derivative_order=1)),
            ("lift.actuation", ConstantVectorSource([carried * g]))):
        builder.Connect(builder.AddSystem(source).get_output_port(), station.input(port))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    return diagram, context


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=7.0)
    parser.add_argument("--bottle", default="full", choices=("empty", "half", "full"))
    parser.add_argument("--controller", default="adaptive", choices=tuple(slip.CONTROLLERS))
    args = parser.parse_args()
    options = argparse.ArgumentParser()
    slip.add_arguments(options)
    scenario = slip.apply_arguments(load_scenario("slip"), options.parse_args(
        ["--bottle", args.bottle, "--controller", args.controller]))
    built = build_diagram(scenario)
    emit(figure="slip_build_time_s", value=built.build_time_s)
    wall_slip, cpu_slip = run(built.diagram, built.create_context(), args.duration)
    diagram, context = plant_with_constant_gripper_command(scenario)
    wall_plant, cpu_plant = run(diagram, context, args.duration)
    emit(figure="slip_realtime_factor", value=args.duration / wall_slip, sim_s=args.duration,
         wall_s=wall_slip, cpu_s=cpu_slip, bottle=args.bottle, controller=args.controller)
    emit(figure="plant_constant_gripper_command_realtime_factor",
         value=args.duration / wall_plant, sim_s=args.duration, wall_s=wall_plant,
         cpu_s=cpu_plant)
    emit(figure="wall_ratio_slip_vs_plant", value=wall_slip / wall_plant)
    emit(figure="cpu_ratio_slip_vs_plant", value=cpu_slip / cpu_plant)


if __name__ == "__main__":
    main()
