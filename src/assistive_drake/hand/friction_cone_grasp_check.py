"""The friction-cone grasp check: is the grasp valid, from the finger joint torques alone?"""

# No `from __future__ import annotations`: yaml_load_typed reads FrictionConeGraspCheckParams.

import dataclasses
import enum

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number
from . import grasp_check_jit
from .hand_kinematics import FINGERS, HandKinematics

__all__ = ["FrictionConeGraspCheck", "FrictionConeGraspCheckParams", "GraspState",
           "filter_factor"]


class GraspState(enum.IntEnum):
    """The four contact situations of Vogel et al. 2015, Fig. 4."""
    NO_CONTACT = 0
    """(a) approaching, no contact established."""
    VALID = 1
    """(b) valid grasp: the object is enclosed, the forces lie in their friction cones."""
    NOT_ENCLOSED = 2
    """(c) in contact but not enclosed: the object may tilt or slip."""
    PUSHED_OUT = 3
    """(d) the interaction forces push the object out of the hand."""

    @property
    def label(self) -> str:
        """``no_contact``, ``valid``, ``not_enclosed`` or ``pushed_out``."""
        return self.name.lower()


@dataclasses.dataclass(frozen=True)
class FrictionConeGraspCheckParams:
    """Thresholds of :class:`FrictionConeGraspCheck` (see its docstring for how the defaults
    were chosen)."""
    gamma_lim_deg: float = 10.0
    """γ_lim: largest angle between the estimated and the desired fingertip force of a valid
    finger, deg."""
    f_lim_low: float = -0.25
    """f_lim_low, as a fraction of ‖f_fd‖: a valid finger has f̃ > f_lim_low·‖f_fd‖ (less
    force and the object may slip)."""
    f_lim_high: float = 0.35
    """f_lim_high, as a fraction of ‖f_fd‖: a valid finger has f̃ < f_lim_high·‖f_fd‖ (more
    force: the object presses where the plan has no object)."""
    contact_force: float = 0.6
    """A finger is in contact when ‖f_ext‖ exceeds this, N (the sensor noise maps to
    ≈ 0.03 N; a finger that only grazes the object stays below)."""
    min_valid_fingers: int = 3
    """VALID needs the thumb and at least this many of the four opposing fingers valid."""
    gamma_out_deg: float = 55.0
    """A finger pushes the object out when its force is this far outside the cone (γ̃ >=
    γ_out) and too small (f̃ <= f_lim_low·‖f_fd‖), deg."""
    filter_time_constant: float = 0.01
    """First-order low-pass on the measured torques, s."""
    regularization: float = 0.0005
    """λ of the damped least-squares J_f^{-T} (m): (J Jᵀ + λ² I)⁻¹ J τ, so a stretched,
    singular finger gives a bounded estimate (at the grasp posture J's smallest singular
    value is ≈ 8 mm, so the bias is ≈ (λ/8 mm)² = 0.4 %)."""
    period: float = 0.001
    """Period of the torque filter, s (the 1 kHz control kernel)."""
    estimate_period: float = 0.005
    """Period of the force estimate and the classification, s (a multiple of ``period``;
    200 Hz, the hand driver's rate: the planner reads the grasp state at 50 Hz)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.gamma_lim_deg", self.gamma_lim_deg, low=0.0,
                     low_open=True, high=180.0)
        check_number(where, f"{key}.f_lim_low", self.f_lim_low, low=-1.0, high=0.0)
        check_number(where, f"{key}.f_lim_high", self.f_lim_high, low=0.0, low_open=True)
        check_number(where, f"{key}.contact_force", self.contact_force, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.min_valid_fingers", self.min_valid_fingers, low=1,
                     high=len(FINGERS) - 1)
        check_number(where, f"{key}.gamma_out_deg", self.gamma_out_deg,
                     low=self.gamma_lim_deg, high=180.0)
        check_number(where, f"{key}.filter_time_constant", self.filter_time_constant,
                     low=0.0)
        check_number(where, f"{key}.regularization", self.regularization, low=0.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=0.1)
        check_number(where, f"{key}.estimate_period", self.estimate_period, low=self.period,
                     high=0.1)


class FrictionConeGraspCheck(LeafSystem):
    """Grasp validity from the finger joint torques (Vogel et al. 2015 §3.1, eqs. 10, 11).

    .. pydrake_system::

        name: FrictionConeGraspCheck
        input_ports:
        - estimated_state
        - measured_torque
        - desired_force
        output_ports:
        - grasp_state
        - contact_force
        - force_angle
        - force_error

    Per finger f, with J_f the 3×3 Jacobian of its fingertip point w.r.t. its three joints
    (palm frame, :class:`HandKinematics`) at the current posture q_f, the estimated force the
    finger applies to the object (point contact, quasi-static, finger mass compensated)::

        f_ext = J_f^{-T} τ_f    ((J Jᵀ + λ² I)⁻¹ J τ_f, damped least squares)
        γ̃ = arccos(f_ext · f_fd / (‖f_ext‖ ‖f_fd‖))                       (D10)
        f̃ = ‖f_ext‖ − ‖f_fd‖                                               (D11)

    with τ_f the measured joint torques (low-pass filtered) and f_fd the desired fingertip
    force from the :class:`HandDriver` (J_f^{-T} τ_fd of the planned grasp). A finger's force
    is *valid* when it lies in the cone around the planned force: γ̃ < γ_lim and
    f_lim_low·‖f_fd‖ < f̃ < f_lim_high·‖f_fd‖ (the force limits are fractions of each finger's
    desired force, since the thumb's is four times a finger's). The grasp state
    (:class:`GraspState`, the four situations of the paper's Fig. 4):

    * NO_CONTACT: no finger has ‖f_ext‖ > ``contact_force``;
    * VALID: the thumb and at least ``min_valid_fingers`` of the four opposing fingers are
      valid — the object is between the thumb and the fingers and enclosed as planned (force
      closure), one deviating finger tolerated;
    * PUSHED_OUT: otherwise, if at least half of the fingers in contact push far outside
      their cones with too little force (γ̃ >= γ_out and f̃ <= f_lim_low·‖f_fd‖): the object
      sits at the fingertips, which press on its near side;
    * NOT_ENCLOSED: otherwise (contact, but the object is not where the plan put it: it may
      tilt or slip).

    VALID needs the thumb to push against at least three fingers in their planned directions,
    so the check never reports it for an object that is not between the fingers.

    Why the torques tell the situations apart: the cascade makes each finger a spring K_P
    toward q_fd and the driver puts q_fd just beyond the planned contact, so at rest
    τ_f = K_P (q_fd − q_stop): the estimate depends on where the object stopped the finger.
    On the planned object f_ext = f_fd; further out the fingers close further before they
    touch, so the force drops and turns; no object, no force. J_f is the fingertip's Jacobian
    while the contacts lie along the phalanges, so f_ext is the fingertip force the torques
    stand for, not the contact force itself; comparing it with f_fd computed the same way is
    what makes the comparison meaningful.

    How the defaults were chosen: from simulations of the grasp scenario
    (``benchmarks/bench_grasp.py``; point contact) against the ground truth of
    :func:`assistive_drake.hand.grasp_truth.grasp_truth` (contacts beyond / on the near side of
    the bottle's equator), 60 placements for calibration (seed 11; half near the aligned pose,
    half across ±15 mm lateral, 0–90 mm depth, −10…+2 cm height, ±10° roll and pitch, all
    three fills) and 60 for validation (seed 12). In valid grasps γ̃ stays below ≈ 9° and
    ‖f_ext‖/‖f_fd‖ within 0.75–1.35 on all but occasionally one finger; with the bottle
    20–30 mm further out than planned (contacts at the equator) γ̃ grows to 10–20°; fingers on
    the near side of a pushed-out bottle show γ̃ of 55–70° at 0.4–0.65 of the desired force.
    Agreement with the ground truth: 58/60 (calibration), 52/60 (validation), never VALID
    without the bottle between the fingers; the misses sit on the boundaries between the
    situations (mostly bottles 20–30 mm further out than planned, whose torque signature is
    still that of the planned grasp). Over placements stratified across all four situations
    and their boundaries (``tests/scenarios/test_grasp_scenario.py``, depth −5…130 mm) it is
    right 28/30: one bottle 26 mm further out called valid (between thumb and fingers, contacts
    at the equator), one at 57 mm called pushed out. The paper's own limits were
    "empirically found".

    Two rates, two periodic events: the torque low-pass every ``period`` (1 kHz) and the
    estimate and classification every ``estimate_period`` (200 Hz, the hand driver's rate),
    which uses the low-pass value of its own instant. All outputs are discrete state
    updated by the 200 Hz event: ``grasp_state`` (1: the GraspState value),
    ``contact_force`` (15: f_ext per finger, palm frame), ``force_angle`` (5: γ̃ in rad, π
    where a finger has no force or no desired force) and ``force_error`` (5: f̃ in N).

    With ``filtered_input=True`` the ``measured_torque`` input is taken as already low-pass
    filtered (the hand driver's C++ filter block, :func:`~assistive_drake.hand.
    finger_loop_blocks.torque_filter_state_space`, whose output at step k is the filter's
    value after step k) and the check has only its 200 Hz event.

    Args:
        kinematics: the hand's :class:`HandKinematics`.
        params: :class:`FrictionConeGraspCheckParams`.
        filtered_input: the input is the filtered torque (no filter inside).
        use_jit: run the 200 Hz estimate and classification as one numba-compiled call
            (:mod:`.grasp_check_jit`, equal to :meth:`estimate_forces` and :meth:`classify`
            to 1e-10); None: when numba is installed and ``regularization`` > 0.
    """

    def __init__(self, kinematics: HandKinematics, params: FrictionConeGraspCheckParams = None,
                 filtered_input: bool = False, use_jit: bool | None = None):
        super().__init__()
        params = FrictionConeGraspCheckParams() if params is None else params
        if not (np.isfinite(params.period) and params.period > 0):
            raise ValueError("FrictionConeGraspCheck: period must be > 0 s")
        if not (np.isfinite(params.estimate_period) and params.estimate_period > 0):
            raise ValueError("FrictionConeGraspCheck: estimate_period must be > 0 s")
        if not params.f_lim_low < params.f_lim_high:
            raise ValueError("FrictionConeGraspCheck: f_lim_low must be < f_lim_high")
        if not (0 < params.gamma_lim_deg <= 180):
            raise ValueError("FrictionConeGraspCheck: gamma_lim_deg must be in (0, 180]")
        self._kin, self._params = kinematics, params
        if use_jit and not grasp_check_jit.AVAILABLE:
            raise ValueError("FrictionConeGraspCheck: use_jit=True needs numba")
        self._jit = (grasp_check_jit.AVAILABLE and params.regularization > 0
                     if use_jit is None else bool(use_jit))
        self._jit_params = (params.regularization ** 2, params.contact_force, params.f_lim_low,
                            params.f_lim_high, np.radians(params.gamma_lim_deg),
                            np.radians(params.gamma_out_deg))
        self._filtered_input = bool(filtered_input)
        self._context = kinematics.plant.CreateDefaultContext()
        self._finger_v = np.stack([kinematics.finger_v[f] for f in FINGERS])
        self._thumb = FINGERS.index("thumb")
        self._others = np.array([i for i in range(len(FINGERS)) if i != self._thumb])
        if not (1 <= params.min_valid_fingers <= len(FINGERS) - 1):
            raise ValueError(f"FrictionConeGraspCheck: min_valid_fingers must be in "
                             f"1..{len(FINGERS) - 1}, got {params.min_valid_fingers}")
        n, m = kinematics.num_joints, len(FINGERS)
        self._beta = filter_factor(params)
        self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
        self._tau = self.DeclareVectorInputPort(name="measured_torque", size=n)
        self._f_desired = self.DeclareVectorInputPort(name="desired_force", size=3 * m)
        self._g_filter = self.DeclareDiscreteState(num_state_variables=n)
        self._g_state = self.DeclareDiscreteState(num_state_variables=1)
        self._g_force = self.DeclareDiscreteState(num_state_variables=3 * m)
        self._g_angle = self.DeclareDiscreteState(vector=np.full(m, np.pi))
        self._g_error = self.DeclareDiscreteState(num_state_variables=m)
        if not self._filtered_input:
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.period, offset_sec=0.0, update=self._update_filter)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.estimate_period, offset_sec=0.0, update=self._update_estimate)
        self._out_state = self.DeclareStateOutputPort(name="grasp_state",
                                                      state_index=self._g_state)
        self._out_force = self.DeclareStateOutputPort(name="contact_force",
                                                      state_index=self._g_force)
        self._out_angle = self.DeclareStateOutputPort(name="force_angle",
                                                      state_index=self._g_angle)
        self._out_error = self.DeclareStateOutputPort(name="force_error",
                                                      state_index=self._g_error)

    def get_input_port_estimated_state(self):
        return self._state

    def get_input_port_measured_torque(self):
        return self._tau

    def get_input_port_desired_force(self):
        return self._f_desired

    def get_output_port_grasp_state(self):
        return self._out_state

    def get_output_port_contact_force(self):
        return self._out_force

    def get_output_port_force_angle(self):
        return self._out_angle

    def get_output_port_force_error(self):
        return self._out_error

    @property
    def params(self) -> FrictionConeGraspCheckParams:
        return self._params

    def estimate_forces(self, q, tau) -> np.ndarray:
        """f_ext (5 × 3, palm frame) from hand posture ``q`` and joint torques ``tau``."""
        Js = self._kin.tip_jacobian_stack(np.asarray(q, dtype=float), self._context)  # (5,3,3)
        t = np.asarray(tau, dtype=float)[self._finger_v][..., None]  # (5, 3, 1)
        lam2 = self._params.regularization ** 2
        A = Js @ np.swapaxes(Js, 1, 2) + lam2 * np.eye(3)
        return np.linalg.solve(A, Js @ t)[..., 0]

    def classify(self, f_ext: np.ndarray, f_fd: np.ndarray):
        """(GraspState, γ̃ per finger, f̃ per finger) from f_ext and f_fd (5 × 3 each)."""
        p = self._params
        norm_ext = np.linalg.norm(f_ext, axis=1)
        norm_fd = np.linalg.norm(f_fd, axis=1)
        gamma = np.full(len(FINGERS), np.pi)
        both = (norm_ext > 0) & (norm_fd > 0)
        with np.errstate(invalid="ignore"):  # non-finite input: never in a cone (NaN < x)
            cosine = (np.einsum("ij,ij->i", f_ext[both], f_fd[both])
                      / (norm_ext[both] * norm_fd[both]))
        gamma[both] = np.arccos(np.clip(cosine, -1.0, 1.0))
        f_tilde = norm_ext - norm_fd
        contact = norm_ext > p.contact_force
        if not np.any(contact):
            return GraspState.NO_CONTACT, gamma, f_tilde
        low, high = p.f_lim_low * norm_fd, p.f_lim_high * norm_fd
        valid = (contact & (norm_fd > 0) & (gamma < np.radians(p.gamma_lim_deg))
                 & (f_tilde > low) & (f_tilde < high))
        if valid[self._thumb] and np.count_nonzero(valid[self._others]) >= p.min_valid_fingers:
            return GraspState.VALID, gamma, f_tilde
        pushing = contact & (gamma >= np.radians(p.gamma_out_deg)) & (f_tilde <= low)
        if 2 * np.count_nonzero(pushing) >= np.count_nonzero(contact):
            return GraspState.PUSHED_OUT, gamma, f_tilde
        return GraspState.NOT_ENCLOSED, gamma, f_tilde

    def estimate_and_classify(self, q, tau, f_fd):
        """:meth:`estimate_forces` then :meth:`classify` as one compiled call
        (:func:`.grasp_check_jit.estimate_and_classify`): (GraspState, γ̃, f̃, f_ext)."""
        Js = self._kin.tip_jacobian_stack(np.asarray(q, dtype=float), self._context)
        t = np.asarray(tau, dtype=float)[self._finger_v]
        code, gamma, f_tilde, f_ext = grasp_check_jit.estimate_and_classify(
            Js, t, np.asarray(f_fd, dtype=float), *self._jit_params, self._thumb,
            self._params.min_valid_fingers)
        return GraspState(code), gamma, f_tilde, f_ext

    def _filtered(self, context) -> np.ndarray:
        """The low-pass value after this instant's filter step (what the 1 kHz event writes)."""
        tau = self._tau.Eval(context)
        if self._filtered_input:
            return tau
        filtered = context.get_discrete_state(self._g_filter).value()
        return filtered + self._beta * (tau - filtered)

    def _update_filter(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._g_filter).SetFromVector(self._filtered(context))

    def _update_estimate(self, context, discrete_state):
        # Runs with the filter event at the same instants (both see the same context): the
        # estimate uses the filter's new value, as one 1 kHz update computing both would.
        n = self._kin.num_joints
        q = self._state.Eval(context)[:n]
        f_fd = np.asarray(self._f_desired.Eval(context)).reshape(len(FINGERS), 3)
        if self._jit:
            state, gamma, f_tilde, f_ext = self.estimate_and_classify(
                q, self._filtered(context), f_fd)
        else:
            f_ext = self.estimate_forces(q, self._filtered(context))
            state, gamma, f_tilde = self.classify(f_ext, f_fd)
        discrete_state.get_mutable_vector(self._g_state).SetFromVector([float(state)])
        discrete_state.get_mutable_vector(self._g_force).SetFromVector(f_ext.reshape(-1))
        discrete_state.get_mutable_vector(self._g_angle).SetFromVector(gamma)
        discrete_state.get_mutable_vector(self._g_error).SetFromVector(f_tilde)


def filter_factor(params: FrictionConeGraspCheckParams) -> float:
    """β of the torque low-pass f[k+1] = f[k] + β (τ[k] − f[k]) at ``params.period``."""
    tc = params.filter_time_constant
    return 1.0 if tc == 0 else 1.0 - float(np.exp(-params.period / tc))
