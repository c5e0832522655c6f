"""Keeps the hand at a fixed offset from the tracked mouth; backs off on sudden head motion
(a controller on the arm kernel's velocity input)."""

# No `from __future__ import annotations`: yaml_load_typed reads FaceOffsetServoParams' types.

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import sqrt
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number, check_numbers

__all__ = ["FaceOffsetServo", "FaceOffsetServo_", "FaceOffsetServoParams"]


@dataclasses.dataclass(frozen=True)
class FaceOffsetServoParams:
    """Parameters of :class:`FaceOffsetServo`."""
    offset: typing.List[float] = dataclasses.field(
        default_factory=lambda: [-0.16, 0.0, -0.08])
    """Where the TCP is held relative to the mouth, world frame, m."""
    backoff_offset: typing.List[float] = dataclasses.field(
        default_factory=lambda: [-0.32, 0.0, -0.12])
    """Where it goes while the sudden-motion flag is up."""
    gain: float = 5.0
    """Proportional gain from position error to commanded velocity, 1/s."""
    max_speed: float = 0.25
    """Commanded speed limit, m/s."""

    def check(self, where: str, key: str) -> None:
        for name in ("offset", "backoff_offset"):
            value = getattr(self, name)
            check_numbers(where, f"{key}.{name}", value, 3, low=-1.0, high=1.0)
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True, high=100.0)
        check_number(where, f"{key}.max_speed", self.max_speed, low=0.0, low_open=True,
                     high=2.0)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


@TemplateSystem.define("FaceOffsetServo_", T_list=[float, AutoDiffXd])
def FaceOffsetServo_(T):

    class Impl(LeafSystem_[T]):
        """Holds the TCP at an offset from the (tracked) mouth; backs off on sudden motion.

        .. pydrake_system::

            name: FaceOffsetServo
            input_ports:
            - p_WMouth
            - sudden_motion
            - X_WT
            output_ports:
            - V_WT_commanded

        With the mouth position p_M (world), the TCP position p_T (from ``X_WT``) and the
        offset o = ``offset``, or o = ``backoff_offset`` while ``sudden_motion`` ≥ 0.5
        (ISAC paper §III.C: sudden head motion toward the arm is a collision risk)::

            v = k (p_M + o − p_T),   v ← v · min(1, v_max / ‖v‖),   V_WT_commanded = [0; v]

        The angular part is zero: the desired orientation stays what it is. Non-finite
        inputs (a lost track) and absurd positions (beyond 1 km) command zero velocity. This
        is a position servo on the velocity input of the control kernel (its integrator and
        impedance do the rest); the planner can replace it.
        """

        def _construct(self, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = params = params or FaceOffsetServoParams()
            self._offset = np.asarray(params.offset, dtype=float)
            self._backoff = np.asarray(params.backoff_offset, dtype=float)
            self._mouth = self.DeclareVectorInputPort(name="p_WMouth", size=3)
            self._flag = self.DeclareVectorInputPort(name="sudden_motion", size=1)
            self._pose = self.DeclareVectorInputPort(name="X_WT", size=7)
            self._command = self.DeclareVectorOutputPort(name="V_WT_commanded", size=6,
                                                         calc=self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def get_input_port_p_WMouth(self):
            return self._mouth

        def get_input_port_sudden_motion(self):
            return self._flag

        def get_input_port_X_WT(self):
            return self._pose

        def get_output_port_V_WT_commanded(self):
            return self._command

        def _calc(self, context, output):
            p = self._params
            mouth = self._mouth.Eval(context)
            flag = self._flag.Eval(context)[0]
            p_T = self._pose.Eval(context)[4:7]
            values = np.array([_value(x) for x in np.r_[mouth, p_T, [flag]]])
            if not (np.all(np.isfinite(values)) and np.all(np.abs(values[:6]) < 1e3)):
                output.SetFromVector(np.zeros(6))
                return
            offset = self._backoff if values[-1] >= 0.5 else self._offset
            v = p.gain * (mouth + offset - p_T)
            speed2 = v @ v
            if _value(speed2) > p.max_speed ** 2:
                v = v * (p.max_speed / sqrt(speed2))
            output.SetFromVector(np.concatenate([v * 0.0, v]))

    return Impl


FaceOffsetServo = FaceOffsetServo_[None]
