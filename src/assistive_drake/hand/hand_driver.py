"""The hand driver: the planner's hand command → desired finger positions and forces."""

# No `from __future__ import annotations`: yaml_load_typed reads HandDriverParams' types.

import dataclasses
import enum

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number
from .hand_kinematics import FINGERS, HandKinematics

__all__ = ["GraspPlan", "HandDriver", "HandDriverParams", "HandMode"]


@dataclasses.dataclass(frozen=True)
class GraspPlan:
    """The planned grasp of the known object for one force level (all in the hand's joint
    order; forces 5 × 3 in the palm frame, fingers in :data:`FINGERS` order)."""
    force: float
    """The force level, N."""
    q_contact: np.ndarray
    """First-touch posture of every finger on the object."""
    q_desired: np.ndarray
    """q_fd = q_contact + K_P⁻¹ J_f(q_contact)ᵀ f_tip."""
    q_rest: np.ndarray
    """Quasi-static rest posture of the fingers (springs K_P toward q_fd) on the object."""
    f_tip: np.ndarray
    """The fingertip forces pressed at first touch: level · n (the thumb's scaled)."""
    f_desired: np.ndarray
    """f_fd = J_f(q_rest)^{-T} K_P (q_fd − q_rest): the fingertip force the planned joint
    torques stand for, what the grasp check compares the measured f_ext with."""


class HandMode(enum.IntEnum):
    """First entry of the ``hand_command`` vector."""
    OPEN = 0
    """Open the hand (all joints to 0)."""
    PRESHAPE = 1
    """Pre-shape for the known object: fingers part-way to their contact posture."""
    GRASP = 2
    """Close on the known object with the commanded grasp force."""


@dataclasses.dataclass(frozen=True)
class HandDriverParams:
    """Parameters of :class:`HandDriver`."""
    object_diameter: float = 0.072
    """Diameter of the known cylindrical object, m (the drinking study's 7.2 cm bottle)."""
    grasp_force: float = 2.0
    """Desired fingertip force of each finger, N, when the command gives none (<= 0); the
    thumb's is scaled to balance the four fingers across the object."""
    closing_speed: float = 2.0
    """Rate limit of the desired joint positions, rad/s."""
    preshape_fraction: float = 0.5
    """PRESHAPE moves each joint to this fraction of its planned contact angle."""
    limit_margin: float = 0.05
    """Desired positions stay this far inside the joint limits, rad."""
    period: float = 0.005
    """Update period, s (200 Hz: the hand's second rate; the finger loop runs at 1 kHz)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.object_diameter", self.object_diameter, low=0.0,
                     low_open=True, high=0.2)
        check_number(where, f"{key}.grasp_force", self.grasp_force, low=0.0, low_open=True)
        check_number(where, f"{key}.closing_speed", self.closing_speed, low=0.0, low_open=True)
        check_number(where, f"{key}.preshape_fraction", self.preshape_fraction, low=0.0,
                     high=1.0)
        check_number(where, f"{key}.limit_margin", self.limit_margin, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)


class HandDriver(LeafSystem):
    """Turns the hand command into desired joint positions and desired fingertip forces.

    .. pydrake_system::

        name: HandDriver
        input_ports:
        - hand_command
        output_ports:
        - desired_position
        - desired_force

    ``hand_command`` = [mode, f] with mode a :class:`HandMode` and f the grasp force level in
    N (<= 0: the default ``grasp_force``). The plan for the known object (a cylinder of
    ``object_diameter`` whose axis runs through the hand's ``tcp`` along the finger stacking
    direction), per finger i (:class:`GraspPlan`, :meth:`plan`):

    1. q_c,i: the first-touch posture of the closing finger on the object and n_i the
       direction in which it pushes there (:meth:`ObjectScene.contact_posture`);
    2. the desired position, so that the finger — a spring K_P toward q_fd
       (:class:`FingerPdCascade`) — presses the fingertip force f_i n_i at first touch
       (f_i = f, the thumb's scaled so that its lateral push balances the four fingers')::

           q_fd,i = q_c,i + K_P,i⁻¹ J_f,i(q_c,i)ᵀ f_i n_i

       clipped ``limit_margin`` inside the upper joint limits;
    3. q_r,i: where the finger actually comes to rest on the (rigid, frictionless) object:
       the posture of least spring energy ½ (q − q_fd)ᵀ K_P (q − q_fd) clear of the object
       (:meth:`ObjectScene.equilibrium`) — in this enveloping grasp the distal phalanx
       presses on the object and opens the proximal joint a little;
    4. the desired fingertip force, as Vogel et al. (2015, §3.1) define it, f_fd ≈ J_f^{-T}
       τ_fd, at that rest posture::

           f_fd,i = J_f,i(q_r,i)^{-T} K_P,i (q_fd,i − q_r,i)

       J_f is the Jacobian of the fingertip point; the contact is along the phalanges, so
       f_fd is the fingertip force the joint torques stand for (for the 7.2 cm bottle about
       twice f, partly along the finger), which is exactly what the grasp check's
       f_ext = J_f^{-T} τ_f estimates when the object is where the plan put it.

    Closing therefore stops against the object: q_fd lies only K_P⁻¹ Jᵀ f beyond the first
    touch, never at the joint limits, and a finger that finds no object closes to q_fd and
    stops there with zero force. OPEN drives q_fd to 0, PRESHAPE to ``preshape_fraction`` ·
    q_c. The desired positions move at most ``closing_speed`` per second; both outputs are
    discrete state updated every ``period``. ``desired_force`` is f_fd (5 × 3, palm frame,
    fingers in :data:`FINGERS` order) while grasping, zero otherwise.

    Args:
        kinematics: the hand's :class:`HandKinematics`.
        kp: the cascade's K_P per joint (> 0 for the flexion joints).
        params: :class:`HandDriverParams`.
    """

    def __init__(self, kinematics: HandKinematics, kp, params: HandDriverParams = None):
        super().__init__()
        params = HandDriverParams() if params is None else params
        n = kinematics.num_joints
        kp = np.asarray(kp, dtype=float).reshape(-1)
        if kp.shape != (n,) or not np.all(np.isfinite(kp)) or np.any(kp < 0):
            raise ValueError(f"HandDriver: kp must be {n} finite numbers >= 0")
        for name in ("object_diameter", "grasp_force", "closing_speed", "period"):
            value = getattr(params, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"HandDriver: {name} must be > 0, got {value}")
        for finger in FINGERS:
            if np.any(kp[kinematics.finger_q[finger][1:]] <= 0):
                raise ValueError(f"HandDriver: kp of the {finger}'s flexion joints must be > 0")
        self._kin, self._kp, self._params = kinematics, kp, params
        self._scene = kinematics.object_scene(params.object_diameter / 2)
        self._postures = {f: self._scene.contact_posture(f) for f in FINGERS}
        self.q_contact = np.zeros(n)
        for finger, posture in self._postures.items():
            self.q_contact[kinematics.finger_q[finger]] = posture.q
        self._jacobians = kinematics.tip_jacobians(self.q_contact)
        # Thumb force scale: its lateral (palm y) push balances the four fingers'.
        lateral = {f: abs(p.normal[1]) for f, p in self._postures.items()}
        others = sum(v for f, v in lateral.items() if f != "thumb")
        self._force_scale = {f: (others / lateral["thumb"] if f == "thumb" else 1.0)
                             for f in FINGERS}
        # Grasp targets stay inside the limits (the flexion joints' lower limit is the open
        # posture itself, so only the upper side gets the margin).
        self._lower = kinematics.lower
        self._upper = kinematics.upper - params.limit_margin
        self._plans = {}
        self.plan(params.grasp_force)  # fail at construction, not in the middle of a run
        self._command = self.DeclareVectorInputPort(name="hand_command", size=2)
        self._g_position = self.DeclareDiscreteState(num_state_variables=n)
        self._g_force = self.DeclareDiscreteState(num_state_variables=3 * len(FINGERS))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.period, offset_sec=0.0, update=self._update)
        self._position = self.DeclareStateOutputPort(name="desired_position",
                                                     state_index=self._g_position)
        self._force = self.DeclareStateOutputPort(name="desired_force",
                                                  state_index=self._g_force)

    def get_input_port_hand_command(self):
        return self._command

    def get_output_port_desired_position(self):
        return self._position

    def get_output_port_desired_force(self):
        return self._force

    @property
    def postures(self) -> dict:
        """The planned contact postures ``{finger: FingerPosture}``."""
        return self._postures

    def plan(self, force: float) -> "GraspPlan":
        """The planned grasp of the known object for grasp force level ``force`` (N; <= 0:
        the default), computed once per level."""
        f = self._params.grasp_force if not force > 0 else float(force)
        if f not in self._plans:
            self._plans[f] = self._make_plan(f)
        return self._plans[f]

    def _make_plan(self, force: float) -> "GraspPlan":
        kin = self._kin
        q_fd = self.q_contact.copy()
        f_tip = np.zeros((len(FINGERS), 3))
        for i, finger in enumerate(FINGERS):
            iq = kin.finger_q[finger]
            f_tip[i] = force * self._force_scale[finger] * self._postures[finger].normal
            q_fd[iq] += (self._jacobians[finger].T @ f_tip[i]) / self._kp[iq].clip(1e-12)
        q_fd = np.clip(q_fd, self._lower, self._upper)
        q_rest = np.zeros_like(q_fd)
        for finger in FINGERS:
            iq = kin.finger_q[finger]
            q_rest[iq] = self._scene.equilibrium(finger, q_fd[iq], self._kp[iq])
        J = kin.tip_jacobians(q_rest)
        f_fd = np.zeros((len(FINGERS), 3))
        tau = self._kp * (q_fd - q_rest)
        for i, finger in enumerate(FINGERS):
            f_fd[i] = np.linalg.solve(J[finger].T, tau[kin.finger_v[finger]])
        return GraspPlan(force=force, q_contact=self.q_contact.copy(), q_desired=q_fd,
                         q_rest=q_rest, f_tip=f_tip, f_desired=f_fd)

    def desired_forces(self, force: float) -> np.ndarray:
        """f_fd (15: 5 fingers × xyz, palm frame) for grasp force level ``force`` (N)."""
        return self.plan(force).f_desired.reshape(-1).copy()

    def grasp_target(self, force: float) -> np.ndarray:
        """q_fd of the grasp with force level ``force``."""
        return self.plan(force).q_desired.copy()

    def target(self, command) -> tuple[np.ndarray, np.ndarray]:
        """(q target, f_fd) for a ``hand_command`` vector."""
        mode_value, force = float(command[0]), float(command[1])
        if not (np.isfinite(mode_value) and np.isfinite(force)):
            raise ValueError(f"HandDriver: hand_command must be finite, got {list(command)}")
        rounded = int(round(mode_value))
        if abs(mode_value - rounded) > 1e-9 or rounded not in HandMode._value2member_map_:
            raise ValueError(f"HandDriver: hand_command[0] must be a HandMode "
                             f"(0 open, 1 preshape, 2 grasp), got {mode_value}")
        mode = HandMode(rounded)
        lower, upper = self._kin.lower, self._kin.upper
        if mode == HandMode.OPEN:
            return np.clip(np.zeros_like(self.q_contact), lower, upper), \
                np.zeros(3 * len(FINGERS))
        if mode == HandMode.PRESHAPE:
            return np.clip(self._params.preshape_fraction * self.q_contact, lower, upper), \
                np.zeros(3 * len(FINGERS))
        return self.grasp_target(force), self.desired_forces(force)

    def _update(self, context, discrete_state):
        q_target, f_fd = self.target(self._command.Eval(context))
        q_fd = context.get_discrete_state(self._g_position).value()
        step = self._params.closing_speed * self._params.period
        q_next = q_fd + np.clip(q_target - q_fd, -step, step)
        discrete_state.get_mutable_vector(self._g_position).SetFromVector(q_next)
        discrete_state.get_mutable_vector(self._g_force).SetFromVector(f_fd)
