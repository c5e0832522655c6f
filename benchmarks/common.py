"""What the benchmarks share: JSON lines, timing a simulation, the plant-alone baseline."""

import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.robot_plant import make_robot_plant
from assistive_drake.station import make_station


def emit(**fields):
    print(json.dumps(fields), flush=True)


def run(diagram, context, duration):
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return time.perf_counter() - start


def plant_alone(scenario, start_arm_positions=None):
    """The physics floor: the same station without drivers, under constant actuation (the
    gravity torques of the initial pose of arm and hand).

    ``start_arm_positions(station)``, if given, returns the arm's start posture (set as the
    plant's default before the torques are computed).
    """
    import dataclasses

    from assistive_drake.drivers import Drivers
    arm_name = scenario.drivers.model_instance("arm")
    hand_name = scenario.drivers.model_instance("hand")
    station = make_station(dataclasses.replace(scenario, drivers=Drivers()))
    plant = station.plant
    # The controller plant of arm+hand needs the roles the drivers would have named.
    station.arm = plant.GetModelInstanceByName(arm_name)
    station.hand = plant.GetModelInstanceByName(hand_name)
    if start_arm_positions is not None:
        plant.SetDefaultPositions(station.arm, start_arm_positions(station))
    robot = make_robot_plant(station)
    rc = robot.CreateDefaultContext()
    q0 = np.concatenate([plant.GetPositions(plant.CreateDefaultContext(), i)
                         for i in (station.arm, station.hand)])
    robot.SetPositions(rc, q0)
    u = robot.MakeActuationMatrix().T @ -robot.CalcGravityGeneralizedForces(rc)
    n_arm = plant.num_actuators(station.arm)
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    for name, value in ((arm_name, u[:n_arm]), (hand_name, u[n_arm:])):
        source = builder.AddNamedSystem(f"{name}_constant_actuation",
                                        ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), station.input(f"{name}.actuation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_parameters(plant.GetMyMutableContextFromRoot(context))
    return diagram, context
