"""Finger joint control: outer joint-position PD cascaded with an inner joint-torque PD."""

# No `from __future__ import annotations`: yaml_load_typed reads FingerPdCascadeParams' types.

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number, check_numbers

__all__ = ["FingerPdCascade", "FingerPdCascadeParams", "FingerPdCascade_"]

_PHALANGES = ("abduction", "proximal", "distal")


@dataclasses.dataclass(frozen=True)
class FingerPdCascadeParams:
    """Gains of :class:`FingerPdCascade`, per phalanx joint, the same for every finger; the
    thumb's position gains are scaled by ``thumb_gain_scale`` (it opposes four fingers).

    How the defaults were chosen: K_P so that the default 2 N fingertip force of the hand
    driver is a spring deflection of ≈ 0.3 rad beyond first touch (a soft finger that keeps
    the force nearly constant over a few mm of misplacement); K_D for a damping ratio ≈ 1 of
    the flexion joints with hand5's inertias (3.8·10⁻⁴ and 4.5·10⁻⁵ kg·m², the model's joint
    damping 0.01 N·m·s/rad included, free motion gain (1 + K_T)); K_T, K_J as large as the
    loop's delays allow against stiff contact. A 0.3 rad step of q_fd overshoots by 1.4 % on
    the fingers' abduction joints and not at all on the flexion joints, and settles within
    2 % in 0.15 s (``tests/hand/test_finger_pd_cascade.py``)."""
    kp: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0, 0.5, 0.25])
    """K_P of the (abduction, proximal, distal) joints, N·m/rad."""
    kd: typing.List[float] = dataclasses.field(default_factory=lambda: [0.02, 0.016, 0.002])
    """K_D of the (abduction, proximal, distal) joints, N·m·s/rad."""
    thumb_gain_scale: float = 4.0
    """Factor on the thumb's K_P and K_D."""
    k_t: float = 0.25
    """K_T, proportional gain of the torque loop (dimensionless). Limited by the loop's
    delays (sensor sample + controller sample + drive lag) against stiff contact: with these
    defaults the one-step map is stable for contact stiffnesses 0–1000 N·m/rad on every
    joint (``tests/hand/test_finger_pd_cascade.py``); K_T = 1 is not above ≈ 20 N·m/rad."""
    k_j: float = 0.0001
    """K_J, derivative gain of the torque loop, s (larger values destabilise stiff contact
    through the same delays)."""
    period: float = 0.001
    """Update period, s (the 1 kHz control kernel)."""

    def check(self, where: str, key: str) -> None:
        for name in ("kp", "kd"):
            values = getattr(self, name)
            check_numbers(where, f"{key}.{name}", values, 3,
                          what=" (abduction, proximal, distal)", low=0.0)
        check_number(where, f"{key}.thumb_gain_scale", self.thumb_gain_scale, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.k_t", self.k_t, low=0.0)
        check_number(where, f"{key}.k_j", self.k_j, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)

    def per_joint(self, joint_names) -> tuple[np.ndarray, np.ndarray]:
        """(K_P, K_D) per joint for joints named ``<finger>_<abduction|proximal|distal>``."""
        kp, kd = [], []
        for name in joint_names:
            finger, _, phalanx = name.rpartition("_")
            if phalanx not in _PHALANGES:
                raise ValueError(f"FingerPdCascadeParams: joint {name!r} is not named "
                                 f"<finger>_<abduction|proximal|distal>")
            i = _PHALANGES.index(phalanx)
            scale = self.thumb_gain_scale if finger == "thumb" else 1.0
            kp.append(scale * self.kp[i])
            kd.append(scale * self.kd[i])
        return np.array(kp), np.array(kd)


@TemplateSystem.define("FingerPdCascade_", T_list=[float, AutoDiffXd])
def FingerPdCascade_(T):

    class Impl(LeafSystem_[T]):
        """Joint-position PD cascaded with a joint-torque PD, per finger joint, at 1 kHz.

        .. pydrake_system::

            name: FingerPdCascade
            input_ports:
            - estimated_state
            - desired_position
            - measured_torque
            output_ports:
            - commanded_torque
            - desired_torque

        Vogel et al. (IJRR 2015) §3.1, eqs. (8) and (9), with the error convention of
        DESIGN.md §5.2 (a stiff spring toward q_fd, a torque loop that tracks τ_fd)::

            τ_fd = K_P (q_fd − q_f) − K_D q̇_f                         (D8)
            τ_fm = τ_fd + K_T (τ_fd − τ_f) − K_J τ̇_f                  (D9)
            τ̇_f[k] ≈ (τ_f[k] − τ_f[k−1]) / h

        K_P, K_D diagonal (per joint), K_T, K_J scalars, τ_f the measured joint torque
        (:class:`~assistive_drake.hand.FingerTorqueSensor`), h the period. Sampled at the
        kernel period: the commands computed from the inputs at step k are held as state and
        output from step k+1 (``commanded_torque`` = τ_fm, ``desired_torque`` = τ_fd), so the
        output goes through the drive (:class:`~assistive_drake.hand.FingerJointDrive`) to the
        plant without an algebraic loop. The state is one group [τ_fm, τ_f[k−1], τ_fd].

        In free motion the sensor reads τ_f ≈ 0 and the loop scales the position PD by
        (1 + K_T); in contact at rest it drives the transmitted torque to τ_fd, so the finger
        is a spring of stiffness K_P toward q_fd whatever the drive does, and the force it
        applies is set by where q_fd lies beyond the contact (the hand driver's job).

        Args:
            kp, kd: K_P, K_D per joint (N·m/rad, N·m·s/rad, >= 0).
            k_t: K_T (>= 0).
            k_j: K_J (s, >= 0).
            period: h (s).
            rest_torque: τ_fd of the state the loop starts in (default 0): the loop at rest
                in free space, [τ_fm, τ_f[k−1], τ_fd] = [(1 + K_T) τ_fd, 0, τ_fd]
                (:func:`~assistive_drake.hand.finger_loop_rest.finger_loop_rest`).
        """

        def _construct(self, kp, kd, k_t: float = 1.0, k_j: float = 0.0,
                       period: float = 0.001, rest_torque=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            kp, kd = (np.asarray(x, dtype=float).reshape(-1) for x in (kp, kd))
            n = kp.size
            if n == 0 or kd.shape != (n,):
                raise ValueError(f"FingerPdCascade: kp and kd must be the same length >= 1, "
                                 f"got {kp.size} and {kd.size}")
            for name, x in (("kp", kp), ("kd", kd), ("k_t", np.array([k_t])),
                            ("k_j", np.array([k_j]))):
                if not np.all(np.isfinite(x)) or np.any(x < 0):
                    raise ValueError(f"FingerPdCascade: {name} must be finite and >= 0")
            if not (np.isfinite(period) and period > 0):
                raise ValueError(f"FingerPdCascade: period must be > 0 s, got {period}")
            rest = np.zeros(n) if rest_torque is None else \
                np.asarray(rest_torque, dtype=float).reshape(-1)
            if rest.shape != (n,) or not np.all(np.isfinite(rest)):
                raise ValueError(f"FingerPdCascade: rest_torque must be {n} finite numbers")
            self._kp, self._kd, self._rest = kp, kd, rest
            self._k_t, self._k_j, self._h = float(k_t), float(k_j), float(period)
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._q_desired = self.DeclareVectorInputPort(name="desired_position", size=n)
            self._tau_measured = self.DeclareVectorInputPort(name="measured_torque", size=n)
            # One state group (Linearize needs that): [τ_fm, τ_f(k−1), τ_fd].
            self._group = self.DeclareDiscreteState(
                vector=np.concatenate([(1.0 + self._k_t) * rest, np.zeros(n), rest]))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=self._h, offset_sec=0.0, update=self._update)
            self._command = self.DeclareVectorOutputPort(
                name="commanded_torque", size=n, calc=self._calc_command,
                prerequisites_of_calc={self.xd_ticket()})
            self._desired = self.DeclareVectorOutputPort(
                name="desired_torque", size=n, calc=self._calc_desired,
                prerequisites_of_calc={self.xd_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._kp, other._kd, other._k_t, other._k_j, other._h,
                            other._rest, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_desired_position(self):
            return self._q_desired

        def get_input_port_measured_torque(self):
            return self._tau_measured

        def get_output_port_commanded_torque(self):
            return self._command

        def get_output_port_desired_torque(self):
            return self._desired

        @property
        def gains(self):
            """(K_P, K_D, K_T, K_J, h)."""
            return self._kp.copy(), self._kd.copy(), self._k_t, self._k_j, self._h

        def _calc_command(self, context, output):
            n = self._kp.size
            output.SetFromVector(context.get_discrete_state(self._group).CopyToVector()[:n])

        def _calc_desired(self, context, output):
            n = self._kp.size
            output.SetFromVector(context.get_discrete_state(self._group).CopyToVector()[2 * n:])

        def _update(self, context, discrete_state):
            x = self._state.Eval(context)
            n = self._kp.size
            q, v = x[:n], x[n:]
            q_fd = self._q_desired.Eval(context)
            tau_f = self._tau_measured.Eval(context)
            tau_prev = context.get_discrete_state(self._group).CopyToVector()[n:2 * n]
            tau_fd = self._kp * (q_fd - q) - self._kd * v
            tau_dot = (tau_f - tau_prev) / self._h
            tau_fm = tau_fd + self._k_t * (tau_fd - tau_f) - self._k_j * tau_dot
            discrete_state.get_mutable_vector(self._group).SetFromVector(
                np.concatenate([tau_fm, tau_f, tau_fd]))

    return Impl


FingerPdCascade = FingerPdCascade_[None]
