"""Cartesian impedance control of the arm's TCP (DLR paper, eq. 2) with a null-space elbow."""

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import inv, sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (BasicVector_, LeafSystem_, NumericParameterIndex,
                                       ValueProducer)
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number
from .robot_model import (RobotModel, _scalars, _sqrt, quaternion_error,
                          quaternion_from_rotation_matrix, with_base_motion)

__all__ = ["CartesianImpedanceController", "CartesianImpedanceController_",
           "CartesianImpedanceParams", "LimitedTorque", "impedance_stiffness",
           "impedance_torque", "limit_torque"]


@dataclasses.dataclass(frozen=True)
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
        for name in ("translational_stiffness", "rotational_stiffness", "damping_ratio",
                     "elbow_stiffness", "elbow_damping", "payload_kg"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)


def impedance_stiffness(params: CartesianImpedanceParams) -> np.ndarray:
    """The diagonal of K (6,): rotational then translational, as the [ω; v] rows of J."""
    return np.r_[np.full(3, params.rotational_stiffness),
                 np.full(3, params.translational_stiffness)]


def _sqrt_each(a):
    return np.sqrt(a) if a.dtype != object else np.array([sqrt(x) for x in a])


def impedance_torque(X_WT, X_WT_desired, v, J_WT, M_inv, g, tau_ff, K, damping_ratio,
                     elbow=None):
    """The law of :class:`CartesianImpedanceController`, eq. (D2) with the null-space elbow
    term of (D3); any scalar type.

    Args:
        X_WT, X_WT_desired: TCP pose and desired pose ``[qw, qx, qy, qz, x, y, z]``.
        v: q̇; J_WT: 6×nv TCP Jacobian ([ω; v] rows); M_inv: M(q)⁻¹; g: g(q).
        tau_ff: feed-forward joint torque added before the limits (the walls' τ_VE).
        K: diagonal stiffness (6,) (:func:`impedance_stiffness`); damping_ratio: ζ.
        elbow: None, or ``(J_elbow, p_elbow, p_elbow_nominal, k_elbow, d_elbow)``.

    Returns:
        τ in generalized coordinates, before the limits (:func:`limit_torque`).
    """
    X_WT, X_WT_desired = _scalars(X_WT), _scalars(X_WT_desired)
    q_d = X_WT_desired[:4]
    norm = _sqrt(q_d[0] * q_d[0] + q_d[1] * q_d[1] + q_d[2] * q_d[2] + q_d[3] * q_d[3])
    rotation = quaternion_error([c / norm for c in q_d], X_WT[:4]).tolist()
    error = np.array(rotation + [a - b for a, b in zip(X_WT_desired[4:7], X_WT[4:7])])
    JM = J_WT @ M_inv
    Lambda = inv(JM @ J_WT.T)
    D = (2.0 * damping_ratio) * _sqrt_each(K * np.diag(Lambda))
    F = K * error - D * (J_WT @ v)
    tau = g + tau_ff
    if elbow is not None:
        J_e, p_e, p_e_nominal, k_e, d_e = elbow
        y = J_e.T @ (k_e * (p_e_nominal - p_e) - d_e * (J_e @ v))
        # N y with N = I − Jᵀ Λ J M⁻¹ (dynamically consistent), without forming N.
        F = F - Lambda @ (JM @ y)
        tau = tau + y
    return J_WT.T @ F + tau


class LimitedTorque(typing.NamedTuple):
    """What :func:`limit_torque` finds."""
    u: np.ndarray
    """clip(τ, −τ_max, τ_max)."""
    limited: bool
    """Whether any joint hit its limit."""


def limit_torque(tau, limits) -> LimitedTorque:
    """τ clipped to its limits, and whether any joint hit one; any scalar type."""
    tau = np.asarray(tau)
    if tau.dtype != object:
        u = np.clip(tau, -limits, limits)
        return LimitedTorque(u, bool((np.abs(tau) > limits).any()))
    # t·0 ± lim keeps the scalar type (AutoDiffXd) of a clipped entry.
    u = np.array([t * 0.0 + lim if t > lim else (t * 0.0 - lim if t < -lim else t)
                  for t, lim in zip(tau, limits)])
    return LimitedTorque(u, any(abs(t.value()) > lim for t, lim in zip(tau, limits)))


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
            - payload_kg (optional)
            - base_motion_torque (optional)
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
        ``payload`` body at the TCP whose mass is the ``payload_kg`` input when it is
        connected, else the numeric parameter ``payload_kg``). ``base_motion_torque`` (when
        connected) is added to g(q): the arm's model on a moving base
        (:class:`~assistive_drake.base.BaseMotionTorque`).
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
            self._K = impedance_stiffness(params)
            self._elbow_on = params.elbow_stiffness > 0 or params.elbow_damping > 0
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._desired = self.DeclareVectorInputPort(name="X_WT_desired", size=7)
            self._feedforward = self.DeclareVectorInputPort(name="feedforward_torque", size=n)
            self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
            self._base_torque = self.DeclareVectorInputPort(name="base_motion_torque", size=n)
            self._payload_index = self.DeclareNumericParameter(
                model_vector=BasicVector_[T]([params.payload_kg]))
            # The law once per distinct inputs: both outputs read it.
            self._law = self.DeclareCacheEntry(
                description="impedance_torque",
                value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                             calc=self._calc_law),
                prerequisites_of_calc={
                    self.input_port_ticket(port.get_index()) for port in
                    (self._state, self._desired, self._feedforward, self._payload,
                     self._base_torque)}
                | {self.numeric_parameter_ticket(NumericParameterIndex(self._payload_index))})
            self._actuation = self.DeclareVectorOutputPort(
                name="actuation", size=n, calc=self._calc_actuation,
                prerequisites_of_calc={self._law.ticket()})
            self._limited = self.DeclareVectorOutputPort(
                name="torque_limited", size=1, calc=self._calc_limited,
                prerequisites_of_calc={self._law.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, other._q_nominal,
                            converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_X_WT_desired(self):
            return self._desired

        def get_input_port_feedforward_torque(self):
            return self._feedforward

        def get_input_port_payload_kg(self):
            return self._payload

        def get_input_port_base_motion_torque(self):
            return self._base_torque

        def get_output_port_actuation(self):
            return self._actuation

        def get_output_port_torque_limited(self):
            return self._limited

        def set_payload_mass(self, context, mass: float) -> None:
            """Sets the mass carried at the TCP (e.g. the grasped bottle) when the
            ``payload_kg`` input is not connected."""
            context.get_mutable_numeric_parameter(self._payload_index).SetAtIndex(0, mass)

        def _payload_mass(self, context):
            if self._payload.HasValue(context):
                return self._payload.Eval(context)[0]
            return context.get_numeric_parameter(self._payload_index).GetAtIndex(0)

        def _calc_law(self, context, value):
            robot = self._robot
            k = robot.kinematics(self._state.Eval(context), self._payload_mass(context),
                                 dynamics=True, elbow=self._elbow_on)
            k = with_base_motion(k, self._base_torque, context)
            X_WT = np.concatenate([quaternion_from_rotation_matrix(k.R_WT), k.p_WT])
            p = self._params
            elbow = ((k.J_elbow, k.p_elbow, self._p_elbow_nominal, p.elbow_stiffness,
                      p.elbow_damping) if self._elbow_on else None)
            tau = impedance_torque(X_WT, self._desired.Eval(context), k.v, k.J_WT, k.M_inv,
                                   k.g, robot.Bt.T @ self._feedforward.Eval(context), self._K,
                                   p.damping_ratio, elbow)
            value.set_value(limit_torque(robot.generalized_to_actuation(tau),
                                         robot.effort_limits))

        def _calc_actuation(self, context, output):
            output.SetFromVector(self._law.Eval(context).u)

        def _calc_limited(self, context, output):
            output.SetFromVector([1.0 if self._law.Eval(context).limited else 0.0])

    return Impl


CartesianImpedanceController = CartesianImpedanceController_[None]
