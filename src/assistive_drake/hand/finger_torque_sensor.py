"""The finger joint torque sensors: the torque each joint transmits, with noise."""

# No `from __future__ import annotations`: yaml_load_typed reads FingerTorqueSensorParams' types.

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..noise import draws_at
from ..validation import check_number

__all__ = ["FingerTorqueSensor", "FingerTorqueSensor_", "FingerTorqueSensorParams", "noise_block"]

_BLOCK = 1024


@dataclasses.dataclass(frozen=True)
class FingerTorqueSensorParams:
    """Parameters of :class:`FingerTorqueSensor`."""
    noise_std: float = 0.001
    """Standard deviation of the white Gaussian noise of each reading, N·m (strain-gauge
    joint torque sensors of the DLR hand resolve about a mN·m)."""
    period: float = 0.001
    """Sampling period, s (the 1 kHz control kernel)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.noise_std", self.noise_std, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


@TemplateSystem.define("FingerTorqueSensor_", T_list=[float, AutoDiffXd])
def FingerTorqueSensor_(T):

    class Impl(LeafSystem_[T]):
        """Joint torque sensors of the fingers, sampled at the kernel rate.

        .. pydrake_system::

            name: FingerTorqueSensor
            input_ports:
            - generalized_contact_forces
            output_ports:
            - measured_torque

        The sensor reads the torque the joint transmits between drive and link. Quasi-
        statically (q̈_f ≈ q̇_f ≈ 0, finger mass compensated, as Vogel et al. 2015 §3.1 assume)
        that is the torque balancing the contact, so (DESIGN.md §5.2)::

            τ_f[k+1] = −τ_c[k] + n[k],   n[k] ~ N(0, σ² I)

        with τ_c the generalized contact forces on the hand's joints that the plant reports
        (``MultibodyPlant.get_generalized_contact_forces_output_port(hand)``) and σ the noise.
        A sensor reading is held for one period, so τ_f lags the plant by one sample.

        The noise of sample k is row k mod B of the block ⌊k / B⌋ (B = 1024) drawn from a
        counter-based generator, ``numpy.random.Generator(Philox(key=seed, counter=block))``:
        a pure function of (seed, k), so a run is reproducible bit for bit whatever the order
        in which contexts are simulated (no generator state outside the context; the system
        only memoises the last block). The AutoDiffXd instance adds the same constant noise.

        Args:
            num_joints: number of joints read.
            params: :class:`FingerTorqueSensorParams`.
            seed: seed of the noise (the scenario's ``simulation.seed``).
        """

        def _construct(self, num_joints: int, params: FingerTorqueSensorParams = None,
                       seed: int = 0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = FingerTorqueSensorParams() if params is None else params
            if int(num_joints) != num_joints or num_joints < 1:
                raise ValueError(f"FingerTorqueSensor: num_joints must be >= 1, got {num_joints}")
            if not (np.isfinite(params.noise_std) and params.noise_std >= 0):
                raise ValueError("FingerTorqueSensor: noise_std must be >= 0 N·m")
            if not (np.isfinite(params.period) and params.period > 0):
                raise ValueError("FingerTorqueSensor: period must be > 0 s")
            if int(seed) != seed or seed < 0:
                raise ValueError(f"FingerTorqueSensor: seed must be an integer >= 0, got {seed}")
            self._n, self._params, self._seed = int(num_joints), params, int(seed)
            self._block_index, self._block = None, None
            self._contact = self.DeclareVectorInputPort(
                name="generalized_contact_forces", size=self._n)
            state = self.DeclareDiscreteState(num_state_variables=self._n)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update)
            self._measured = self.DeclareStateOutputPort(name="measured_torque",
                                                         state_index=state)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._n, other._params, other._seed, converter=converter)

        def get_input_port_generalized_contact_forces(self):
            return self._contact

        def get_output_port_measured_torque(self):
            return self._measured

        def noise(self, k: int) -> np.ndarray:
            """The noise added to sample ``k`` (k = round(t / period))."""
            if self._params.noise_std == 0:
                return np.zeros(self._n)
            block, row = divmod(int(k), _BLOCK)
            if self._block_index != block:  # memo of a pure function of (seed, block)
                self._block = noise_block(self._seed, block, self._n)
                self._block_index = block
            return self._params.noise_std * self._block[row]

        def _update(self, context, discrete_state):
            tau_c = self._contact.Eval(context)
            t = context.get_time()
            t = t.value() if hasattr(t, "value") else t
            k = int(round(t / self._params.period))
            discrete_state.set_value(-tau_c + self.noise(k))

    return Impl


FingerTorqueSensor = FingerTorqueSensor_[None]


def noise_block(seed: int, block: int, num_joints: int) -> np.ndarray:
    """Unit white noise of samples ``block·B … block·B + B − 1`` (B = 1024), one row per
    sample: ``Generator(Philox(key=seed, counter=block)).standard_normal((B, n))``."""
    rng = draws_at(seed, block)
    return rng.standard_normal((_BLOCK, int(num_joints)))

