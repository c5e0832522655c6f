"""The ground-truth world position of a plant frame (what a perfect sensor would report)."""

from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import BasicVector, LeafSystem

from ..pose import pose_vector

__all__ = ["FramePosition"]


class FramePosition(LeafSystem):
    """World position and pose of one frame of the scene's plant, from its body poses.

    .. pydrake_system::

        name: FramePosition
        input_ports:
        - body_poses
        output_ports:
        - p_WF
        - X_WF

    ``p_WF`` = X_WB(body) · p_BF with F's fixed pose in its body B; ``X_WF`` is the pose as
    [qw, qx, qy, qz, x, y, z]. Connect ``body_poses`` to the plant's ``body_poses`` output.
    Used as the ground truth that perception replaces (the ``mouth`` frame, a marker).
    """

    def __init__(self, plant: MultibodyPlant, frame: Frame):
        super().__init__()
        self._body_index = int(frame.body().index())
        self._X_BF = frame.GetFixedPoseInBodyFrame()
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=Value([RigidTransform()]))
        self._position = self.DeclareVectorOutputPort(name="p_WF", size=3,
                                                      calc=self._calc_position)
        self._pose = self.DeclareVectorOutputPort(name="X_WF", size=7, calc=self._calc_pose)

    def get_input_port_body_poses(self):
        return self._poses

    def get_output_port_p_WF(self):
        return self._position

    def get_output_port_X_WF(self):
        return self._pose

    def _X_WF(self, context) -> RigidTransform:
        return self._poses.Eval(context)[self._body_index].multiply(self._X_BF)

    def _calc_position(self, context, output: BasicVector):
        output.SetFromVector(self._X_WF(context).translation())

    def _calc_pose(self, context, output: BasicVector):
        output.SetFromVector(pose_vector(self._X_WF(context)))
