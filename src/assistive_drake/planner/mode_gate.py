"""One signal in some of the planner's modes, another in the rest."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import ScenarioError

__all__ = ["ModeGate"]


class ModeGate(LeafSystem):
    """Passes ``active`` while the planner's mode is one of ``modes``, else ``passive``.

    .. pydrake_system::

        name: ModeGate
        input_ports:
        - active
        - passive
        - mode
        output_ports:
        - output
        - inactive

    Shared autonomy helps the hand toward an object only in free control with the hand
    empty (``MOVE``): holding the bottle, or in a skill, the user's command (or the skill's)
    passes unchanged. ``inactive`` is 1 outside ``modes`` (a goal inference's ``reset``: it
    starts afresh each time free control with the hand empty begins). Only the selected input
    is evaluated. Direct feedthrough, no state.
    """

    def __init__(self, size: int, modes: list[int]):
        super().__init__()
        if not isinstance(size, int) or size < 1:
            raise ScenarioError(f"ModeGate: size: expected an integer ≥ 1, got {size!r}")
        if not modes:
            raise ScenarioError("ModeGate: modes: expected at least one mode index")
        self._modes = frozenset(int(m) for m in modes)
        self._active = self.DeclareVectorInputPort(name="active", size=size)
        self._passive = self.DeclareVectorInputPort(name="passive", size=size)
        self._mode = self.DeclareVectorInputPort(name="mode", size=1)
        self._out = self.DeclareVectorOutputPort(name="output", size=size, calc=self._calc)
        self._inactive = self.DeclareVectorOutputPort(
            name="inactive", size=1,
            calc=lambda c, o: o.SetAtIndex(0, 0.0 if self._on(c) else 1.0),
            prerequisites_of_calc={self._mode.ticket()})

    def get_input_port_active(self):
        return self._active

    def get_input_port_passive(self):
        return self._passive

    def get_input_port_mode(self):
        return self._mode

    def get_output_port_output(self):
        return self._out

    def get_output_port_inactive(self):
        return self._inactive

    def _on(self, context) -> bool:
        m = self._mode.Eval(context)[0]
        return bool(np.isfinite(m)) and int(round(m)) in self._modes

    def _calc(self, context, output):
        output.SetFromVector((self._active if self._on(context) else self._passive)
                             .Eval(context))
