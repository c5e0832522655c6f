"""A scripted HMI: velocity and trigger from a timed list (for tests and demos)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

__all__ = ["ScriptedHmiSource"]


class ScriptedHmiSource(LeafSystem):
    """Plays a script of commanded velocities and triggers, like any other HMI.

    .. pydrake_system::

        name: ScriptedHmiSource
        output_ports:
        - velocity
        - trigger

    The script is a list of entries (t_j, v_j, trigger_j): from t_j on, ``velocity`` is v_j
    (held until the next entry); an entry with trigger_j true makes ``trigger`` 1.0 for the
    one bin that starts at the first update at or after t_j (consumers act on the rising
    edge, as for every HMI here). Updated every ``bin_s`` (state outputs). Before the first
    entry the velocity is zero.

    Args:
        times: (K,) non-decreasing entry times, s.
        velocities: (K, dims) velocities, m/s (dims 2 or 3).
        triggers: (K,) booleans (default all false).
    """

    def __init__(self, times, velocities, triggers=None, bin_s: float = 0.02):
        super().__init__()
        t = np.asarray(times, dtype=float).reshape(-1)
        v = np.asarray(velocities, dtype=float)
        if v.ndim != 2 or v.shape[0] != t.size or v.shape[1] not in (2, 3):
            raise ValueError(f"ScriptedHmiSource: velocities must be (len(times), 2|3), got "
                             f"{v.shape} for {t.size} times")
        trig = (np.zeros(t.size, dtype=bool) if triggers is None
                else np.asarray(triggers, dtype=bool).reshape(-1))
        if trig.size != t.size:
            raise ValueError("ScriptedHmiSource: triggers must have one entry per time")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("ScriptedHmiSource: times and velocities must be finite")
        if np.any(np.diff(t) < 0):
            raise ValueError("ScriptedHmiSource: times must be non-decreasing")
        if not (np.isfinite(bin_s) and bin_s > 0):
            raise ValueError(f"ScriptedHmiSource: bin_s must be > 0, got {bin_s!r}")
        self._t, self._v, self._trig, self._bin_s = t, v, trig, float(bin_s)
        dims = v.shape[1]
        self._v_state = self.DeclareDiscreteState(num_state_variables=dims)
        self._trig_state = self.DeclareDiscreteState(num_state_variables=1)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=bin_s, offset_sec=0.0,
                                                update=self._update)
        self._velocity = self.DeclareStateOutputPort(name="velocity", state_index=self._v_state)
        self._trigger = self.DeclareStateOutputPort(name="trigger",
                                                    state_index=self._trig_state)

    def get_output_port_velocity(self):
        return self._velocity

    def get_output_port_trigger(self):
        return self._trigger

    def _update(self, context, discrete_state):
        t = context.get_time()
        # Small tolerance: an entry at 0.1 s belongs to the update at 0.1 s despite rounding.
        eps = 1e-9 * max(1.0, abs(t))
        j = int(np.searchsorted(self._t, t + eps, side="right")) - 1
        v = self._v[j] if j >= 0 else np.zeros(self._v.shape[1])
        # Entries that fall in (t − bin_s, t] fire at this update.
        due = (self._t > t - self._bin_s + eps) & (self._t <= t + eps) & self._trig
        discrete_state.get_mutable_vector(self._v_state).SetFromVector(v)
        discrete_state.get_mutable_vector(self._trig_state).SetAtIndex(0, float(due.any()))
