"""The non-holonomic differential-drive base (Mobi paper eq. 11): a drive."""

# No `from __future__ import annotations`: yaml_load_typed reads DiffDriveParams' real types.

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import cos, sin
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number, check_numbers

__all__ = ["DiffDriveBase", "DiffDriveBase_", "DiffDriveParams"]


@dataclasses.dataclass(frozen=True)
class DiffDriveParams:
    """Parameters of :class:`DiffDriveBase` (defaults: the ``mobile_base`` model)."""
    wheel_radius: float = 0.10
    """m."""
    track_width: float = 0.56
    """Distance between the wheels' contact points, m."""
    max_speed: float = 0.5
    """|v| limit, m/s."""
    max_angular_speed: float = 1.0
    """|ω| limit, rad/s."""
    max_acceleration: float = 0.5
    """|v̇| limit, m/s² (the arm rides on the base)."""
    max_angular_acceleration: float = 1.0
    """|ω̇| limit, rad/s²."""
    initial_pose: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0,
                                                                                  0.0])
    """[x, y, θ] at t = 0 (odometry frame = world)."""
    period: float = 0.001
    """Update period, s."""

    def check(self, where: str, key: str) -> None:
        for name in ("wheel_radius", "track_width", "max_speed", "max_angular_speed",
                     "max_acceleration", "max_angular_acceleration", "period"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        check_numbers(where, f"{key}.initial_pose", self.initial_pose, 3, what=" [x, y, θ]")


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _limit(x, bound):
    """x clipped to ±bound (bound a float), keeping the scalar type."""
    if _value(x) > bound:
        return x * 0.0 + bound
    if _value(x) < -bound:
        return x * 0.0 - bound
    return x


@TemplateSystem.define("DiffDriveBase_", T_list=[float, AutoDiffXd])
def DiffDriveBase_(T):

    class Impl(LeafSystem_[T]):
        """A differential-drive base: commanded (v, ω) → planar pose and wheel angles.

        .. pydrake_system::

            name: DiffDriveBase
            input_ports:
            - v_command
            output_ports:
            - base_pose
            - velocity
            - desired_state

        The non-holonomic kinematics of Mobi's eq. (11), ṗ_m = J_m q̇_m with q̇_m = (v, ω),
        p_m = (x, y, θ), J_m = [cos θ 0; sin θ 0; 0 1] (the planar rows), and the wheels'
        rates φ̇_L,R = (v ∓ ω W/2)/r. Every period dt, with the command rate-limited and
        saturated (|v̇| ≤ a_max, |v| ≤ v_max, likewise ω)::

            v ← v + clip(sat(v_cmd) − v, ±a_max dt),   ω likewise
            x ← x + v cos θ dt,  y ← y + v sin θ dt,  θ ← θ + ω dt,  φ_L,R ← φ_L,R + φ̇_L,R dt

        A non-finite command counts as (0, 0). ``base_pose`` is [x, y, θ] (the odometry,
        exact here), ``velocity`` [v, ω], ``desired_state`` the plant's desired state of the
        base's joints [x, y, θ, φ_L, φ_R, ẋ, ẏ, θ̇, φ̇_L, φ̇_R] (for PD-actuated planar slides,
        as in ``mobile_base_planar.sdf``).
        """

        def _construct(self, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = params = params or DiffDriveParams()
            self._command = self.DeclareVectorInputPort(name="v_command", size=2)
            x0 = list(params.initial_pose) + [0.0, 0.0, 0.0, 0.0]  # + φ_L, φ_R, v, ω
            self._index = self.DeclareDiscreteState(model_vector=BasicVector_[T](x0))
            self._pose = self.DeclareVectorOutputPort(
                name="base_pose", size=3, calc=self._calc_pose,
                prerequisites_of_calc={self.xd_ticket()})
            self._velocity = self.DeclareVectorOutputPort(
                name="velocity", size=2, calc=self._calc_velocity,
                prerequisites_of_calc={self.xd_ticket()})
            self._desired = self.DeclareVectorOutputPort(
                name="desired_state", size=10, calc=self._calc_desired,
                prerequisites_of_calc={self.xd_ticket()})
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def get_input_port_v_command(self):
            return self._command

        def get_output_port_base_pose(self):
            return self._pose

        def get_output_port_velocity(self):
            return self._velocity

        def get_output_port_desired_state(self):
            return self._desired

        def wheel_rates(self, v, w):
            p = self._params
            return ((v - w * p.track_width / 2) / p.wheel_radius,
                    (v + w * p.track_width / 2) / p.wheel_radius)

        def _state(self, context):
            return context.get_discrete_state(self._index).CopyToVector()

        def _calc_pose(self, context, output):
            output.SetFromVector(self._state(context)[:3])

        def _calc_velocity(self, context, output):
            output.SetFromVector(self._state(context)[5:7])

        def _calc_desired(self, context, output):
            x, y, theta, phi_l, phi_r, v, w = self._state(context)
            rate_l, rate_r = self.wheel_rates(v, w)
            output.SetFromVector(np.array([x, y, theta, phi_l, phi_r, v * cos(theta),
                                           v * sin(theta), w, rate_l, rate_r]))

        def _update(self, context, discrete_state):
            p = self._params
            dt = p.period
            x, y, theta, phi_l, phi_r, v, w = self._state(context)
            command = self._command.Eval(context)
            if not all(np.isfinite(_value(c)) for c in command):
                command = [T(0.0), T(0.0)]
            v_cmd = _limit(command[0], p.max_speed)
            w_cmd = _limit(command[1], p.max_angular_speed)
            v = v + _limit(v_cmd - v, p.max_acceleration * dt)
            w = w + _limit(w_cmd - w, p.max_angular_acceleration * dt)
            rate_l, rate_r = self.wheel_rates(v, w)
            discrete_state.get_mutable_vector(self._index).SetFromVector(np.array([
                x + v * cos(theta) * dt, y + v * sin(theta) * dt, theta + w * dt,
                phi_l + rate_l * dt, phi_r + rate_r * dt, v, w]))

    return Impl


DiffDriveBase = DiffDriveBase_[None]
