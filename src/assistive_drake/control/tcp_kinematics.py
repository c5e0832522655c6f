"""The TCP's pose and spatial velocity from the arm's state."""

import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from .robot_model import RobotModel, quaternion_from_rotation_matrix

__all__ = ["TcpKinematics", "TcpKinematics_", "TcpMotion", "tcp_pose_and_velocity"]


class TcpMotion(typing.NamedTuple):
    """What :func:`tcp_pose_and_velocity` finds."""
    X_WT: np.ndarray
    """The pose ``[qw, qx, qy, qz, x, y, z]`` (qw ≥ 0)."""
    V_WT: np.ndarray
    """The spatial velocity ``J q̇ = [ω; v]``, world frame."""


def tcp_pose_and_velocity(R_WT, p_WT, J_WT, v) -> TcpMotion:
    """The law of :class:`TcpKinematics` (any scalar type).

    Args:
        R_WT: 3×3 rotation of the TCP in world; p_WT: its position.
        J_WT: 6×nv spatial-velocity Jacobian of the TCP origin (rows [ω; v], world).
        v: the joint velocities q̇.

    Returns:
        :class:`TcpMotion` (X_WT, V_WT).
    """
    X_WT = np.concatenate([quaternion_from_rotation_matrix(R_WT), p_WT])
    return TcpMotion(X_WT, J_WT @ v)


@TemplateSystem.define("TcpKinematics_", T_list=[float, AutoDiffXd])
def TcpKinematics_(T):

    class Impl(LeafSystem_[T]):
        """Forward kinematics of the TCP from the controller plant.

        .. pydrake_system::

            name: TcpKinematics
            input_ports:
            - estimated_state
            output_ports:
            - X_WT
            - V_WT

        ``X_WT`` = [qw, qx, qy, qz, x, y, z] of the TCP in world, ``V_WT`` = J q̇ = [ω; v].
        """

        def _construct(self, controller_plant: MultibodyPlant, tcp_frame: str = "tcp",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._plant_float, self._tcp_frame = controller_plant, tcp_frame
            self._robot = RobotModel(controller_plant, T, tcp_frame)
            n = self._robot.nq
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            # Both outputs from one evaluation of the law per state.
            self._law = self.DeclareCacheEntry(
                description="tcp_pose_and_velocity",
                value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                             calc=self._calc_law),
                prerequisites_of_calc={self.input_port_ticket(self._state.get_index())})
            self._pose = self.DeclareVectorOutputPort(
                name="X_WT", size=7, calc=self._calc_pose,
                prerequisites_of_calc={self._law.ticket()})
            self._velocity = self.DeclareVectorOutputPort(
                name="V_WT", size=6, calc=self._calc_velocity,
                prerequisites_of_calc={self._law.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._tcp_frame, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_output_port_X_WT(self):
            return self._pose

        def get_output_port_V_WT(self):
            return self._velocity

        def _calc_law(self, context, value):
            k = self._robot.kinematics(self._state.Eval(context))
            value.set_value(tcp_pose_and_velocity(k.R_WT, k.p_WT, k.J_WT, k.v))

        def _calc_pose(self, context, output):
            output.SetFromVector(self._law.Eval(context).X_WT)

        def _calc_velocity(self, context, output):
            output.SetFromVector(self._law.Eval(context).V_WT)

    return Impl


TcpKinematics = TcpKinematics_[None]
