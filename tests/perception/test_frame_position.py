"""FramePosition: the world position and pose of a plant frame from the body poses."""

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.perception import FramePosition
from assistive_drake.robot_plant import make_parser


def test_mouth_frame_of_the_moving_head():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    (user,) = make_parser(plant).AddModels(
        url="package://assistive_drake/seated_user_articulated.sdf")
    X = RigidTransform(RollPitchYaw(0, 0, np.pi), [0.95, 0, 0])
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("user_body"), X)
    plant.Finalize()
    mouth = plant.GetFrameByName("mouth")
    system = builder.AddSystem(FramePosition(plant, mouth))
    builder.Connect(plant.get_body_poses_output_port(), system.get_input_port_body_poses())
    assert system.get_output_port_p_WF().size() == 3 and system.get_output_port_X_WF().size() == 7
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, user, [0.05, -0.02, 0.01, 0.0, 0.0])
    expected = mouth.CalcPoseInWorld(plant_context)
    sub = system.GetMyContextFromRoot(context)
    np.testing.assert_allclose(system.get_output_port_p_WF().Eval(sub), expected.translation(),
                               atol=1e-12)
    # Seat rotated 180°: the slide +x moves the mouth toward world −x.
    np.testing.assert_allclose(expected.translation(),
                               [0.95 - 0.02 - np.sqrt(0.0084) - 0.05, 0.02, 1.17], atol=1e-12)
    pose = system.get_output_port_X_WF().Eval(sub)
    np.testing.assert_allclose(abs(pose[:4] @ expected.rotation().ToQuaternion().wxyz()), 1.0,
                               atol=1e-12)
