"""A sip-and-puff (or any discrete switch) HMI: discrete commands mapped to velocities."""

# No `from __future__ import annotations`: SwitchParams is loaded from scenario YAML.
import dataclasses
import enum

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["SwitchHmiSource", "SwitchParams", "SwitchCommand"]


class SwitchCommand(enum.IntEnum):
    """Codes on the ``command`` input (a sip-and-puff straw has four)."""
    NONE = 0
    HARD_PUFF = 1
    HARD_SIP = 2
    SOFT_PUFF = 3
    SOFT_SIP = 4


@dataclasses.dataclass(frozen=True)
class SwitchParams:
    dims: int = 3
    """Axes that can be selected (x, y[, z])."""
    speed_mps: float = 0.04
    """Speed of a latched motion."""
    bin_s: float = 0.02

    def check(self, where: str = "SwitchParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        if self.dims not in (2, 3):
            raise ValueError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")
        check_number(where, f"{p}speed_mps", self.speed_mps, low=0.0, low_open=True)
        check_number(where, f"{p}bin_s", self.bin_s, low=0.0, low_open=True)


class SwitchHmiSource(LeafSystem):
    """Sip-and-puff: four discrete commands drive one axis at a time, plus the trigger.

    .. pydrake_system::

        name: SwitchHmiSource
        input_ports:
        - command
        output_ports:
        - velocity
        - trigger
        - axis

    ``command`` carries a :class:`SwitchCommand` code; a command is taken on the bin in which
    the input changes to it (a held puff counts once). The mapping (latched, the usual
    scanning scheme of single-switch interfaces):

    ============  =========================================================
    HARD_PUFF     move + along the selected axis (stops a − motion)
    HARD_SIP      move − along the selected axis (stops a + motion)
    SOFT_PUFF     stop and select the next axis (x → y [→ z] → x)
    SOFT_SIP      stop and fire the trigger (``trigger`` = 1 for one bin)
    ============  =========================================================

    ``velocity`` = speed · direction · e_axis (dims), ``axis`` the selected axis index.
    Unknown or non-finite codes are ignored. Updated every ``bin_s`` (state outputs).
    """

    def __init__(self, params: SwitchParams | None = None):
        super().__init__()
        self._params = params = params or SwitchParams()
        params.check()
        self._command = self.DeclareVectorInputPort(name="command", size=1)
        self._v_state = self.DeclareDiscreteState(num_state_variables=params.dims)
        self._trig_state = self.DeclareDiscreteState(num_state_variables=1)
        self._axis_state = self.DeclareDiscreteState(num_state_variables=1)
        # [direction (−1, 0, +1), last command code]
        self._internal = self.DeclareDiscreteState(num_state_variables=2)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.bin_s, offset_sec=0.0,
                                                update=self._update)
        self._velocity = self.DeclareStateOutputPort(name="velocity", state_index=self._v_state)
        self._trigger = self.DeclareStateOutputPort(name="trigger",
                                                    state_index=self._trig_state)
        self._axis = self.DeclareStateOutputPort(name="axis", state_index=self._axis_state)

    def get_input_port_command(self):
        return self._command

    def get_output_port_velocity(self):
        return self._velocity

    def get_output_port_trigger(self):
        return self._trigger

    def get_output_port_axis(self):
        return self._axis

    def _update(self, context, discrete_state):
        raw = float(self._command.Eval(context)[0])
        code = int(round(raw)) if np.isfinite(raw) and abs(raw) < 1e6 else 0
        if code not in SwitchCommand._value2member_map_:
            code = SwitchCommand.NONE
        direction, last = (int(x) for x in context.get_discrete_state(self._internal).get_value())
        axis = int(context.get_discrete_state(self._axis_state).GetAtIndex(0))
        trigger = 0.0
        if code != last and code != SwitchCommand.NONE:
            if code == SwitchCommand.HARD_PUFF:
                direction = 0 if direction < 0 else 1
            elif code == SwitchCommand.HARD_SIP:
                direction = 0 if direction > 0 else -1
            elif code == SwitchCommand.SOFT_PUFF:
                direction, axis = 0, (axis + 1) % self._params.dims
            elif code == SwitchCommand.SOFT_SIP:
                direction, trigger = 0, 1.0
        v = np.zeros(self._params.dims)
        v[axis] = self._params.speed_mps * direction
        discrete_state.get_mutable_vector(self._internal).SetFromVector([direction, code])
        discrete_state.get_mutable_vector(self._axis_state).SetAtIndex(0, axis)
        discrete_state.get_mutable_vector(self._v_state).SetFromVector(v)
        discrete_state.get_mutable_vector(self._trig_state).SetAtIndex(0, trigger)
