"""Contact and collision detection with hysteresis, from the external joint torques."""

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import inv
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import ScenarioError, check_number
from .robot_model import RobotModel, scalar_values

__all__ = ["CollisionDetector", "CollisionDetector_", "CollisionDetectorParams",
           "detector_step"]

NONE, CONTACT, COLLISION = 0, 1, 2


@dataclasses.dataclass(frozen=True)
class CollisionDetectorParams:
    contact_threshold: list[float] = dataclasses.field(
        default_factory=lambda: [3.0, 3.0, 2.0, 2.0, 1.0, 0.5, 0.5])
    """Per-joint |τ_ext| (N·m) above which a contact is reported (level 1)."""
    collision_factor: float = 4.0
    """A collision (level 2) is |τ_ext| above this many contact thresholds."""
    release_ratio: float = 0.6
    """Hysteresis: a level is left when |τ_ext| falls below this fraction of its threshold."""
    period: float = 0.001
    tcp_frame: str = "tcp"

    def check(self, where: str, key: str) -> None:
        for i, value in enumerate(self.contact_threshold):
            check_number(where, f"{key}.contact_threshold[{i}]", value, low=0.0,
                         low_open=True)
        check_number(where, f"{key}.collision_factor", self.collision_factor, low=1.0,
                     low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)
        if not 0.0 < self.release_ratio < 1.0:
            raise ScenarioError(f"{where}: {key}.release_ratio: expected a number in (0, 1), "
                                f"got {self.release_ratio!r}")


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def detector_step(state, tau_ext, J_WT, threshold, collision_factor, release_ratio):
    """The law of :class:`CollisionDetector`, one period; any scalar type.

    Args:
        state: ``[level, d_x, d_y, d_z]``.
        tau_ext: the estimated external joint torques (the observer's r).
        J_WT: 6×nv TCP Jacobian ([ω; v] rows), for the direction of the force.
        threshold: per-joint contact thresholds; collision_factor, release_ratio: as
            :class:`CollisionDetectorParams`.

    Returns:
        The next state ``[level, d]``.
    """
    tau = np.asarray(tau_ext)
    values = scalar_values(tau)
    finite = bool(np.isfinite(values).all())
    rho = float((np.abs(values) / threshold).max()) if finite else 0.0
    level = _value(state[0])
    if not finite:  # a faulty torque estimate: stop (not retract: no direction)
        level = max(level, CONTACT)
    elif rho >= collision_factor:
        level = COLLISION
    elif level == COLLISION and rho >= release_ratio * collision_factor:
        level = COLLISION
    elif rho >= 1.0:
        level = CONTACT
    elif level >= CONTACT and rho >= release_ratio:
        level = CONTACT
    else:
        level = NONE
    direction = state[1:4]
    if level >= CONTACT and finite:
        f = (inv(J_WT @ J_WT.T) @ (J_WT @ tau))[3:]
        norm = math.sqrt(float(sum(_value(x) ** 2 for x in f)))
        if norm > 1e-9:
            direction = f / norm
    elif level == NONE:
        direction = state[1:4] * 0.0
    return np.concatenate([[state[0] * 0.0 + level], direction])


@TemplateSystem.define("CollisionDetector_", T_list=[float, AutoDiffXd])
def CollisionDetector_(T):

    class Impl(LeafSystem_[T]):
        """Severity levels of contact from the observer's torques, with hysteresis.

        .. pydrake_system::

            name: CollisionDetector
            input_ports:
            - estimated_state
            - external_torque
            output_ports:
            - collision
            - contact

        With ρ = maxᵢ |τ_ext,i| / τ_thr,i: level 1 (*contact*: the reflex stops the arm) when
        ρ ≥ 1, level 2 (*collision*: the reflex retracts) when ρ ≥ c; a level is left when ρ
        falls below ``release_ratio`` times its threshold (hysteresis). ``collision`` is the
        state ``[level, d]`` with d the unit direction of the estimated external force at the
        TCP, f = (J Jᵀ)⁻¹ J τ_ext (translational part): the way the environment pushes the
        robot, so retracting along d moves away from the contact. ``contact`` is 1 for level
        ≥ 1. A non-finite torque estimate (a sensor fault) counts as a contact: the arm
        stops. Updated at 1 kHz.
        """

        def _construct(self, controller_plant: MultibodyPlant, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params or CollisionDetectorParams()
            self._plant_float, self._params = controller_plant, params
            self._robot = RobotModel(controller_plant, T, params.tcp_frame)
            n = self._robot.nq
            if len(params.contact_threshold) != n:
                raise ValueError(f"CollisionDetector: contact_threshold needs {n} values, "
                                 f"got {len(params.contact_threshold)}")
            self._threshold = np.asarray(params.contact_threshold, dtype=float)
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._torque = self.DeclareVectorInputPort(name="external_torque", size=n)
            self._index = self.DeclareDiscreteState(num_state_variables=4)
            self._collision = self.DeclareStateOutputPort(name="collision",
                                                          state_index=self._index)
            self._contact = self.DeclareVectorOutputPort(
                name="contact", size=1, calc=self._calc_contact,
                prerequisites_of_calc={self.xd_ticket()})
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_external_torque(self):
            return self._torque

        def get_output_port_collision(self):
            return self._collision

        def get_output_port_contact(self):
            return self._contact

        def _calc_contact(self, context, output):
            level = _value(context.get_discrete_state(self._index).CopyToVector()[0])
            output.SetFromVector([1.0 if level >= CONTACT else 0.0])

        def _update(self, context, discrete_state):
            p = self._params
            k = self._robot.kinematics(self._state.Eval(context))
            discrete_state.get_mutable_vector(self._index).SetFromVector(detector_step(
                context.get_discrete_state(self._index).CopyToVector(),
                self._torque.Eval(context), k.J_WT, self._threshold, p.collision_factor,
                p.release_ratio))

    return Impl


CollisionDetector = CollisionDetector_[None]
