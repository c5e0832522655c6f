"""The torque an arm needs because the base it rides on moves: the arm's model on a mobile base."""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import cos, sin
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..control.robot_model import RobotModel

__all__ = ["BaseMotionTorque", "BaseMotionTorque_", "BASE_STATE_SIZE"]

BASE_STATE_SIZE = 10
"""The planar base's state: [x, y, θ, φ_L, φ_R, ẋ, ẏ, θ̇, φ̇_L, φ̇_R]
(``mobile_base_planar.sdf``)."""


@TemplateSystem.define("BaseMotionTorque_", T_list=[float, AutoDiffXd])
def BaseMotionTorque_(T):

    class Impl(LeafSystem_[T]):
        """The generalized torque the arm's joints need because the base under them moves.

        .. pydrake_system::

            name: BaseMotionTorque
            input_ports:
            - arm_state
            - base_state
            - payload_kg (optional)
            output_ports:
            - torque

        An arm's controller plant is fixed in the base's frame B (the kernel's world). When
        the base accelerates or turns, B is not an inertial frame: the arm's equations in B
        gain the coupling to the base's motion. With the arm mounted on a planar joint
        (x, y, yaw) at B's origin (``make_robot_plant(..., planar_base=True)``), the base's
        generalized velocity v_B = (v_x, v_y, ω) and acceleration v̇_B in B, the arm's
        q̇_a and M, C of that plant::

            M_aa q̈_a + C_aa q̇_a + g(q_a) + τ_B = τ + τ_ext
            τ_B = [M(q) (v̇_B, 0) + C(q, (v_B, q̇_a)) (v_B, q̇_a)]_a − [C(q, (0, q̇_a)) (0, q̇_a)]_a

        (inverse dynamics of that plant twice; the first term is the base's acceleration
        (linear: m J_comᵀ a_B; yaw: the Euler torque), the rest its centrifugal and Coriolis
        coupling). The impedance's compensation and the observer's model add τ_B to g(q), so
        a turning, braking base is not an external torque on the arm.

        ``base_state`` is the planar base's state (x, y, θ of its chassis in world, then the
        wheels; ẋ, ẏ, θ̇ in world). v_B is its velocity in B; v̇_B the backward difference of
        that velocity over the last period h (the state keeps the previous world velocity):
        the acceleration the plant applied in the step that led to the current state, one
        step old, and no algebraic loop (the plant's own acceleration output feeds through
        from the actuation this system's user computes).

        Args:
            robot_plant: the arm's controller plant with ``planar_base=True`` (the joint
                ``moving_base`` first, then the arm's joints in the kernel's order).
            period: the plant's step h, s.
        """

        def _construct(self, robot_plant: MultibodyPlant, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not period > 0:
                raise ValueError(f"BaseMotionTorque: period must be > 0 s, got {period}")
            self._plant_float, self._period = robot_plant, float(period)
            joint = robot_plant.GetJointByName("moving_base")
            if joint.position_start() != 0 or joint.velocity_start() != 0:
                raise ValueError("BaseMotionTorque: the planar joint moving_base must come "
                                 "first in the plant's state")
            tcp = "tcp" if robot_plant.HasFrameNamed("tcp") else "flange"
            self._robot = RobotModel(robot_plant, T, tcp_frame=tcp)
            self._forces = MultibodyForces_[T](self._robot.plant)
            n = self._n = robot_plant.num_velocities() - 3
            self._arm_state = self.DeclareVectorInputPort(name="arm_state", size=2 * n)
            self._base_state = self.DeclareVectorInputPort(name="base_state",
                                                           size=BASE_STATE_SIZE)
            self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
            # The base's previous world velocity [ẋ, ẏ, θ̇].
            self._index = self.DeclareDiscreteState(num_state_variables=3)
            self._torque = self.DeclareVectorOutputPort(
                name="torque", size=n, calc=self._calc_torque,
                prerequisites_of_calc={self.all_input_ports_ticket(), self.xd_ticket()})
            self.DeclareInitializationDiscreteUpdateEvent(update=self._remember)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period, offset_sec=0.0,
                                                    update=self._remember)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._period, converter=converter)

        def get_input_port_arm_state(self):
            return self._arm_state

        def get_input_port_base_state(self):
            return self._base_state

        def get_input_port_payload_kg(self):
            return self._payload

        def get_output_port_torque(self):
            return self._torque

        def _remember(self, context, discrete_state):
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                self._base_state.Eval(context)[5:8])

        def base_motion(self, context):
            """(v_B, v̇_B): the base's [v_x, v_y, ω] and its rate in its own frame B."""
            base = self._base_state.Eval(context)
            theta, velocity = base[2], base[5:8]
            rate = (velocity - context.get_discrete_state(self._index).CopyToVector()) \
                / self._period
            c, s = cos(theta), sin(theta)

            def in_base(w):  # world (x, y, yaw) → B's axes (yaw is the same)
                return np.array([c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]])
            return in_base(velocity), in_base(rate)

        def _calc_torque(self, context, output):
            robot, n = self._robot, self._n
            x = self._arm_state.Eval(context)
            if self._payload.HasValue(context):
                robot.set_payload_mass(self._payload.Eval(context)[0])
            v_B, a_B = self.base_motion(context)
            zero3 = v_B * 0.0
            robot.plant.SetPositions(robot.context, np.concatenate([zero3, x[:n]]))
            robot.plant.SetVelocities(robot.context, np.concatenate([v_B, x[n:]]))
            moving = robot.plant.CalcInverseDynamics(
                robot.context, np.concatenate([a_B, np.zeros(n) * zero3[0]]), self._forces)
            robot.plant.SetVelocities(robot.context, np.concatenate([zero3, x[n:]]))
            still = robot.plant.CalcInverseDynamics(
                robot.context, np.concatenate([zero3, np.zeros(n) * zero3[0]]), self._forces)
            output.SetFromVector((moving - still)[3:])

    return Impl


BaseMotionTorque = BaseMotionTorque_[None]
