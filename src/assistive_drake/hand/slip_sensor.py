"""A slip sensor: the object's velocity relative to a finger pad along gravity."""

# No `from __future__ import annotations`: yaml_load_typed reads SlipSensorParams' types.

import dataclasses
import math
import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from ..noise import draws_at
from ..validation import ScenarioError, check_number

__all__ = ["SlipSensor", "SlipSensorParams"]

_BLOCK = 1024  # random draws are made in blocks of this many samples


def _cross(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@dataclasses.dataclass(frozen=True)
class SlipSensorParams:
    """Parameters of :class:`SlipSensor`."""
    finger_frame: str = "left_pad"
    """Frame at the centre of the pad face (in the gripper's model instance); its body's
    joint is the finger's slide joint."""
    contact_threshold_N: float = 0.05
    """The sensor sits in the pad: it reads 0 (no slip) while the pad presses on nothing,
    i.e. its finger's normal force is below this, N."""
    deadband: float = 5.0e-4
    """Resolution, m/s: readings within ±deadband read 0 and larger ones are reduced by it
    (a dead zone). It must exceed the creep of a held object in Drake's regularised friction
    plus the noise, or creep would wind the estimates up: in the slip rig a bottle held 5%
    above its minimum force creeps at ≈ 0.03 mm/s with a stiction tolerance of 1e-5 m/s
    (≈ 0.3 mm/s with Drake's default 1e-4 m/s)."""
    noise_std: float = 1.0e-4
    """Standard deviation of the white Gaussian noise added before the dead zone, m/s."""
    dropout_rate: float = 0.0
    """Random dropouts: expected number of dropouts per second (each reads NaN)."""
    dropout_duration_s: float = 0.02
    """Length of a random dropout, s."""
    dropout_windows: typing.List[typing.List[float]] = dataclasses.field(default_factory=list)
    """Scheduled dropouts [[t_start, t_end], ...], s: the sensor reads NaN inside them."""
    period: float = 0.001
    """Sampling period, s (the 1 kHz kernel)."""

    def check(self, where: str, key: str) -> None:
        for name in ("deadband", "noise_std", "dropout_rate", "dropout_duration_s",
                     "contact_threshold_N"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)
        for i, window in enumerate(self.dropout_windows):
            if len(window) != 2:
                raise ScenarioError(f"{where}: {key}.dropout_windows[{i}]: expected "
                                    f"[t_start, t_end], got {window!r}")
            check_number(where, f"{key}.dropout_windows[{i}][0]", window[0], low=0.0)
            check_number(where, f"{key}.dropout_windows[{i}][1]", window[1], low=window[0])


class SlipSensor(LeafSystem):
    """Velocity of the grasped object relative to a finger pad along gravity, with noise,
    a resolution (dead zone) and dropouts.

    .. pydrake_system::

        name: SlipSensor
        input_ports:
        - body_poses
        - body_spatial_velocities
        - generalized_contact_forces
        output_ports:
        - slip_velocity
        - true_slip_velocity

    With P the pad frame's origin, O the object, ĝ the unit gravity vector::

        v = ĝ · (v_W,OP − v_W,P)          (v_W,OP: the object's material point at P)
        v_meas[k+1] = dz(v[k] + n[k]),    dz(x) = sign(x)·max(|x| − d, 0),  n ~ N(0, σ²)

    positive when the object slides down out of the fingers. The sensor is in the pad: it
    reads 0 while the pad's normal force F = −τ_c[finger joint] (from the gripper instance's
    ``generalized_contact_forces``) is below ``contact_threshold_N``, since there is then no
    surface under it to track. ``slip_velocity`` is NaN during
    a dropout (scheduled windows, or random ones starting with probability rate·period per
    sample); ``true_slip_velocity`` is v without noise, dead zone or dropouts (for analysis).
    Both are held one period (state outputs). The randomness of sample k is entry k mod 1024
    of the draws of ``numpy.random.Generator(Philox(key=seed, counter=k // 1024))``: a run is
    reproducible bit for bit, whatever order contexts are simulated in.

    Args:
        plant: the finalized plant whose ``body_poses`` / ``body_spatial_velocities`` ports
            feed the inputs.
        object_body: the grasped body (e.g. ``bottle_link``).
        model_instance: the gripper's model instance (holds ``params.finger_frame``).
        params: :class:`SlipSensorParams`.
        seed: seed of the noise and dropouts.
    """

    def __init__(self, plant: MultibodyPlant, object_body, model_instance,
                 params: SlipSensorParams = None, seed: int = 0):
        super().__init__()
        params = SlipSensorParams() if params is None else params
        for name in ("deadband", "noise_std", "dropout_rate", "dropout_duration_s", "period",
                     "contact_threshold_N"):
            value = getattr(params, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"SlipSensor: {name} must be a finite number >= 0, "
                                 f"got {value!r}")
        if params.period <= 0:
            raise ValueError("SlipSensor: period must be > 0 s")
        if int(seed) != seed or seed < 0:
            raise ValueError(f"SlipSensor: seed must be an integer >= 0, got {seed}")
        if not plant.HasFrameNamed(params.finger_frame, model_instance):
            raise ValueError(f"SlipSensor: no frame '{params.finger_frame}' in model instance "
                             f"'{plant.GetModelInstanceName(model_instance)}'")
        g = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
        if not np.linalg.norm(g) > 0:
            raise ValueError("SlipSensor: the plant has no gravity, so no slip direction")
        frame = plant.GetFrameByName(params.finger_frame, model_instance)
        self._g_hat = g / np.linalg.norm(g)
        self._finger = int(frame.body().index())
        self._X_BP = frame.GetFixedPoseInBodyFrame()
        self._object = int(object_body.index())
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(model_instance)
                  if plant.get_joint(j).child_body().index() == frame.body().index()
                  and plant.get_joint(j).num_velocities() == 1]
        if not joints:
            raise ValueError(f"SlipSensor: the body of '{params.finger_frame}' has no "
                             f"one-dof joint (the finger's slide)")
        order = plant.GetVelocitiesFromArray(model_instance,
                                             np.arange(plant.num_velocities(), dtype=float))
        self._joint_index = int(np.flatnonzero(order == joints[0].velocity_start())[0])
        self._params, self._seed = params, int(seed)
        self._block = (-1, None, None)
        self._dropout_samples = max(1, int(round(params.dropout_duration_s / params.period)))
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=AbstractValue.Make([RigidTransform()]))
        self._velocities = self.DeclareAbstractInputPort(
            name="body_spatial_velocities",
            model_value=AbstractValue.Make([SpatialVelocity()]))
        self._contact = self.DeclareVectorInputPort(
            name="generalized_contact_forces", size=plant.num_velocities(model_instance))
        measured = self.DeclareDiscreteState(num_state_variables=1)
        true = self.DeclareDiscreteState(num_state_variables=1)
        # samples left in a random dropout
        self._remaining = self.DeclareDiscreteState(num_state_variables=1)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)
        self._slip = self.DeclareStateOutputPort(name="slip_velocity", state_index=measured)
        self._true = self.DeclareStateOutputPort(name="true_slip_velocity", state_index=true)

    @property
    def params(self) -> SlipSensorParams:
        return self._params

    def get_input_port_body_poses(self):
        return self._poses

    def get_input_port_body_spatial_velocities(self):
        return self._velocities

    def get_input_port_generalized_contact_forces(self):
        return self._contact

    def get_output_port_slip_velocity(self):
        return self._slip

    def get_output_port_true_slip_velocity(self):
        return self._true

    def relative_velocity(self, poses, velocities) -> float:
        """v = ĝ · (v_W,OP − v_W,P) from the plant's body poses and spatial velocities."""
        X_WF, V_WF = poses[self._finger], velocities[self._finger]
        X_WO, V_WO = poses[self._object], velocities[self._object]
        p_WP = (X_WF @ self._X_BP).translation()
        # ĝ·(v_O + ω_O × r_O − v_F − ω_F × r_F) = ĝ·(v_O − v_F) + (r_O × ĝ)·ω_O − (r_F × ĝ)·ω_F
        g = self._g_hat
        r_O, r_F = p_WP - X_WO.translation(), p_WP - X_WF.translation()
        return float(g @ (V_WO.translational() - V_WF.translational())
                     + _cross(r_O, g) @ V_WO.rotational() - _cross(r_F, g) @ V_WF.rotational())

    def dead_zone(self, x: float) -> float:
        """dz(x) = sign(x)·max(|x| − deadband, 0)."""
        return math.copysign(max(abs(x) - self._params.deadband, 0.0), x)

    def _draws(self, k: int) -> tuple[float, float]:
        """(noise, uniform) of sample k: entries of the block k // BLOCK of
        ``Generator(Philox(key=seed, counter=block))`` (cached: no state outside the context)."""
        p = self._params
        if p.noise_std == 0 and p.dropout_rate == 0:
            return 0.0, 1.0
        block, i = divmod(int(k), _BLOCK)
        if self._block[0] != block:
            rng = draws_at(self._seed, block)
            self._block = (block, rng.standard_normal(_BLOCK), rng.random(_BLOCK))
        return p.noise_std * self._block[1][i], self._block[2][i]

    def _update(self, context, discrete_state):
        p = self._params
        t = context.get_time()
        k = int(round(t / p.period))
        v = self.relative_velocity(self._poses.Eval(context), self._velocities.Eval(context))
        noise, u = self._draws(k)
        remaining = int(context.get_discrete_state(self._remaining).get_value()[0])
        if remaining > 0:
            dropout, remaining = True, remaining - 1
        elif p.dropout_rate > 0 and u < p.dropout_rate * p.period:
            dropout, remaining = True, self._dropout_samples - 1
        else:
            dropout = False
        if any(t0 <= t < t1 for t0, t1 in p.dropout_windows):
            dropout = True
        touching = -self._contact.Eval(context)[self._joint_index] >= p.contact_threshold_N
        measured = (math.nan if dropout else self.dead_zone(v + noise) if touching else 0.0)
        discrete_state.get_mutable_vector(0).SetAtIndex(0, measured)
        discrete_state.get_mutable_vector(1).SetAtIndex(0, v)
        discrete_state.get_mutable_vector(2).SetAtIndex(0, float(remaining))
