"""Fault injection: a scenario's ``faults:`` list, and the systems that put arm faults
between the plant and the control kernel."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import typing

from pydrake.systems.framework import LeafSystem

from ..validation import ScenarioError, check_choice, check_number

__all__ = ["ActuatorFaults", "EncoderFaults", "FAULT_KINDS", "FaultConfig", "check_faults"]

ENCODER_KINDS = ("encoder_freeze", "encoder_offset")
ACTUATOR_KINDS = ("actuator_limp", "torque_loss")
FAULT_KINDS = ENCODER_KINDS + ACTUATOR_KINDS
"""The fault kinds of the arm (this module's systems)."""


@dataclasses.dataclass(frozen=True)
class FaultConfig:
    """One entry of ``faults:``: what breaks, where, and when."""
    kind: str = ""
    """``encoder_freeze`` (the joint's encoder reads ``value``, or what it read at ``at``,
    and a zero rate), ``encoder_offset`` (it reads ``value`` rad more), ``actuator_limp``
    (the joint's motor gives no torque), ``torque_loss`` (it gives ``1 − value`` of the
    commanded torque)."""
    joint: int = 0
    """The arm joint, 0-based."""
    at: float = 0.0
    """When it starts, s."""
    until: typing.Optional[float] = None
    """When it ends, s (none: for good)."""
    value: typing.Optional[float] = None
    """The frozen reading (rad), the offset (rad) or the fraction lost (0..1)."""

    def active(self, t: float) -> bool:
        return self.at <= t and (self.until is None or t < self.until)


def check_faults(faults: list, where: str, n_joints: typing.Optional[int] = None) -> None:
    """One-line :class:`ScenarioError` for a malformed ``faults:`` entry (``n_joints``: the
    arm's, once the station knows it)."""
    for i, f in enumerate(faults):
        key = f"faults[{i}]"
        check_choice(where, f"{key}.kind", f.kind, FAULT_KINDS)
        if f.joint < 0:
            raise ScenarioError(f"{where}: {key}.joint: expected a joint index >= 0, got "
                                f"{f.joint}")
        if n_joints is not None and f.joint >= n_joints:
            raise ScenarioError(f"{where}: {key}.joint: expected 0..{n_joints - 1} (the arm's "
                                f"joints), got {f.joint}")
        check_number(where, f"{key}.at", f.at, low=0.0)
        if f.until is not None:
            check_number(where, f"{key}.until", f.until, low=f.at, low_open=True)
        if f.kind in ("encoder_offset", "torque_loss") and f.value is None:
            raise ScenarioError(f"{where}: {key}.value: {f.kind} needs a value")
        if f.value is not None:
            if f.kind == "torque_loss":
                check_number(where, f"{key}.value", f.value, low=0.0, high=1.0)
            elif f.kind == "actuator_limp":
                raise ScenarioError(f"{where}: {key}.value: actuator_limp takes no value")
            else:
                check_number(where, f"{key}.value", f.value)


class EncoderFaults(LeafSystem):
    """The arm's encoders with faults: the true state in, what the controller reads out.

    .. pydrake_system::

        name: EncoderFaults
        input_ports:
        - state
        output_ports:
        - encoder_state

    While an ``encoder_freeze`` is active its joint reads its frozen value and a zero rate;
    an ``encoder_offset`` adds its value. The frozen value is the fault's ``value`` or the
    reading of the last step before ``at`` (kept in the state, updated every ``period``).
    """

    def __init__(self, faults: list, n_joints: int, period: float):
        super().__init__()
        self._faults = [f for f in faults if f.kind in ENCODER_KINDS]
        self._n = n_joints
        self._state = self.DeclareVectorInputPort(name="state", size=2 * n_joints)
        self._held = self.DeclareDiscreteState(num_state_variables=max(1, len(self._faults)))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._hold)
        self.DeclareVectorOutputPort(name="encoder_state", size=2 * n_joints, calc=self._calc)

    def get_input_port_state(self):
        return self._state

    def get_output_port_encoder_state(self):
        return self.GetOutputPort("encoder_state")

    def _hold(self, context, discrete_state):
        t, x = context.get_time(), self._state.Eval(context)
        held = context.get_discrete_state(self._held).value().copy()
        for i, f in enumerate(self._faults):
            if t < f.at:
                held[i] = x[f.joint]
        discrete_state.get_mutable_vector(self._held).SetFromVector(held)

    def _calc(self, context, output):
        t, x = context.get_time(), self._state.Eval(context).copy()
        held = context.get_discrete_state(self._held).value()
        for i, f in enumerate(self._faults):
            if not f.active(t):
                continue
            if f.kind == "encoder_freeze":
                x[f.joint] = held[i] if f.value is None else f.value
                x[self._n + f.joint] = 0.0
            else:
                x[f.joint] += f.value
        output.SetFromVector(x)


class ActuatorFaults(LeafSystem):
    """The arm's motors with faults: the commanded torque in, what the joints get out.

    .. pydrake_system::

        name: ActuatorFaults
        input_ports:
        - commanded
        output_ports:
        - applied

    While an ``actuator_limp`` is active its joint gets no torque; a ``torque_loss`` scales
    it by 1 − value (actuation order = the arm's joint order).
    """

    def __init__(self, faults: list, n_joints: int):
        super().__init__()
        self._faults = [f for f in faults if f.kind in ACTUATOR_KINDS]
        self._commanded = self.DeclareVectorInputPort(name="commanded", size=n_joints)
        self.DeclareVectorOutputPort(name="applied", size=n_joints, calc=self._calc)

    def get_input_port_commanded(self):
        return self._commanded

    def get_output_port_applied(self):
        return self.GetOutputPort("applied")

    def _calc(self, context, output):
        t, u = context.get_time(), self._commanded.Eval(context).copy()
        for f in self._faults:
            if f.active(t):
                u[f.joint] *= 0.0 if f.kind == "actuator_limp" else 1.0 - f.value
        output.SetFromVector(u)
