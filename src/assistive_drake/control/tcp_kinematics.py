"""The TCP's pose and spatial velocity from the arm's state."""

from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .robot_model import RobotModel, pose_vector

__all__ = ["TcpKinematics", "TcpKinematics_"]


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
            self._pose = self.DeclareVectorOutputPort(name="X_WT", size=7,
                                                      calc=self._calc_pose)
            self._velocity = self.DeclareVectorOutputPort(name="V_WT", size=6,
                                                          calc=self._calc_velocity)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._tcp_frame, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_output_port_X_WT(self):
            return self._pose

        def get_output_port_V_WT(self):
            return self._velocity

        def _calc_pose(self, context, output):
            self._robot.set_state(self._state.Eval(context))
            output.SetFromVector(pose_vector(self._robot.X_WT()))

        def _calc_velocity(self, context, output):
            x = self._state.Eval(context)
            self._robot.set_state(x)
            output.SetFromVector(self._robot.J_WT() @ x[self._robot.nq:])

    return Impl


TcpKinematics = TcpKinematics_[None]
