"""The torque sensors' noise as a source: the same samples :class:`FingerTorqueSensor` adds."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from .finger_torque_sensor import _BLOCK, FingerTorqueSensorParams, noise_block

__all__ = ["FingerTorqueNoise"]


class FingerTorqueNoise(LeafSystem):
    """Unit white noise w[k] of the finger torque sensors, k = round(t / period).

    .. pydrake_system::

        name: FingerTorqueNoise
        output_ports:
        - noise

    The sample of step k is the one :class:`FingerTorqueSensor` (same seed, same period)
    adds, divided by its σ: row k mod B of the counter-based block ⌊k / B⌋ (B = 1024),
    ``Generator(Philox(key=seed, counter=block))``. A pure function of (seed, time), so the
    C++ sensor block of the hand's linear loop (:func:`~assistive_drake.hand.
    finger_loop_blocks.sensor_state_space`, which scales it by σ) is reproducible bit for bit
    from the scenario's seed and equal to the Python sensor with noise on. (Drake's
    ``RandomSource`` draws its seed per instance, not from the scenario.) The output depends
    on time only; the system memoises the last block of the pure function.

    Args:
        num_joints: size of the output.
        params: the sensor's :class:`FingerTorqueSensorParams` (its ``period``).
        seed: the scenario's ``simulation.seed``.
    """

    def __init__(self, num_joints: int, params: FingerTorqueSensorParams = None,
                 seed: int = 0):
        super().__init__()
        params = FingerTorqueSensorParams() if params is None else params
        if int(num_joints) != num_joints or num_joints < 1:
            raise ValueError(f"FingerTorqueNoise: num_joints must be >= 1, got {num_joints}")
        if int(seed) != seed or seed < 0:
            raise ValueError(f"FingerTorqueNoise: seed must be an integer >= 0, got {seed}")
        self._n, self._period, self._seed = int(num_joints), float(params.period), int(seed)
        self._block_index, self._block = None, None
        self._noise = self.DeclareVectorOutputPort(
            name="noise", size=self._n, calc=self._calc,
            prerequisites_of_calc={self.time_ticket()})

    def get_output_port_noise(self):
        return self._noise

    def sample(self, k: int) -> np.ndarray:
        """w[k]."""
        block, row = divmod(int(k), _BLOCK)
        if self._block_index != block:  # memo of a pure function of (seed, block)
            self._block = noise_block(self._seed, block, self._n)
            self._block_index = block
        return self._block[row]

    def _calc(self, context, output):
        output.SetFromVector(self.sample(round(context.get_time() / self._period)))
