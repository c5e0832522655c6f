"""The finger joint drives: torque sources with a first-order lag and effort limits."""

# No `from __future__ import annotations`: yaml_load_typed reads FingerJointDriveParams' types.

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number

__all__ = ["FingerJointDrive", "FingerJointDrive_", "FingerJointDriveParams"]


@dataclasses.dataclass(frozen=True)
class FingerJointDriveParams:
    """Parameters of :class:`FingerJointDrive`."""
    time_constant: float = 0.002
    """First-order lag of the drive's torque, s (motor current loop and gear)."""
    period: float = 0.001
    """Update period, s (the 1 kHz control kernel)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.time_constant", self.time_constant, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


@TemplateSystem.define("FingerJointDrive_", T_list=[float, AutoDiffXd])
def FingerJointDrive_(T):

    class Impl(LeafSystem_[T]):
        """The joint drives of the hand: commanded torque → transmitted drive torque.

        .. pydrake_system::

            name: FingerJointDrive
            input_ports:
            - commanded_torque
            output_ports:
            - actuation

        Each joint drive is a torque source with a first-order lag (time constant T) and an
        effort limit τ_max, sampled at the kernel period h (exact discretisation of the lag
        with the command held over the period)::

            τ[k+1] = τ[k] + α (sat(τ_cmd[k]) − τ[k]),   α = 1 − exp(−h / T)   (α = 1 if T = 0)
            sat(τ) = min(max(τ, −τ_max), τ_max)

        The output is the state τ (the torque the drive applies to the joint, the plant's
        actuation). DESIGN.md §5.2: "Model the joint drive as a torque source with first-order
        lag"; the DLR hand's joints are torque controlled through this drive (Vogel et al.
        2015, §3.1, eq. 9 gives the command τ_fm).

        Args:
            effort_limits: τ_max per joint (N·m, > 0), e.g. the hand model's actuator limits.
            params: :class:`FingerJointDriveParams`.
            initial_torque: the torque the drive applies at the start (default 0; the loop
                at rest: :func:`~assistive_drake.hand.finger_loop_rest.finger_loop_rest`).
        """

        def _construct(self, effort_limits, params: FingerJointDriveParams = None,
                       initial_torque=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = FingerJointDriveParams() if params is None else params
            limits = np.asarray(effort_limits, dtype=float).reshape(-1)
            if limits.size == 0 or not np.all(np.isfinite(limits)) or np.any(limits <= 0):
                raise ValueError("FingerJointDrive: effort_limits must be finite numbers > 0")
            if not (np.isfinite(params.time_constant) and params.time_constant >= 0):
                raise ValueError("FingerJointDrive: time_constant must be >= 0 s")
            if not (np.isfinite(params.period) and params.period > 0):
                raise ValueError("FingerJointDrive: period must be > 0 s")
            n = limits.size
            initial = np.zeros(n) if initial_torque is None else \
                np.asarray(initial_torque, dtype=float).reshape(-1)
            if initial.shape != (n,) or not np.all(np.abs(initial) <= limits):
                raise ValueError(f"FingerJointDrive: initial_torque must be {n} numbers "
                                 f"within the effort limits")
            self._limits, self._params, self._initial = limits, params, initial
            tc = params.time_constant
            self._alpha = 1.0 if tc == 0 else 1.0 - np.exp(-params.period / tc)
            self._command = self.DeclareVectorInputPort(name="commanded_torque", size=n)
            state = self.DeclareDiscreteState(vector=initial)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update)
            self._actuation = self.DeclareStateOutputPort(name="actuation", state_index=state)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._limits, other._params, other._initial,
                            converter=converter)

        def get_input_port_commanded_torque(self):
            return self._command

        def get_output_port_actuation(self):
            return self._actuation

        @property
        def alpha(self) -> float:
            """The per-period factor α of the lag."""
            return self._alpha

        def _update(self, context, discrete_state):
            command = self._command.Eval(context)
            tau = context.get_discrete_state_vector().CopyToVector()
            limits = self._limits
            sat = np.array([min(max(c, -m), m) for c, m in zip(command, limits)])
            discrete_state.set_value(tau + self._alpha * (sat - tau))

    return Impl


FingerJointDrive = FingerJointDrive_[None]
