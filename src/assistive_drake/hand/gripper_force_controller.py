"""Baseline grasp: regulate the finger force to a constant (fixed grasp, or squeeze hard)."""

# No `from __future__ import annotations`: yaml_load_typed reads GripperForceParams' types.

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number

__all__ = ["GripperForceController", "GripperForceController_", "GripperForceParams"]


@dataclasses.dataclass(frozen=True)
class GripperForceParams:
    """Parameters of :class:`GripperForceController`."""
    force_N: float = 1.05
    """The force held, N; 0 means the finger drive's maximum (its actuator effort limit)."""
    k2: float = 40.0
    """Force-error feedback, 1/s (as the adaptive law's k₂)."""
    stiffness: float = 800.0
    """Assumed κ (grip force rate per closing velocity), N/m (as the adaptive law's κ̂(0))."""
    time_step: float = 0.001
    """Update period, s (the 1 kHz kernel)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.force_N", self.force_N, low=0.0)
        check_number(where, f"{key}.k2", self.k2, low=0.0, low_open=True)
        check_number(where, f"{key}.stiffness", self.stiffness, low=0.0, low_open=True)
        check_number(where, f"{key}.time_step", self.time_step, low=0.0, low_open=True,
                     high=0.1)


@TemplateSystem.define("GripperForceController_", T_list=[float, AutoDiffXd])
def GripperForceController_(T):

    class Impl(LeafSystem_[T]):
        """Holds a constant grip force, whatever the object does.

        .. pydrake_system::

            name: GripperForceController
            input_ports:
            - applied_force
            output_ports:
            - finger_velocity
            - desired_force

        The baselines of the slip experiment (UCF-MANUS Fig. 6: "no force control" grasps
        either too softly or as hard as the hardware allows)::

            v_g[k+1] = k₂ (F_ref − F_a[k]) / κ

        through the same gripper drive as the adaptive law (so with F_ref fixed this is the
        adaptive law with its estimates frozen and no slip feedback). A non-finite force
        reading holds the fingers (v_g = 0). ``desired_force`` is F_ref.

        Args:
            force_N: F_ref, N (> 0).
            params: :class:`GripperForceParams` (its ``force_N`` is not used here).
        """

        def _construct(self, force_N: float, params: GripperForceParams = None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = GripperForceParams() if params is None else params
            if not (math.isfinite(force_N) and force_N > 0):
                raise ValueError(f"GripperForceController: force_N must be > 0, got {force_N}")
            if not (params.k2 > 0 and params.stiffness > 0 and params.time_step > 0):
                raise ValueError("GripperForceController: k2, stiffness, time_step must be > 0")
            self._F, self._p = float(force_N), params
            self._force = self.DeclareVectorInputPort(name="applied_force", size=1)
            zero = BasicVector_[T](np.zeros(1) if T == float
                                   else np.array([AutoDiffXd(0.0)], dtype=object))
            state = self.DeclareDiscreteState(model_vector=zero)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.time_step,
                                                    offset_sec=0.0, update=self._update)
            self._v_g = self.DeclareStateOutputPort(name="finger_velocity", state_index=state)
            self._F_d = self.DeclareVectorOutputPort(
                name="desired_force", size=1, prerequisites_of_calc={self.nothing_ticket()},
                calc=lambda context, output: output.SetAtIndex(0, self._F))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._F, other._p, converter=converter)

        @property
        def force(self) -> float:
            return self._F

        def get_input_port_applied_force(self):
            return self._force

        def get_output_port_finger_velocity(self):
            return self._v_g

        def get_output_port_desired_force(self):
            return self._F_d

        def _update(self, context, discrete_state):
            F_a = self._force.Eval(context)[0]
            value = F_a.value() if isinstance(F_a, AutoDiffXd) else float(F_a)
            v_g = ((0.0 if T == float else AutoDiffXd(0.0)) if not math.isfinite(value)
                   else self._p.k2 * (self._F - F_a) / self._p.stiffness)
            discrete_state.get_mutable_vector(0).SetAtIndex(0, v_g)

    return Impl


GripperForceController = GripperForceController_[None]
