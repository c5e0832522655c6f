"""Position-based visual servoing of the mobile base (Mobi paper eqs. 12–15, Algorithm 2)."""

# No `from __future__ import annotations`: yaml_load_typed reads BaseServoParams' real types.

import dataclasses
import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import atan2, cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number, check_numbers

__all__ = ["BaseServoParams", "BaseVisualServo", "BaseVisualServo_", "base_error",
           "theta_u_interaction"]


@dataclasses.dataclass(frozen=True)
class BaseServoParams:
    """Parameters of :class:`BaseVisualServo` (thresholds: Algorithm 2)."""
    gain: float = 0.8
    """λ of eq. (13a), 1/s."""
    weights: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0] * 6)
    """Tracking weights W_m = diag(w1..w6) of eq. (15), on [ẋ, ẏ, ż, θ̇x, θ̇y, θ̇z]."""
    position_threshold: float = 0.005
    """|e(0)|, |e(1)| below this (m): position reached (Algorithm 2)."""
    orientation_threshold: float = 0.01
    """|e(5)| below this (rad) too: done (Algorithm 2)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True, high=100.0)
        check_numbers(where, f"{key}.weights", self.weights, 6, low=0.0)
        check_number(where, f"{key}.position_threshold", self.position_threshold, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.orientation_threshold", self.orientation_threshold,
                     low=0.0, low_open=True)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _wrap(angle, half_period=math.pi):
    """angle wrapped into (−h, h] by whole periods 2h, keeping the scalar type."""
    k = math.floor((_value(angle) + half_period) / (2 * half_period))
    wrapped = angle - 2 * half_period * k
    if _value(wrapped) <= -half_period:
        wrapped = wrapped + 2 * half_period
    return wrapped


def theta_u_interaction(theta_u) -> np.ndarray:
    """L_θu = I − (θ/2)[u]× + (1 − sinc θ / sinc²(θ/2)) [u]²× (Chaumette & Hutchinson 2006);
    float only. L_θu θu = θu, so L_θu⁻¹ θu = θu: the laws below use that identity."""
    theta_u = np.asarray(theta_u, dtype=float)
    theta = np.linalg.norm(theta_u)
    if theta < 1e-12:
        return np.eye(3)
    u = theta_u / theta
    U = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    sinc = np.sinc(theta / np.pi)
    sinc_half = np.sinc(theta / 2 / np.pi)
    return np.eye(3) - theta / 2 * U + (1 - sinc / sinc_half**2) * U @ U


def base_error(pose, goal) -> np.ndarray:
    """e = s − s* = (m*t_m, θu) of eq. (12): the base pose m = [x, y, θ] in the desired frame
    m* = [x*, y*, θ*]: [t_x, t_y, 0, 0, 0, θ − θ*] (θ − θ* wrapped into (−π, π])."""
    dx, dy = pose[0] - goal[0], pose[1] - goal[1]
    c, s = cos(goal[2]), sin(goal[2])
    zero = dx * 0.0
    return np.array([c * dx + s * dy, -s * dx + c * dy, zero, zero, zero,
                     _wrap(pose[2] - goal[2])])


@TemplateSystem.define("BaseVisualServo_", T_list=[float, AutoDiffXd])
def BaseVisualServo_(T):

    class Impl(LeafSystem_[T]):
        """The base's (v, ω) that brings its pose m onto the desired pose m* (Algorithm 2).

        .. pydrake_system::

            name: BaseVisualServo
            input_ports:
            - base_pose
            - base_pose_desired
            output_ports:
            - v_command
            - done
            - error

        s = (m*t_m, θu), s* = 0, e = s − s* (eqs. 12, 13c); for the planar base
        e = [t_x, t_y, 0, 0, 0, φ] with φ the heading of m in m*. Algorithm 2:

            if |e0| < 0.005 and |e1| < 0.005:   if |e5| < 0.01: done, (v, ω) = 0
                                                 else: e5 = φ            (final heading)
            else:                                e5 = φ − atan(e1 / e0)  (face the goal)
            V = −λ L_e⁺ e,  L_e = [m*R_m 0; 0 L_θu]                      (eq. 13)
            (v, ω) = J_m(θ)⁺ W_m V_W                                      (eqs. 14, 15)

        L_e⁺ e = (m*R_mᵀ t, θu) exactly (m*R_m is a rotation and L_θu θu = θu), a velocity
        of the base in its own frame m; V_W is it in the world, where J_m(θ) = [cos θ 0;
        sin θ 0; 0 0; 0 0; 0 0; 0 1] (eq. 11b) maps (v, ω) and J_m⁺ = J_mᵀ. atan(e1/e0) is
        the direction of the line to the goal modulo π, so the base turns the short way onto
        that line and then drives forward or backward along it. ``base_pose`` and
        ``base_pose_desired`` are [x, y, θ] in the world (odometry frame); the desired pose
        comes from the object's pose by VVS. Non-finite (or absurd) inputs command zero.
        """

        def _construct(self, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = params = params or BaseServoParams()
            self._W = np.asarray(params.weights, dtype=float)
            self._pose = self.DeclareVectorInputPort(name="base_pose", size=3)
            self._goal = self.DeclareVectorInputPort(name="base_pose_desired", size=3)
            self._command = self.DeclareVectorOutputPort(name="v_command", size=2,
                                                         calc=self._calc_command)
            self._done = self.DeclareVectorOutputPort(name="done", size=1,
                                                      calc=self._calc_done)
            self._error = self.DeclareVectorOutputPort(name="error", size=6,
                                                       calc=self._calc_error)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def get_input_port_base_pose(self):
            return self._pose

        def get_input_port_base_pose_desired(self):
            return self._goal

        def get_output_port_v_command(self):
            return self._command

        def get_output_port_done(self):
            return self._done

        def get_output_port_error(self):
            return self._error

        def _inputs(self, context):
            pose, goal = self._pose.Eval(context), self._goal.Eval(context)
            values = np.array([_value(x) for x in np.r_[pose, goal]])
            # Non-finite or absurd (beyond 1000 km / rad) inputs are no pose.
            finite = bool(np.all(np.isfinite(values)) and np.all(np.abs(values) < 1e6))
            return pose, goal, finite

        def _calc_error(self, context, output):
            pose, goal, finite = self._inputs(context)
            output.SetFromVector(base_error(pose, goal) if finite else np.zeros(6))

        def _law(self, context):
            """((v, ω), done)."""
            p = self._params
            pose, goal, finite = self._inputs(context)
            if not finite:
                return np.array([T(0.0), T(0.0)]), False
            zero = pose[0] * 0.0
            e = base_error(pose, goal)
            at_position = (abs(_value(e[0])) < p.position_threshold
                           and abs(_value(e[1])) < p.position_threshold)
            if at_position:
                if abs(_value(e[5])) < p.orientation_threshold:
                    return np.array([zero, zero]), True
                heading_error = e[5]
            else:
                heading_error = _wrap(e[5] - _wrap(atan2(e[1], e[0]), math.pi / 2),
                                      math.pi / 2)
            # V_m = −λ L_e⁺ e: translation m*R_mᵀ t (R = Rz(φ)), rotation θu = (0, 0, e5).
            c, s = cos(e[5]), sin(e[5])
            v_mx = -p.gain * (c * e[0] + s * e[1])
            v_my = -p.gain * (-s * e[0] + c * e[1])
            w_mz = -p.gain * heading_error
            # In the world (R_Wm = Rz(θ)), weighted, then J_m(θ)⁺ = J_m(θ)ᵀ.
            theta = pose[2]
            ct, st = cos(theta), sin(theta)
            vx_w = self._W[0] * (ct * v_mx - st * v_my)
            vy_w = self._W[1] * (st * v_mx + ct * v_my)
            w_w = self._W[5] * w_mz
            return np.array([ct * vx_w + st * vy_w, w_w]), False

        def _calc_command(self, context, output):
            output.SetFromVector(self._law(context)[0])

        def _calc_done(self, context, output):
            output.SetFromVector([1.0 if self._law(context)[1] else 0.0])

    return Impl


BaseVisualServo = BaseVisualServo_[None]
