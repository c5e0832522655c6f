"""A force sensor on one finger of the parallel gripper: the normal force the pad applies."""

# No `from __future__ import annotations`: yaml_load_typed reads FingerForceSensorParams' types.

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from ..noise import draws_at
from ..validation import check_number

__all__ = ["FingerForceSensor", "FingerForceSensorParams"]

_BLOCK = 1024  # noise is drawn in blocks of this many samples


@dataclasses.dataclass(frozen=True)
class FingerForceSensorParams:
    """Parameters of :class:`FingerForceSensor`."""
    joint: str = "left_finger_slide"
    """The finger's slide joint (in the gripper's model instance) whose force is read."""
    noise_std_N: float = 0.01
    """Standard deviation of the white Gaussian noise of each reading, N (a FlexiForce-type
    sensor of the UCF-MANUS gripper resolves about 10 mN)."""
    gain_bias: float = 0.0
    """Calibration error of the gain: the reading is (1 + gain_bias)·F (0.2 reads 20% high)."""
    offset_N: float = 0.0
    """Calibration offset, N, added to every reading."""
    period: float = 0.001
    """Sampling period, s (the 1 kHz kernel)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.noise_std_N", self.noise_std_N, low=0.0)
        check_number(where, f"{key}.gain_bias", self.gain_bias, low=-1.0, low_open=True)
        check_number(where, f"{key}.offset_N", self.offset_N)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


class FingerForceSensor(LeafSystem):
    """Normal force of one gripper finger on the grasped object, sampled at the kernel rate.

    .. pydrake_system::

        name: FingerForceSensor
        input_ports:
        - generalized_contact_forces
        output_ports:
        - measured_force

    The finger slides on a prismatic joint whose axis is the pad's normal (``gripper2``:
    positive closes), so the contact force pressing on the pad enters the plant's generalized
    contact forces of that joint as −F. The reading (DESIGN.md §5.2, "a force sensor on one
    finger")::

        F_meas[k+1] = (1 + b)·F[k] + F_0 + n[k],    F = −τ_c[joint],   n ~ N(0, σ²)

    with b the gain calibration error (``gain_bias``), F_0 the offset. A reading is held one
    period (state output). The noise of sample k is entry k mod 1024 of the normal draws of
    ``numpy.random.Generator(Philox(key=seed, counter=k // 1024))``: reproducible bit for
    bit whatever order contexts are simulated in (the cached block is not state).

    Args:
        plant: the finalized plant (for the joint's index among its model instance's
            velocities, the layout of ``get_generalized_contact_forces_output_port``).
        model_instance: the gripper's model instance.
        params: :class:`FingerForceSensorParams`.
        seed: seed of the noise (from the scenario's ``simulation.seed``).
    """

    def __init__(self, plant: MultibodyPlant, model_instance, params: FingerForceSensorParams
                 = None, seed: int = 0):
        super().__init__()
        params = FingerForceSensorParams() if params is None else params
        for name in ("noise_std_N", "offset_N", "gain_bias", "period"):
            if not math.isfinite(getattr(params, name)):
                raise ValueError(f"FingerForceSensor: {name} must be finite")
        if params.noise_std_N < 0 or params.period <= 0 or params.gain_bias <= -1:
            raise ValueError("FingerForceSensor: need noise_std_N >= 0, period > 0 and "
                             "gain_bias > -1")
        if int(seed) != seed or seed < 0:
            raise ValueError(f"FingerForceSensor: seed must be an integer >= 0, got {seed}")
        if not plant.HasJointNamed(params.joint, model_instance):
            raise ValueError(f"FingerForceSensor: no joint '{params.joint}' in model instance "
                             f"'{plant.GetModelInstanceName(model_instance)}'")
        joint = plant.GetJointByName(params.joint, model_instance)
        if joint.num_velocities() != 1:
            raise ValueError(f"FingerForceSensor: joint '{params.joint}' must have one dof")
        order = plant.GetVelocitiesFromArray(model_instance,
                                             np.arange(plant.num_velocities(), dtype=float))
        self._index = int(np.flatnonzero(order == joint.velocity_start())[0])
        self._params, self._seed = params, int(seed)
        self._block = (-1, None)
        self._contact = self.DeclareVectorInputPort(
            name="generalized_contact_forces", size=plant.num_velocities(model_instance))
        state = self.DeclareDiscreteState(num_state_variables=1)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)
        self._measured = self.DeclareStateOutputPort(name="measured_force", state_index=state)

    @property
    def params(self) -> FingerForceSensorParams:
        return self._params

    @property
    def index(self) -> int:
        """Index of the finger's joint in the model instance's generalized forces."""
        return self._index

    def get_input_port_generalized_contact_forces(self):
        return self._contact

    def get_output_port_measured_force(self):
        return self._measured

    def true_force(self, generalized_contact_forces) -> np.ndarray:
        """F = −τ_c[joint] of a (…, n) array of the instance's generalized contact forces."""
        return -np.asarray(generalized_contact_forces)[..., self._index]

    def noise(self, k: int) -> float:
        """The noise of sample ``k`` (k = round(t / period)): entry k mod 1024 of the normal
        draws of ``Generator(Philox(key=seed, counter=k // 1024))`` (cached)."""
        if self._params.noise_std_N == 0:
            return 0.0
        block, i = divmod(int(k), _BLOCK)
        if self._block[0] != block:
            rng = draws_at(self._seed, block)
            self._block = (block, rng.standard_normal(_BLOCK))
        return float(self._params.noise_std_N * self._block[1][i])

    def _update(self, context, discrete_state):
        p = self._params
        force = -self._contact.Eval(context)[self._index]
        k = int(round(context.get_time() / p.period))
        discrete_state.get_mutable_vector(0).SetAtIndex(
            0, (1.0 + p.gain_bias) * force + p.offset_N + self.noise(k))
