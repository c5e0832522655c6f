"""A scripted, piecewise-constant TCP velocity command (for scenarios and tests)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

__all__ = ["VelocityProfileSource"]


class VelocityProfileSource(LeafSystem):
    """Plays back a piecewise-constant commanded TCP velocity.

    .. pydrake_system::

        name: VelocityProfileSource
        output_ports:
        - V_WT_commanded

    ``V(t) = velocities[k]`` for ``times[k] <= t < times[k+1]`` (rows [ω; v], world frame),
    zero before ``times[0]`` and after the last segment's end ``times[-1] + hold``. Values are
    played back as given, NaN and Inf included, so hostile-input tests can use it.
    """

    def __init__(self, times, velocities, hold: float = 0.0):
        super().__init__()
        times = np.asarray(times, dtype=float).reshape(-1)
        velocities = np.asarray(velocities, dtype=float).reshape(len(times), 6)
        if len(times) == 0 or np.any(np.diff(times) <= 0) or not np.all(np.isfinite(times)):
            raise ValueError("VelocityProfileSource: times must be finite and increasing")
        self._times, self._velocities, self._end = times, velocities, times[-1] + hold
        self._output = self.DeclareVectorOutputPort(name="V_WT_commanded", size=6,
                                                    calc=self._calc)

    def get_output_port_V_WT_commanded(self):
        return self._output

    def _calc(self, context, output):
        t = context.get_time()
        if t < self._times[0] or t >= self._end:
            output.SetFromVector(np.zeros(6))
            return
        k = int(np.searchsorted(self._times, t, side="right")) - 1
        output.SetFromVector(self._velocities[k])
