"""What the benchmarks share: JSON lines, timing a simulation, the plant-alone baseline."""

import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.station import add_station, make_robot_plant


def emit(**fields):
    print(json.dumps(fields), flush=True)


def run(diagram, context, duration):
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return time.perf_counter() - start


def plant_alone(scenario, start_arm_positions=None):
    """The station with constant actuation: the gravity torques of the initial pose.

    ``start_arm_positions(station)``, if given, returns the arm's start posture (set as the
    plant's default before the torques are computed).
    """
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    if start_arm_positions is not None:
        station.plant.SetDefaultPositions(station.arm, start_arm_positions(station))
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
