"""Cartesian impedance control of the arm's TCP (DLR paper, eq. 2) with a null-space elbow."""

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import inv, sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .robot_model import RobotModel, quaternion_error

__all__ = ["CartesianImpedanceController", "CartesianImpedanceController_",
           "CartesianImpedanceParams"]


@dataclasses.dataclass
class CartesianImpedanceParams:
    translational_stiffness: float = 800.0
    """K of the TCP position, N/m (same on x, y, z)."""
    rotational_stiffness: float = 40.0
    """K of the TCP orientation, N·m/rad."""
    damping_ratio: float = 0.7
    """ζ: D_i = 2ζ·sqrt(K_i·Λ_ii(q)), Λ the task-space inertia at the current q."""
    elbow_stiffness: float = 100.0
    """Null-space spring pulling the elbow toward its nominal position, N/m."""
    elbow_damping: float = 10.0
    """Null-space damper on the elbow's velocity, N·s/m."""
    payload_kg: float = 0.0
    """Default mass carried at the TCP (a context parameter: set it when a grasp holds)."""
    tcp_frame: str = "tcp"
    elbow_frame: str = "link3"
    """DH frame 3 of arm7 sits at the elbow (where joint 4's axis crosses the arm)."""

    def check(self, where: str, key: str) -> None:
        from ..validation import check_number
        for name in ("translational_stiffness", "rotational_stiffness", "damping_ratio",
                     "elbow_stiffness", "elbow_damping", "payload_kg"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)


@TemplateSystem.define("CartesianImpedanceController_", T_list=[float, AutoDiffXd])
def CartesianImpedanceController_(T):

    class Impl(LeafSystem_[T]):
        """Cartesian impedance control of the TCP with gravity compensation (eq. D2).

        .. pydrake_system::

            name: CartesianImpedanceController
            input_ports:
            - estimated_state
            - X_WT_desired
            - feedforward_torque
            output_ports:
            - actuation
            - torque_limited

        With the TCP pose error x̃ = (rotation vector of R_d Rᵀ, p_d − p) and the TCP spatial
        velocity V = J q̇ (both [ω; v], world frame), Vogel et al. (IJRR 2015) eq. (2) plus the
        null-space elbow term of eq. (3)::

            F     = K x̃ − D V,                     D_ii = 2ζ·sqrt(K_ii Λ_ii(q))
            τ     = Jᵀ F + g(q) + N J_eᵀ f_e + τ_ff
            f_e   = K_e (p_e* − p_e) − D_e v_e      (elbow point e, nominal p_e*)
            N     = I − Jᵀ Λ J M⁻¹,  Λ = (J M⁻¹ Jᵀ)⁻¹   (dynamically consistent)
            u     = clip(τ, −τ_max, τ_max)

        τ_ff is added before the limits (the virtual walls' τ_VE, eq. 3). g(q), M, J come
        from the controller's own plant (the arm with the hand welded as one body and a
        ``payload`` body at the TCP whose mass is the numeric parameter ``payload_kg``).
        ``torque_limited`` is 1 when any joint hit its limit. The output is direct
        feedthrough: inside the 1 ms discrete plant it is evaluated at 1 kHz.

        Args:
            controller_plant: finalized float plant (``make_robot_plant(station,
                hand_joints=False, payload_frame="tcp")``).
            params: :class:`CartesianImpedanceParams`.
            q_nominal: joint positions whose elbow position is the null-space target.
        """

        def _construct(self, controller_plant: MultibodyPlant, params=None, q_nominal=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params or CartesianImpedanceParams()
            self._plant_float, self._params = controller_plant, params
            self._robot = RobotModel(controller_plant, T, params.tcp_frame, params.elbow_frame)
            n = self._robot.nq
            q_nominal = np.zeros(n) if q_nominal is None else np.asarray(q_nominal, float)
            if q_nominal.shape != (n,) or not np.all(np.isfinite(q_nominal)):
                raise ValueError(f"CartesianImpedanceController: q_nominal must be {n} "
                                 f"finite joint positions")
            self._q_nominal = q_nominal
            nominal = RobotModel(controller_plant, float, params.tcp_frame, params.elbow_frame)
            nominal.set_state(np.r_[q_nominal, np.zeros(n)])
            self._p_elbow_nominal = nominal.elbow.CalcPoseInWorld(
                nominal.context).translation()
            self._K = np.r_[np.full(3, params.rotational_stiffness),
                            np.full(3, params.translational_stiffness)]
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._desired = self.DeclareVectorInputPort(name="X_WT_desired", size=7)
            self._feedforward = self.DeclareVectorInputPort(name="feedforward_torque", size=n)
            self._payload_index = self.DeclareNumericParameter(
                model_vector=BasicVector_[T]([params.payload_kg]))
            self._actuation = self.DeclareVectorOutputPort(
                name="actuation", size=n, calc=self._calc_actuation)
            self._limited = self.DeclareVectorOutputPort(
                name="torque_limited", size=1, calc=self._calc_limited)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, other._q_nominal,
                            converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_X_WT_desired(self):
            return self._desired

        def get_input_port_feedforward_torque(self):
            return self._feedforward

        def get_output_port_actuation(self):
            return self._actuation

        def get_output_port_torque_limited(self):
            return self._limited

        def set_payload_mass(self, context, mass: float) -> None:
            """Sets the mass carried at the TCP (e.g. the grasped bottle)."""
            context.get_mutable_numeric_parameter(self._payload_index).SetAtIndex(0, mass)

        def _torque(self, context) -> np.ndarray:
            robot = self._robot
            x = self._state.Eval(context)
            n = robot.nq
            v = x[n:]
            robot.set_state(x)
            robot.set_payload_mass(context.get_numeric_parameter(self._payload_index)[0])
            X = robot.X_WT()
            desired = self._desired.Eval(context)
            q_d = desired[:4] / sqrt(desired[:4] @ desired[:4])
            error = np.concatenate([quaternion_error(q_d, X.rotation().ToQuaternion().wxyz()),
                                    desired[4:7] - X.translation()])
            J = robot.J_WT()
            M = robot.mass_matrix()
            M_inv = inv(M)
            Lambda = inv(J @ M_inv @ J.T)
            D = np.array([2.0 * self._params.damping_ratio * sqrt(self._K[i] * Lambda[i, i])
                          for i in range(6)])
            F = self._K * error - D * (J @ v)
            tau = J.T @ F + robot.gravity() + self._feedforward.Eval(context)
            if self._params.elbow_stiffness > 0 or self._params.elbow_damping > 0:
                Je = robot.Jv_point(robot.elbow)
                p_e = robot.elbow.CalcPoseInWorld(robot.context).translation()
                f_e = (self._params.elbow_stiffness * (self._p_elbow_nominal - p_e)
                       - self._params.elbow_damping * (Je @ v))
                N = np.eye(n) - J.T @ Lambda @ J @ M_inv
                tau = tau + N @ (Je.T @ f_e)
            return robot.generalized_to_actuation(tau)

        def _memo_torque(self, context):
            """_torque, computed once per distinct inputs and parameter (Drake evaluates the
            actuation twice per step: for the plant and for the observer). The law is
            stateless, so equal inputs give equal torques."""
            if T != float:
                return self._torque(context)
            key = b"".join(np.asarray(port.Eval(context)).tobytes() for port in
                           (self._state, self._desired, self._feedforward)) + \
                context.get_numeric_parameter(self._payload_index).value().tobytes()
            memo = getattr(self, "_memo", None)
            if memo is not None and memo[0] == key:
                return memo[1]
            tau = self._torque(context)
            self._memo = (key, tau)
            return tau

        def _calc_actuation(self, context, output):
            tau = self._memo_torque(context)
            limits = self._robot.effort_limits
            # t·0 ± lim keeps the scalar type (AutoDiffXd) of a clipped entry.
            clipped = [t * 0.0 + lim if t > lim else (t * 0.0 - lim if t < -lim else t)
                       for t, lim in zip(tau, limits)]
            output.SetFromVector(np.array(clipped))

        def _calc_limited(self, context, output):
            tau = self._memo_torque(context)
            hit = any(abs(float(t.value() if isinstance(t, AutoDiffXd) else t)) > lim
                      for t, lim in zip(tau, self._robot.effort_limits))
            output.SetFromVector([1.0 if hit else 0.0])

    return Impl


CartesianImpedanceController = CartesianImpedanceController_[None]
