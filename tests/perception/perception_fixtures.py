"""Shared helpers of the perception tests: the articulated user before a stereo rig."""

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.perception.camera import StereoRigParams, add_rgb_camera
from assistive_drake.robot_plant import make_parser

#: The rig of the face_tracking scenario: 20 cm baseline, ~1 m before the user's forehead.
RIG = StereoRigParams(center=[-0.12, 0.0, 1.45], look_at=[0.93, 0.0, 1.22], baseline=0.2,
                      width=320, height=240, fov_y_deg=30.0)
#: The seat of the workcell: the user at x = 0.95 facing −x.
X_W_SEAT = RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.95, 0.0, 0.0])


@dataclasses.dataclass
class FaceScene:
    diagram: object
    plant: object
    user: object
    sensors: tuple
    cameras: tuple
    context: object

    def set_head(self, q_head, q_arm=(0.0, 0.0)):
        """Head slides (x, y, z in the seat frame: +x toward the cameras) and right arm."""
        self.plant.SetPositions(self.plant.GetMyMutableContextFromRoot(self.context),
                                self.user, np.r_[q_head, q_arm])

    def images(self):
        return tuple(s.color_image_output_port().Eval(s.GetMyContextFromRoot(self.context))
                     for s in self.sensors)

    def frame(self, name) -> np.ndarray:
        plant = self.plant
        return plant.CalcPointsPositions(
            plant.GetMyContextFromRoot(self.context), plant.GetFrameByName(name, self.user),
            np.zeros(3), plant.world_frame()).ravel()


def face_scene(rig: StereoRigParams = RIG) -> FaceScene:
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    (user,) = make_parser(plant).AddModels(
        url="package://assistive_drake/seated_user_articulated.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("user_body"), X_W_SEAT)
    plant.Finalize()
    left, right = rig.cameras()
    sensors = (add_rgb_camera(builder, scene_graph, left, "left_camera"),
               add_rgb_camera(builder, scene_graph, right, "right_camera"))
    diagram = builder.Build()
    return FaceScene(diagram, plant, user, sensors, (left, right),
                     diagram.CreateDefaultContext())


class FrameRunner:
    """Feeds frames to a fixed-rate system alone: ``feed(t, **inputs)`` fixes the inputs and
    runs the system's periodic update at t (its initialization events with the first frame).
    """

    def __init__(self, system):
        from pydrake.systems.analysis import Simulator
        self.system = system
        self.simulator = Simulator(system)
        self.context = self.simulator.get_mutable_context()
        self._started = False

    def feed(self, t, **inputs):
        for name, value in inputs.items():
            getattr(self.system, f"get_input_port_{name}")().FixValue(self.context, value)
        if not self._started:
            self.context.SetTime(t)
            self.simulator.Initialize()
            self._started = True
        self.simulator.AdvanceTo(t + 1e-6)

    def output(self, name):
        return getattr(self.system, f"get_output_port_{name}")().Eval(self.context).copy()
