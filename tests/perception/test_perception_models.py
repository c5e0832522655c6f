"""The models the perception scenes add: the articulated seated user (movable head and right
arm, PD-actuated) parses strictly and moves as documented."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.resources import package_xml
from pydrake.multibody.parsing import Parser


def load(name):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.001)
    parser = Parser(plant)
    parser.SetStrictParsing()
    parser.package_map().AddPackageXml(str(package_xml()))
    (model,) = parser.AddModels(url=f"package://assistive_drake/{name}")
    return builder, plant, model


@pytest.fixture(scope="module")
def user():
    builder, plant, model = load("seated_user_articulated.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("user_body"), RigidTransform())
    plant.Finalize()
    return plant, model


def test_joints_are_pd_actuated(user):
    plant, model = user
    names = [plant.get_joint(j).name() for j in plant.GetJointIndices(model)
             if plant.get_joint(j).num_velocities() == 1]
    assert names == ["head_x", "head_y", "head_z", "right_shoulder", "right_elbow"]
    for index in plant.GetJointActuatorIndices(model):
        assert plant.get_joint_actuator(index).has_controller()
    assert plant.num_positions(model) == 5
    assert 74.0 < sum(plant.get_body(b).default_mass() for b in plant.GetBodyIndices(model)) < 76


def test_head_slides_carry_the_face_frames(user):
    plant, model = user
    context = plant.CreateDefaultContext()

    def p(name):
        return plant.CalcPointsPositions(context, plant.GetFrameByName(name, model),
                                         np.zeros(3), plant.world_frame()).ravel()

    mouth0, forehead0 = p("mouth"), p("forehead")
    np.testing.assert_allclose(mouth0, [0.02 + np.sqrt(0.1**2 - 0.04**2), 0.0, 1.16])
    np.testing.assert_allclose(forehead0, [0.02 + np.sqrt(0.1**2 - 0.05**2), 0.0, 1.25])
    plant.SetPositions(context, model, [0.1, -0.05, 0.02, 0.0, 0.0])
    np.testing.assert_allclose(p("mouth") - mouth0, [0.1, -0.05, 0.02], atol=1e-12)
    np.testing.assert_allclose(p("forehead") - forehead0, [0.1, -0.05, 0.02], atol=1e-12)


def test_raised_arm_puts_the_wrist_above_the_shoulder(user):
    plant, model = user
    context = plant.CreateDefaultContext()

    def z(name):
        return plant.CalcPointsPositions(context, plant.GetFrameByName(f"keypoint_{name}",
                                                                        model),
                                         np.zeros(3), plant.world_frame())[2, 0]

    assert z("right_wrist") < z("right_elbow") + 1e-9 < z("right_shoulder")
    plant.SetPositions(context, model, [0, 0, 0, 1.5, 0.0])
    assert z("right_wrist") > z("right_shoulder") + 0.2
    assert z("right_wrist") > z("right_elbow")
