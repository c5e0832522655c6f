"""Generalized-momentum observer of the external joint torques (Haddadin et al. 2008)."""

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .robot_model import RobotModel

__all__ = ["MomentumObserver", "MomentumObserver_", "MomentumObserverParams"]


@dataclasses.dataclass
class MomentumObserverParams:
    gain: float = 150.0
    """K_O, 1/s: r follows τ_ext with time constant 1/K_O (needs K_O·period < 1)."""
    period: float = 0.001
    """Update period (s): the 1 kHz control kernel."""
    payload_kg: float = 0.0
    """Mass carried at the TCP that the model includes (else it reads as external)."""

    def check(self, where: str, key: str) -> None:
        from ..validation import ScenarioError, check_number
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)
        check_number(where, f"{key}.payload_kg", self.payload_kg, low=0.0)
        if self.gain * self.period >= 1.0:
            raise ScenarioError(f"{where}: {key}.gain: expected gain·period < 1 for a stable "
                                f"discrete observer, got {self.gain * self.period:g}")


@TemplateSystem.define("MomentumObserver_", T_list=[float, AutoDiffXd])
def MomentumObserver_(T):

    class Impl(LeafSystem_[T]):
        """Estimates the external joint torques from the generalized momentum.

        .. pydrake_system::

            name: MomentumObserver
            input_ports:
            - estimated_state
            - actuation
            output_ports:
            - external_torque

        With p = M(q) q̇ and the robot's dynamics M q̈ + C q̇ + g = τ_m − B q̇ + τ_ext (B the
        joints' viscous damping), ṗ = τ_m − B q̇ + Cᵀq̇ − g + τ_ext, so (DESIGN §5.1)::

            r = K_O ( p(t) − p(0) − ∫₀ᵗ (τ_m − B q̇ + Cᵀ(q, q̇) q̇ − g(q) + r) ds )

        is a first-order filter of τ_ext: ṙ = K_O (τ_ext − r). Discretised at the kernel
        period h: s₀ = p(0), r_k = K_O (p_k − s_k), s_{k+1} = s_k + h (τ_m − B q̇ + Cᵀq̇ − g
        + r_k). Cᵀq̇ = Ṁq̇ − Cq̇, with Ṁq̇ from a central difference of M along q̇. The output is
        the state r (1 kHz). ``actuation`` must be the torque the joints receive (after the
        controller's limits).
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
            self._index = self.DeclareDiscreteState(2 * n)  # [s; r]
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

        def get_output_port_external_torque(self):
            return self._external

        def _calc_external(self, context, output):
            output.SetFromVector(context.get_discrete_state(self._index).CopyToVector()[self._n:])

        def _momentum(self, x):
            robot = self._robot
            robot.set_state(x)
            robot.set_payload_mass(self._params.payload_kg)
            return robot.mass_matrix() @ x[self._n:]

        def _initialize(self, context, discrete_state):
            x = self._state.Eval(context)
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                np.concatenate([self._momentum(x), x[self._n:] * 0.0]))

        def _update(self, context, discrete_state):
            robot, n, h = self._robot, self._n, self._params.period
            x = self._state.Eval(context)
            q, v = x[:n], x[n:]
            s = context.get_discrete_state(self._index).CopyToVector()[:n]
            p = self._momentum(x)
            r = self._params.gain * (p - s)
            g, Cv = robot.gravity(), robot.coriolis()
            eps = 1e-6
            robot.plant.SetPositions(robot.context, q + eps * v)
            M_plus = robot.mass_matrix()
            robot.plant.SetPositions(robot.context, q - eps * v)
            M_minus = robot.mass_matrix()
            Mdot_v = (M_plus - M_minus) @ v / (2 * eps)
            tau_m = robot.Bt.T @ self._actuation.Eval(context)  # actuation → generalized
            s_next = s + h * (tau_m - robot.joint_damping * v + (Mdot_v - Cv) - g + r)
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                np.concatenate([s_next, r]))

    return Impl


MomentumObserver = MomentumObserver_[None]
