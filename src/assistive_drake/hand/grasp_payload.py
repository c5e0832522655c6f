"""The payload the arm carries, from the grasp check's verdict: the grasped object's mass."""

# No `from __future__ import annotations`: yaml_load_typed reads GraspPayloadParams' types.
import dataclasses

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..validation import check_number
from .friction_cone_grasp_check import GraspState
from .hand_driver import HandMode

__all__ = ["GraspPayload", "GraspPayloadParams"]


@dataclasses.dataclass(frozen=True)
class GraspPayloadParams:
    """Parameters of :class:`GraspPayload`."""
    ramp_time: float = 0.2
    """Time over which the payload moves between 0 and the object's mass, s (the weight
    passes from the table to the hand while the arm starts to lift)."""
    period: float = 0.005
    """Update period, s (200 Hz, the grasp check's rate)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.ramp_time", self.ramp_time, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


class GraspPayload(LeafSystem):
    """``payload_kg`` for the arm's controller and observer (the station's ``arm.payload_kg``).

    .. pydrake_system::

        name: GraspPayload
        input_ports:
        - grasp_state
        - hand_command
        output_ports:
        - payload_kg

    The grasp is *held* from the first update at which the hand is commanded to grasp
    (``hand_command[0]`` = HandMode.GRASP) and the friction-cone check says VALID, until the
    hand is commanded otherwise (a grasp that later looks NOT_ENCLOSED while lifting is still
    held: the object is in the hand). The payload moves toward m (held) or 0 at m / ramp_time
    per second::

        p[k+1] = p[k] + clip(m·held − p[k], −m h / T_r, m h / T_r)

    with m the numeric parameter ``object_mass_kg`` (the known object's mass, a run-time
    choice: :meth:`set_object_mass`). State (one group): [p, held]; the output is p.

    Args:
        object_mass_kg: default of the parameter m, kg (>= 0).
        params: :class:`GraspPayloadParams`.
    """

    def __init__(self, object_mass_kg: float, params: GraspPayloadParams = None):
        super().__init__()
        params = GraspPayloadParams() if params is None else params
        if not (np.isfinite(object_mass_kg) and object_mass_kg >= 0):
            raise ValueError(f"GraspPayload: object_mass_kg must be >= 0, got {object_mass_kg}")
        if not (np.isfinite(params.period) and params.period > 0):
            raise ValueError("GraspPayload: period must be > 0 s")
        if not (np.isfinite(params.ramp_time) and params.ramp_time >= 0):
            raise ValueError("GraspPayload: ramp_time must be >= 0 s")
        self._params = params
        self._grasp_state = self.DeclareVectorInputPort(name="grasp_state", size=1)
        self._command = self.DeclareVectorInputPort(name="hand_command", size=2)
        self._mass = self.DeclareNumericParameter(
            model_vector=BasicVector([float(object_mass_kg)]))
        self._group = self.DeclareDiscreteState(num_state_variables=2)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.period, offset_sec=0.0, update=self._update)
        self._payload = self.DeclareVectorOutputPort(
            name="payload_kg", size=1, calc=self._calc, prerequisites_of_calc={self.xd_ticket()})

    def get_input_port_grasp_state(self):
        return self._grasp_state

    def get_input_port_hand_command(self):
        return self._command

    def get_output_port_payload_kg(self):
        return self._payload

    def set_object_mass(self, context, mass_kg: float) -> None:
        """Sets m in ``context`` (this system's context)."""
        context.get_mutable_numeric_parameter(self._mass).SetAtIndex(0, float(mass_kg))

    def _calc(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._group).GetAtIndex(0))

    def _update(self, context, discrete_state):
        payload, held = context.get_discrete_state(self._group).value()
        grasping = round(self._command.Eval(context)[0]) == HandMode.GRASP
        valid = round(self._grasp_state.Eval(context)[0]) == GraspState.VALID
        held = 1.0 if grasping and (held > 0 or valid) else 0.0
        m = context.get_numeric_parameter(self._mass).GetAtIndex(0)
        p = self._params
        step = np.inf if p.ramp_time == 0 else m * p.period / p.ramp_time
        payload += float(np.clip(m * held - payload, -step, step))
        discrete_state.get_mutable_vector(self._group).SetFromVector([payload, held])
