"""Desired TCP pose from a commanded velocity, shaped at the walls (DLR paper, eqs. 5, 6)."""

import dataclasses
import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import sqrt
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import ScenarioError, check_number, check_numbers
from .robot_model import _scalars, quaternion_error, quaternion_exp, quaternion_multiply

__all__ = ["DesiredPoseIntegrator", "DesiredPoseIntegrator_", "DesiredPoseIntegratorParams",
           "desired_pose_initial_state", "desired_pose_step", "speed_limit_at"]


@dataclasses.dataclass(frozen=True)
class DesiredPoseIntegratorParams:
    gain: float = 1.0
    """k of eq. (5): desired-pose velocity per unit commanded velocity."""
    speed_limit: float = 0.25
    """Commands faster than this (m/s) are scaled down to it."""
    angular_speed_limit: float = 0.6
    """Same for the angular velocity, rad/s."""
    max_command: float = 2.0
    """A linear command above this (m/s) is absurd: treated as zero and counted."""
    max_angular_command: float = 6.0
    """An angular command above this (rad/s) is absurd: treated as zero and counted."""
    max_offset: float = 0.05
    """x_d stays within this distance (m) of x: a blocked arm does not wind up."""
    max_angle_offset: float = 0.3
    """R_d stays within this angle (rad) of R."""
    retract_speed: float = 0.05
    """Speed (m/s) of the retract reflex along the estimated contact direction."""
    retract_distance: float = 0.05
    """How far (m) the retract reflex moves the desired pose before holding."""
    period: float = 0.001
    """Update period (s): the 1 kHz control kernel."""
    slow_center: typing.Optional[typing.List[float]] = None
    """Centre of a slow zone around the user's head (world, m); None: none. Inside
    ``slow_radius`` of it the speed limit is ``slow_speed``, rising linearly to
    ``speed_limit`` over ``slow_ramp`` beyond (ISO/TS 15066 power and force limiting: a
    transient contact's force grows with the speed, v √(μ k); no reflex acts before it)."""
    slow_radius: float = 0.35
    slow_ramp: float = 0.1
    slow_speed: float = 0.08
    """m/s: the face's 65 N at v √(μ k) with the arm's μ ≈ 4 kg (measured) and the face's
    k = 75 N/mm is 0.12 m/s; this keeps a third of margin."""

    def check(self, where: str, key: str) -> None:
        for f in dataclasses.fields(self):
            if f.name == "slow_center":
                continue
            check_number(where, f"{key}.{f.name}", getattr(self, f.name), low=0.0,
                         low_open=f.name in ("period", "max_offset", "max_angle_offset",
                                             "slow_ramp", "slow_speed"))
        if self.slow_center is not None:
            check_numbers(where, f"{key}.slow_center", self.slow_center, 3)
            if self.slow_speed > self.speed_limit:
                raise ScenarioError(f"{where}: {key}.slow_speed: expected at most speed_limit "
                                    f"({self.speed_limit}), got {self.slow_speed}")


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


STATE_SIZE = 13
"""[X_WT_desired (7), rejected count, reflex latched (0/1), retracted distance,
blocked direction (3)]."""


def desired_pose_initial_state(X_WT) -> np.ndarray:
    """The integrator's state at initialization: the desired pose is the measured one."""
    X_WT = np.asarray(X_WT)
    return np.concatenate([X_WT, X_WT[:6] * 0.0])


def release_blocked(state, port, context) -> None:
    """Clears the blocked direction in ``state`` (the integrator's, first in the vector) in
    place while the optional ``release_block`` input ``port`` is ≥ 0.5."""
    if port.HasValue(context) and _value(port.Eval(context)[0]) >= 0.5:
        state[10:13] = 0.0


def speed_limit_at(p: DesiredPoseIntegratorParams, x) -> float:
    """The linear speed limit with the TCP at ``x`` (its float value: the limit is a bound,
    not a law to differentiate)."""
    if p.slow_center is None:
        return p.speed_limit
    d = math.sqrt(sum((_value(a) - c) ** 2 for a, c in zip(x, p.slow_center)))
    rise = min(1.0, max(0.0, (d - p.slow_radius) / p.slow_ramp))
    return p.slow_speed + (p.speed_limit - p.slow_speed) * rise


def desired_pose_step(state, X_WT, V_WT_commanded, f_V, collision,
                      p: DesiredPoseIntegratorParams) -> np.ndarray:
    """The law of :class:`DesiredPoseIntegrator` (eqs. D5, D6 and the reflexes), one period.

    Args:
        state: the 13-vector ``[X_WT_desired (7), rejected, latched, retracted,
            blocked (3)]``.
        X_WT: the measured TCP pose ``[qw, qx, qy, qz, x, y, z]``.
        V_WT_commanded: the commanded TCP velocity [ω; v] (world).
        f_V: the total wall force (3,).
        collision: ``[level, d_x, d_y, d_z]`` from the detector.
        p: the parameters.

    Returns:
        The next state (any scalar type: float or AutoDiffXd as the inputs).
    """
    # Written on lists of Python scalars (floats, or AutoDiffXd): on 3-vectors each numpy
    # call costs more than the arithmetic it does.
    dt = p.period
    state = _scalars(state)
    book = state[7:]
    pose = _scalars(X_WT)
    q, x = pose[:4], pose[4:7]
    q_d, p_d = state[:4], state[4:7]
    command = _scalars(V_WT_commanded)
    values = [_value(c) for c in command]
    w_abs2, v_abs2 = _dot(values[:3], values[:3]), _dot(values[3:], values[3:])
    if (not (math.isfinite(w_abs2) and math.isfinite(v_abs2))
            or v_abs2 > p.max_command ** 2 or w_abs2 > p.max_angular_command ** 2):
        # Never integrated: a fresh zero (NaN·0 is NaN, and no derivatives).
        command = [0.0] * 6
        w_abs2 = v_abs2 = 0.0
        book[0] += 1.0
    w, v = command[:3], command[3:]
    limit = speed_limit_at(p, x)
    if v_abs2 > limit ** 2:
        v = _scale(v, limit / _sqrt(_dot(v, v)))
    if w_abs2 > p.angular_speed_limit ** 2:
        w = _scale(w, p.angular_speed_limit / _sqrt(_dot(w, w)))
    v, w = _scale(v, p.gain), _scale(w, p.gain)

    collision = _scalars(collision)
    level = _value(collision[0])
    direction = collision[1:4]
    blocked = book[3:6]
    if level >= 1.0:
        if book[1] == 0.0:  # onset: stop where the arm is
            q_d, p_d = q, x
            book[1] = 1.0
        book[3:6] = blocked = direction
        if level >= 2.0:
            w = _scale(w, 0.0)
            if book[2] < p.retract_distance:
                v = _scale(direction, p.retract_speed)
                book[2] += p.retract_speed * dt
            else:
                v = _scale(v, 0.0)
    else:
        book[1] = book[2] = 0.0
    if level < 2.0 and _value(_dot(blocked, blocked)) > 0.0:
        # After a contact, commands into it stay blocked until the user moves away.
        # (The whole command: removing only its component along the estimated
        # direction would let an estimate a few degrees off creep into the contact.)
        if _value(_dot(v, blocked)) < 0.0:
            v, w = _scale(v, 0.0), _scale(w, 0.0)
        elif level < 1.0 and _value(_dot(v, blocked)) > 0.0:
            book[3:6] = _scale(blocked, 0.0)

    f_V = _scalars(f_V)
    f2 = _dot(f_V, f_V)
    if _value(f2) > 0.0 and _value(_dot(f_V, v)) < 0.0:  # eq. (6)
        n = _scale(f_V, 1.0 / _sqrt(f2))
        v = _sub(v, _scale(n, _dot(v, n)))

    p_d = [a + b * dt for a, b in zip(p_d, v)]
    q_d = quaternion_multiply(quaternion_exp(_scale(w, dt)), q_d).tolist()
    offset = _sub(p_d, x)
    d2 = _dot(offset, offset)
    if _value(d2) > p.max_offset ** 2:
        p_d = [a + b * (p.max_offset / _sqrt(d2)) for a, b in zip(x, offset)]
    e = quaternion_error(q_d, q).tolist()
    e2 = _dot(e, e)
    if _value(e2) > p.max_angle_offset ** 2:
        q_d = quaternion_multiply(quaternion_exp(_scale(e, p.max_angle_offset / _sqrt(e2))),
                                  q).tolist()
    norm = _sqrt(_dot(q_d, q_d) + q_d[3] * q_d[3])  # _dot takes three
    if _value(q_d[0]) < 0:
        norm = -norm
    return np.array([c / norm for c in q_d] + p_d + book)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _scale(a, k):
    return [a[0] * k, a[1] * k, a[2] * k]


def _sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def _sqrt(x):
    return math.sqrt(x) if isinstance(x, float) else sqrt(x)


@TemplateSystem.define("DesiredPoseIntegrator_", T_list=[float, AutoDiffXd])
def DesiredPoseIntegrator_(T):

    class Impl(LeafSystem_[T]):
        """Integrates the commanded TCP velocity into the desired pose (eqs. D5, D6).

        .. pydrake_system::

            name: DesiredPoseIntegrator
            input_ports:
            - V_WT_commanded
            - X_WT
            - wall_wrench
            - collision
            - release_block (optional)
            output_ports:
            - X_WT_desired
            - rejected_inputs

        Every period dt (1 ms), with the commanded velocity V = [ω; v] (world frame)::

            V ← 0 and rejected += 1   if V is not finite or ‖v‖ > v_absurd or ‖ω‖ > ω_absurd
            v ← v·min(1, v_lim/‖v‖), ω likewise                   (speed limits)
            v ← v − (v·n) n   if f_V ≠ 0 and f_V·v < 0, n = f_V/‖f_V‖      (eq. 6)
            p_d ← p_d + k v dt,   R_d ← exp(k ω dt) R_d                        (eq. 5)
            ‖p_d − p‖ ≤ r_max,  ∠(R_d Rᵀ) ≤ θ_max                  (no wind-up when blocked)

        The printed eq. (6) lacks a velocity factor; this is its meaning: the equilibrium never
        moves into a wall, motion along the wall stays free. ``collision`` is
        ``[level, d_x, d_y, d_z]`` from the :class:`CollisionDetector`, d the unit direction
        of the estimated external force. Level 1 (contact): at its onset the desired pose is
        set to the measured pose (stop), and commands into the contact (v·d < 0) are dropped
        — also after the contact ends, until a command moves away from it (v·d > 0), or until
        the optional ``release_block`` input is ≥ 0.5 (the planner's word that the contact is
        resolved: e.g. the bottle the hand pushed is now held by a valid grasp).
        Level 2 (collision): the desired pose retracts along d at the retract speed for the
        retract distance, then holds; commands are ignored. ``X_WT_desired`` is
        ``[qw, qx, qy, qz, x, y, z]``, the first part of the state, set to the measured pose at
        initialization.
        """

        def _construct(self, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params or DesiredPoseIntegratorParams()
            self._params = params
            self._command = self.DeclareVectorInputPort(name="V_WT_commanded", size=6)
            self._pose = self.DeclareVectorInputPort(name="X_WT", size=7)
            self._wrench = self.DeclareVectorInputPort(name="wall_wrench", size=6)
            self._collision = self.DeclareVectorInputPort(name="collision", size=4)
            self._release = self.DeclareVectorInputPort(name="release_block", size=1)
            # One state group (Linearize needs that): [X_WT_desired (7), rejected count,
            # reflex latched (0/1), retracted distance, blocked direction (3)].
            self._index = self.DeclareDiscreteState(
                model_vector=BasicVector_[T]([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] + [0.0] * 6))
            self._desired = self.DeclareVectorOutputPort(
                name="X_WT_desired", size=7, calc=self._calc_desired,
                prerequisites_of_calc={self.xd_ticket()})
            self._rejected = self.DeclareVectorOutputPort(
                name="rejected_inputs", size=1, calc=self._calc_rejected,
                prerequisites_of_calc={self.xd_ticket()})
            self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def get_input_port_V_WT_commanded(self):
            return self._command

        def get_input_port_X_WT(self):
            return self._pose

        def get_input_port_wall_wrench(self):
            return self._wrench

        def get_input_port_collision(self):
            return self._collision

        def get_input_port_release_block(self):
            return self._release

        def get_output_port_X_WT_desired(self):
            return self._desired

        def get_output_port_rejected_inputs(self):
            return self._rejected

        def _calc_desired(self, context, output):
            output.SetFromVector(context.get_discrete_state(self._index).CopyToVector()[:7])

        def _calc_rejected(self, context, output):
            output.SetFromVector([context.get_discrete_state(self._index).CopyToVector()[7]])

        def _initialize(self, context, discrete_state):
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                desired_pose_initial_state(self._pose.Eval(context)))

        def _update(self, context, discrete_state):
            state = context.get_discrete_state(self._index).CopyToVector()
            release_blocked(state, self._release, context)
            discrete_state.get_mutable_vector(self._index).SetFromVector(desired_pose_step(
                state, self._pose.Eval(context),
                self._command.Eval(context), self._wrench.Eval(context)[3:],
                self._collision.Eval(context), self._params))

    return Impl


DesiredPoseIntegrator = DesiredPoseIntegrator_[None]
