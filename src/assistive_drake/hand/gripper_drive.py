"""The parallel gripper's finger drive: a closing-velocity command → finger servo set points."""

# No `from __future__ import annotations`: yaml_load_typed reads GripperDriveParams' types.

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number

__all__ = ["GripperDrive", "GripperDriveParams", "GripperDrive_"]


@dataclasses.dataclass(frozen=True)
class GripperDriveParams:
    """Parameters of :class:`GripperDrive` and of the finger servos it commands."""
    finger_kp: float = 1000.0
    """Stiffness of each finger's position servo, N/m (Drake's implicit PD actuator; the
    servo force is clamped to the actuator's effort limit, 20 N for ``gripper2``)."""
    finger_kd: float = 20.0
    """Damping of each finger's position servo, N·s/m."""
    max_speed: float = 0.02
    """Largest closing/opening speed of the position command, m/s."""
    period: float = 0.001
    """Update period, s (the 1 kHz kernel)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.finger_kp", self.finger_kp, low=0.0, low_open=True)
        check_number(where, f"{key}.finger_kd", self.finger_kd, low=0.0)
        check_number(where, f"{key}.max_speed", self.max_speed, low=0.0, low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


@TemplateSystem.define("GripperDrive_", T_list=[float, AutoDiffXd])
def GripperDrive_(T):

    class Impl(LeafSystem_[T]):
        """Integrates the fingers' closing velocity into the set points of their servos.

        .. pydrake_system::

            name: GripperDrive
            input_ports:
            - finger_velocity
            output_ports:
            - desired_state

        The fingers are position servos (Drake PD actuators: u = k_p(q_d − q) + k_d(q̇_d − q̇),
        clamped to the effort limit). The drive moves every finger's set point at the
        commanded closing speed v_g, limited to ±v_max and to the joint range::

            q_d[k+1] = clamp(q_d[k] + h·clamp(v_g, ±v_max), q_min, q_max),
            q̇_d[k+1] = (q_d[k+1] − q_d[k]) / h

        Pressed against an object that the contact holds still, the finger's force is
        k_p(q_d − q), so Ḟ_a ≈ κ v_g with κ = k_p k_c/(k_p + k_c) ≈ k_p (k_c: contact
        stiffness, ≈ 2·10⁴ N/m here): the gripper force model Ḟ_a = κ v_g of the UCF-MANUS
        law. ``desired_state`` = [q_d, …, q̇_d, …] (one entry per finger, the plant's
        desired-state layout for the gripper's actuators). A non-finite v_g counts as 0.

        Args:
            q0: the fingers' initial positions (the servo set points at t = 0), m.
            q_min, q_max: the joint range, m.
            params: :class:`GripperDriveParams`.
        """

        def _construct(self, q0, q_min: float, q_max: float, params: GripperDriveParams = None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = GripperDriveParams() if params is None else params
            q0 = np.asarray(q0, dtype=float).reshape(-1)
            if q0.size < 1 or not np.all(np.isfinite(q0)):
                raise ValueError("GripperDrive: q0 must be one or more finite positions")
            if not (math.isfinite(q_min) and math.isfinite(q_max) and q_min < q_max):
                raise ValueError(f"GripperDrive: need finite q_min < q_max, got {q_min}, {q_max}")
            if not (params.max_speed > 0 and params.period > 0):
                raise ValueError("GripperDrive: max_speed and period must be > 0")
            self._q0, self._lo, self._hi, self._p = q0, float(q_min), float(q_max), params
            n = q0.size
            x0 = np.r_[np.clip(q0, q_min, q_max), np.zeros(n)]
            model = BasicVector_[T](x0 if T == float else
                                    np.array([AutoDiffXd(x) for x in x0], dtype=object))
            self._v_g = self.DeclareVectorInputPort(name="finger_velocity", size=1)
            state = self.DeclareDiscreteState(model_vector=model)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)
            self._desired = self.DeclareStateOutputPort(name="desired_state", state_index=state)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._q0, other._lo, other._hi, other._p, converter=converter)

        @property
        def params(self) -> GripperDriveParams:
            return self._p

        def get_input_port_finger_velocity(self):
            return self._v_g

        def get_output_port_desired_state(self):
            return self._desired

        def _update(self, context, discrete_state):
            h, vmax = self._p.period, self._p.max_speed
            n = self._q0.size
            x = context.get_discrete_state(0).CopyToVector()
            v = self._v_g.Eval(context)[0]
            value = v.value() if isinstance(v, AutoDiffXd) else float(v)
            if not math.isfinite(value):
                v = 0.0 * x[0]
            elif value > vmax:
                v = 0.0 * v + vmax
            elif value < -vmax:
                v = 0.0 * v - vmax
            out = []
            for i in range(n):
                q = x[i] + h * v
                qv = q.value() if isinstance(q, AutoDiffXd) else float(q)
                if qv > self._hi:
                    q = 0.0 * q + self._hi
                elif qv < self._lo:
                    q = 0.0 * q + self._lo
                out.append(q)
            out += [(out[i] - x[i]) / h for i in range(n)]
            discrete_state.get_mutable_vector(0).SetFromVector(
                np.array(out, dtype=float if T == float else object))

    return Impl


GripperDrive = GripperDrive_[None]
