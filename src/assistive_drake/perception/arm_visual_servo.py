"""Position-based visual servoing of the arm's hand (Mobi paper eqs. 16–19, Algorithm 3)."""

# No `from __future__ import annotations`: yaml_load_typed reads ArmServoParams' real types.

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import sqrt
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..control.robot_model import quaternion_multiply, rotation_vector
from ..validation import check_number, check_numbers

__all__ = ["ArmServoParams", "ArmVisualServo", "ArmVisualServo_", "hand_error",
           "rotate"]


@dataclasses.dataclass(frozen=True)
class ArmServoParams:
    """Parameters of :class:`ArmVisualServo` (thresholds: Algorithm 3)."""
    gain: float = 1.0
    """λ of eq. (17a), 1/s."""
    weights: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0] * 6)
    """Tracking weights W_a = diag(w1..w6) of eq. (19), on [ẋ, ẏ, ż, θ̇x, θ̇y, θ̇z] (world)."""
    position_threshold: float = 0.01
    """|e(0..2)| below this (m) ..."""
    orientation_threshold: float = 0.02
    """... and |e(3..5)| below this (rad): done (Algorithm 3; the command keeps converging)."""
    max_speed: float = 0.15
    """The commanded linear speed is scaled down to this, m/s."""
    max_angular_speed: float = 0.4
    """And the angular one to this, rad/s."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True, high=100.0)
        check_numbers(where, f"{key}.weights", self.weights, 6, low=0.0)
        for name in ("position_threshold", "orientation_threshold", "max_speed",
                     "max_angular_speed"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _normalized(q):
    return q / sqrt(q @ q)


def rotate(q, v) -> np.ndarray:
    """R(q) v for a unit quaternion [w, x, y, z] (any scalar)."""
    w, u = q[0], np.asarray(q[1:])
    t = 2.0 * np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                        u[0] * v[1] - u[1] * v[0]])
    return np.asarray(v) + w * t + np.array([u[1] * t[2] - u[2] * t[1],
                                             u[2] * t[0] - u[0] * t[2],
                                             u[0] * t[1] - u[1] * t[0]])


def hand_error(X_WH, X_WH_goal) -> np.ndarray:
    """e = s − s* = (h*t_h, θu) of eq. (16): the hand's position in the goal frame h* and the
    rotation vector of h*R_h (poses [qw, qx, qy, qz, x, y, z])."""
    q, p = _normalized(np.asarray(X_WH[:4])), np.asarray(X_WH[4:7])
    q_g, p_g = _normalized(np.asarray(X_WH_goal[:4])), np.asarray(X_WH_goal[4:7])
    q_g_conj = np.concatenate([[q_g[0]], -q_g[1:]])
    t = rotate(q_g_conj, p - p_g)
    theta_u = rotation_vector(quaternion_multiply(q_g_conj, q))
    return np.concatenate([t, theta_u])


@TemplateSystem.define("ArmVisualServo_", T_list=[float, AutoDiffXd])
def ArmVisualServo_(T):

    class Impl(LeafSystem_[T]):
        """The hand's spatial velocity that brings its pose h onto the goal h* (Algorithm 3).

        .. pydrake_system::

            name: ArmVisualServo
            input_ports:
            - X_WT
            - X_WT_goal
            output_ports:
            - V_WT_commanded
            - done
            - error

        s = (h*t_h, θu), s* = 0, e = s − s* (eqs. 16, 17c), L_e = [h*R_h 0; 0 L_θu]::

            done = |e0..2| < 0.01 and |e3..5| < 0.02                (Algorithm 3)
            V_h = −λ L_e⁺ e = −λ (h*R_hᵀ t, θu)                    (eqs. 17a, 18)
            V_W = W_a (R_Wh V_h)                                     (eq. 19, world frame)

        so that v_W = −λ (p_h − p_h*) and ω_W = −λ R_Wh* θu. Eq. (19) maps V through J_a⁺ to
        joint rates; our arm is torque controlled, so ``V_WT_commanded`` ([ω; v], world) goes
        to the control kernel, whose integrator and Cartesian impedance realise it (the
        kernel is the J_a⁺). Speeds are scaled down to ``max_speed`` / ``max_angular_speed``.
        The goal h* comes from the object's pose by VVS and the grasp offset; X_WT is the
        TCP pose in the kernel's world. Non-finite inputs command zero.

        Algorithm 3 stops the (velocity-controlled) arm when ``done``; here the command stays
        −λ L_e⁺ e inside the thresholds too and ``done`` only reports the test: a zero
        command would freeze the kernel's desired pose where the error first enters the
        thresholds, i.e. the hand would come to rest just inside their edge (≈ 1 cm short
        along the approach), and any perception error would put it outside. The planner
        decides when to stop (:class:`~assistive_drake.planner.FetchSequencer` closes the
        hand once ``done`` has held for the approach stage's ``arm_done`` exit's ``held_s``,
        ``planner/fetch.skills.yaml``).
        """

        def _construct(self, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = params = params or ArmServoParams()
            self._W = np.asarray(params.weights, dtype=float)
            self._pose = self.DeclareVectorInputPort(name="X_WT", size=7)
            self._goal = self.DeclareVectorInputPort(name="X_WT_goal", size=7)
            self._command = self.DeclareVectorOutputPort(name="V_WT_commanded", size=6,
                                                         calc=self._calc_command)
            self._done = self.DeclareVectorOutputPort(name="done", size=1,
                                                      calc=self._calc_done)
            self._error = self.DeclareVectorOutputPort(name="error", size=6,
                                                       calc=self._calc_error)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def get_input_port_X_WT(self):
            return self._pose

        def get_input_port_X_WT_goal(self):
            return self._goal

        def get_output_port_V_WT_commanded(self):
            return self._command

        def get_output_port_done(self):
            return self._done

        def get_output_port_error(self):
            return self._error

        def _inputs(self, context):
            pose, goal = self._pose.Eval(context), self._goal.Eval(context)
            values = np.array([_value(x) for x in np.r_[pose, goal]])
            ok = (np.all(np.isfinite(values)) and np.all(np.abs(values) < 1e3)
                  and np.linalg.norm(values[:4]) > 1e-6 and np.linalg.norm(values[7:11]) > 1e-6)
            return pose, goal, ok

        def _calc_error(self, context, output):
            pose, goal, ok = self._inputs(context)
            output.SetFromVector(hand_error(pose, goal) if ok else np.zeros(6))

        def _law(self, context):
            p = self._params
            pose, goal, ok = self._inputs(context)
            if not ok:
                return np.array([T(0.0)] * 6), False
            e = hand_error(pose, goal)
            done = (all(abs(_value(x)) < p.position_threshold for x in e[:3])
                    and all(abs(_value(x)) < p.orientation_threshold for x in e[3:]))
            q_g = _normalized(np.asarray(goal[:4]))
            # R_Wh V_h: v_W = −λ R_Wh* t = −λ (p − p*), ω_W = −λ R_Wh θu = −λ R_Wh* θu.
            v = -p.gain * rotate(q_g, e[:3]) * self._W[:3]
            w = -p.gain * rotate(q_g, e[3:]) * self._W[3:]
            speed2, rate2 = v @ v, w @ w
            if _value(speed2) > p.max_speed ** 2:
                v = v * (p.max_speed / sqrt(speed2))
            if _value(rate2) > p.max_angular_speed ** 2:
                w = w * (p.max_angular_speed / sqrt(rate2))
            return np.concatenate([w, v]), done

        def _calc_command(self, context, output):
            output.SetFromVector(self._law(context)[0])

        def _calc_done(self, context, output):
            output.SetFromVector([1.0 if self._law(context)[1] else 0.0])

    return Impl


ArmVisualServo = ArmVisualServo_[None]
