"""Generalized-momentum observer of the external joint torques (Haddadin et al. 2008)."""

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import ScenarioError, check_number
from .robot_model import RobotModel, with_base_motion

__all__ = ["MomentumObserver", "MomentumObserver_", "MomentumObserverParams",
           "observer_initial_state", "observer_step"]


@dataclasses.dataclass(frozen=True)
class MomentumObserverParams:
    gain: float = 150.0
    """K_O, 1/s: r follows τ_ext with time constant 1/K_O (needs K_O·period < 1)."""
    period: float = 0.001
    """Update period (s): the 1 kHz control kernel."""
    payload_kg: float = 0.0
    """Mass carried at the TCP that the model includes (else it reads as external), while
    the ``payload_kg`` input is not connected."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)
        check_number(where, f"{key}.payload_kg", self.payload_kg, low=0.0)
        if self.gain * self.period >= 1.0:
            raise ScenarioError(f"{where}: {key}.gain: expected gain·period < 1 for a stable "
                                f"discrete observer, got {self.gain * self.period:g}")


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def observer_initial_state(M, v) -> np.ndarray:
    """``[s, r, started]`` at initialization: s = p = M q̇, r = 0, not started (the first
    update starts the observer on the momentum it then measures)."""
    p = M @ v
    return np.concatenate([p, p * 0.0, [p[0] * 0.0]])


def observer_step(state, M, v, tau_m, joint_damping, Mdot_v, Cv, g, gain, period):
    """The law of :class:`MomentumObserver`, one period h; any scalar type.

    Args:
        state: ``[s (n), r (n), started]``.
        M, v: M(q) and q̇ at the current sample; p = M q̇.
        tau_m: the joint torque applied over the period that just ended (generalized).
        joint_damping: the joints' viscous damping B (n,).
        Mdot_v, Cv: Ṁq̇ and C(q, q̇)q̇ (so Cᵀq̇ = Ṁq̇ − Cq̇); g: g(q).
        gain: K_O; period: h.

    Returns:
        The next state: not started → ``[p, 0, 1]``; else
        s⁺ = s + h (τ_m − B q̇ + Cᵀq̇ − g + r), r⁺ = K_O (p − s⁺).
    """
    n = len(v)
    p = M @ v
    s, r, started = state[:n], state[n:2 * n], state[2 * n]
    if _value(started) == 0.0:
        return np.concatenate([p, p * 0.0, [started * 0.0 + 1.0]])
    s_next = s + period * (tau_m - joint_damping * v + (Mdot_v - Cv) - g + r)
    return np.concatenate([s_next, gain * (p - s_next), [started]])


@TemplateSystem.define("MomentumObserver_", T_list=[float, AutoDiffXd])
def MomentumObserver_(T):

    class Impl(LeafSystem_[T]):
        """Estimates the external joint torques from the generalized momentum.

        .. pydrake_system::

            name: MomentumObserver
            input_ports:
            - estimated_state
            - actuation
            - payload_kg (optional)
            - base_motion_torque (optional)
            output_ports:
            - external_torque

        With p = M(q) q̇ and the robot's dynamics M q̈ + C q̇ + g = τ_m − B q̇ + τ_ext (B the
        joints' viscous damping), ṗ = τ_m − B q̇ + Cᵀq̇ − g + τ_ext, so (DESIGN §5.1;
        Haddadin, Albu-Schäffer, De Luca, Hirzinger, IROS 2008)::

            r = K_O ( p(t) − p(0) − ∫₀ᵗ (τ_m − B q̇ + Cᵀ(q, q̇) q̇ − g(q) + r) ds )

        is a first-order filter of τ_ext: ṙ = K_O (τ_ext − r). Discretised at the kernel
        period h, each update integrates the period that just ended::

            s_k = s_{k−1} + h (τ_m,k − B q̇_k + Cᵀq̇_k − g(q_k) + r_{k−1}),   r_k = K_O (p_k − s_k)

        The first update after initialization only starts it: s_0 = p_0, r_0 = 0 (there is
        no period before it to integrate). Cᵀq̇ = Ṁq̇ − Cq̇, with Ṁq̇ from a difference of M along
        q̇ (:meth:`RobotModel.mass_matrix_rate_times_v`). The output is the state r (1 kHz).

        ``actuation`` must be the torque the joints actually received over the period that
        just ended: connect the plant's ``get_net_actuation_output_port(arm)`` (a discrete
        plant's sampled output: what it applied in the step that led to the current state),
        not the controller's output (that is the torque for the *next* period, before the
        plant's own limits). With a plant whose output ports are not sampled, the net
        actuation is the next period's torque: hold it one period (a ``ZeroOrderHold``, as
        the station's arm driver does).

        The model includes the payload at the TCP: the ``payload_kg`` input when it is
        connected (the grasped bottle's mass), else ``params.payload_kg``, so a held object
        does not read as an external torque; ``base_motion_torque`` (when connected) is
        added to g(q): the arm's model on a moving base
        (:class:`~assistive_drake.base.BaseMotionTorque`).
        """

        def _construct(self, controller_plant: MultibodyPlant, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params or MomentumObserverParams()
            self._plant_float, self._params = controller_plant, params
            self._robot = RobotModel(controller_plant, T, tcp_frame="tcp"
                                     if controller_plant.HasFrameNamed("tcp") else "flange")
            n = self._robot.nq
            self._n = n
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._actuation = self.DeclareVectorInputPort(name="actuation", size=n)
            self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
            self._base_torque = self.DeclareVectorInputPort(name="base_motion_torque", size=n)
            # [s; r; started]: one group (Linearize needs that).
            self._index = self.DeclareDiscreteState(num_state_variables=2 * n + 1)
            self._external = self.DeclareVectorOutputPort(
                name="external_torque", size=n, calc=self._calc_external,
                prerequisites_of_calc={self.xd_ticket()})
            self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_actuation(self):
            return self._actuation

        def get_input_port_payload_kg(self):
            return self._payload

        def get_input_port_base_motion_torque(self):
            return self._base_torque

        def get_output_port_external_torque(self):
            return self._external

        def _calc_external(self, context, output):
            output.SetFromVector(
                context.get_discrete_state(self._index).CopyToVector()[self._n:2 * self._n])

        def _payload_mass(self, context):
            if self._payload.HasValue(context):
                return self._payload.Eval(context)[0]
            return self._params.payload_kg

        def _kinematics(self, context, mass_rate):
            return with_base_motion(self._robot.kinematics(
                self._state.Eval(context), self._payload_mass(context), dynamics=True,
                mass_rate=mass_rate), self._base_torque, context)

        def _initialize(self, context, discrete_state):
            k = self._kinematics(context, mass_rate=False)
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                observer_initial_state(k.M, k.v))

        def _update(self, context, discrete_state):
            robot = self._robot
            k = self._kinematics(context, mass_rate=True)
            tau_m = robot.Bt.T @ self._actuation.Eval(context)  # actuation → generalized
            discrete_state.get_mutable_vector(self._index).SetFromVector(observer_step(
                context.get_discrete_state(self._index).CopyToVector(), k.M, k.v, tau_m,
                robot.joint_damping, k.Mdot_v, k.Cv, k.g, self._params.gain,
                self._params.period))

    return Impl


MomentumObserver = MomentumObserver_[None]
