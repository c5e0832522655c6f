"""The drinking scene has a floor: a bottle that falls off the table lands on it."""

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.resources import models_dir
from assistive_drake.robot_plant import make_parser


def test_a_bottle_off_the_table_lands_on_the_floor():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    ProcessModelDirectives(LoadModelDirectives(str(models_dir() / "drinking.dmd.yaml")),
                           plant, make_parser(plant))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for name in ("arm7", "hand5"):
        instance = plant.GetModelInstanceByName(name)
        plant.get_actuation_input_port(instance).FixValue(
            plant_context, np.zeros(plant.num_actuated_dofs(instance)))
    bottle = plant.GetBodyByName("bottle_link")
    plant.SetFreeBodyPose(plant_context, bottle, RigidTransform([0.0, 1.2, 0.5]))  # off the table
    Simulator(diagram, context).AdvanceTo(1.5)
    z = bottle.EvalPoseInWorld(plant_context).translation()[2]
    assert -0.005 < z < 0.05                    # standing or lying on the floor (z = 0)
    speed = np.linalg.norm(bottle.EvalSpatialVelocityInWorld(plant_context).translational())
    assert speed < 0.05
