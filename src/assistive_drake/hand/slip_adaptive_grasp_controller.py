"""The slip-adaptive grasp force law of UCF-MANUS (Kim et al.; DESIGN.md §5.2, U1–U10)."""

# No `from __future__ import annotations`: yaml_load_typed reads SlipAdaptiveGraspParams' types.

import dataclasses
import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_number, check_numbers

__all__ = ["SlipAdaptiveGraspController", "SlipAdaptiveGraspController_",
           "SlipAdaptiveGraspParams", "slip_law", "slip_lyapunov"]


@dataclasses.dataclass(frozen=True)
class SlipAdaptiveGraspParams:
    """Gains, initial estimates and rate of :class:`SlipAdaptiveGraspController`.

    Units: v in m/s, forces in N, μ dimensionless (the friction force of the whole grasp is
    μ·F_a, so for two pads μ = 2μ_c), κ in N/m (Ḟ_a = κ v_g).

    The defaults are tuned on the Drake slip rig (``scenarios/slip.py``): γ₁ stops a full
    bottle within ≈ 2 mm; k₁ is small because when the bottle sticks its slip velocity drops
    to 0 in a step and k₁v/μ̂ then makes F_d jump (k₁ = 30 gave a stick–slip limit cycle);
    γ₃, γ₄ are small because while the bottle stands on the table or sticks the plant is not
    the sliding model, and fast κ̂, θ̂ adaptation drove κ̂ to its bound (loop gain ×16, force
    oscillation). The Lyapunov property holds for any positive gains (tests: ideal model).
    """
    k1: float = 10.0
    """Slip-velocity feedback in the desired force, N·s/m (F_d = μ̂⁻¹(Ŵ + k₁v))."""
    k2: float = 40.0
    """Force-error feedback, 1/s."""
    gamma1: float = 2000.0
    """Weight adaptation Ŵ̇ = γ₁ v, N/m."""
    gamma2: float = 20.0
    """Friction adaptation μ̂̇ = −γ₂ μ̂⁻¹(Ŵ + k₁v) v, 1/(N·m)."""
    gamma3: float = 100.0
    """Stiffness adaptation κ̂̇ = γ₃ κ̂⁻¹ (v − k₂F_e + Yθ̂ + Ḟ_dm) F_e."""
    gamma4: float = 1.0
    """Adaptation of θ = [W/m, μ/m]: θ̂̇ = −γ₄ Yᵀ F_e."""
    initial_force_N: float = 1.05
    """F_d at rest with the initial estimates, Ŵ(0)/μ̂(0): the initial grasp force (the paper's
    1.05 N); sets Ŵ(0) = initial_force_N · initial_friction."""
    initial_friction: float = 2.4
    """μ̂(0): two anti-slip pads with μ = 1.2 as the paper's gripper is specified."""
    initial_stiffness: float = 800.0
    """κ̂(0), N/m."""
    initial_theta: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    """θ̂(0) = estimates of [W/m (m/s²), μ/m (1/kg)]."""
    friction_min: float = 0.1
    """Projection: μ̂ stays >= this (> 0)."""
    stiffness_min: float = 50.0
    """Projection: κ̂ stays >= this (> 0), N/m."""
    time_step: float = 0.001
    """Update period, s (the 1 kHz kernel); 0 gives the continuous-time law (analysis)."""
    adapt_from_slip: bool = True
    """As on UCF-MANUS: hold the initial force with the estimates frozen until the slip sensor
    first reports slip, then run the adaptive law (discrete law only)."""
    dropout_hold_s: float = 0.05
    """A missing (non-finite) slip reading is replaced by the last valid one for this long,
    then by 0; while readings are missing the fingers may close but never open."""

    def check(self, where: str, key: str) -> None:
        """One-line ScenarioError for a bad value (``key``: where these sit in the file)."""
        for name in ("k1", "k2", "dropout_hold_s", "initial_force_N"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)
        for name in ("gamma1", "gamma2", "gamma3", "gamma4", "friction_min", "stiffness_min"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        check_numbers(where, f"{key}.initial_theta", self.initial_theta, 2, what=" ([W/m, mu/m])")
        check_number(where, f"{key}.time_step", self.time_step, low=0.0, high=0.1)
        check_number(where, f"{key}.initial_friction", self.initial_friction,
                     low=self.friction_min)
        check_number(where, f"{key}.initial_stiffness", self.initial_stiffness,
                     low=self.stiffness_min)

    def validate(self) -> None:
        """ValueError naming the first bad parameter (library use, no scenario file)."""
        try:
            self.check("SlipAdaptiveGraspParams", "params")
        except ValueError as e:
            raise ValueError(str(e)) from None


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _finite(x) -> bool:
    return math.isfinite(_value(x))


def slip_law(p: SlipAdaptiveGraspParams, W, mu, kappa, theta1, theta2, F_a, v,
             adapt: bool = True):
    """The control law and adaptation laws (DESIGN.md §5.2), for any scalar type.

    Returns ``(v_g, F_d, F_e, rates)`` with ``rates = (Ŵ̇, μ̂̇, κ̂̇, θ̂̇₁, θ̂̇₂)``; the rates of μ̂
    and κ̂ are projected (set to 0 at the lower bound when they point below it). With
    ``adapt=False`` all rates are 0 (the estimates are frozen)::

        F_d = μ̂⁻¹ (Ŵ + k₁v),  F_e = F_a − F_d,  Y = [μ̂⁻¹k₁, −μ̂⁻¹k₁F_a]
        Ḟ_dm = −μ̂⁻² μ̂̇ (Ŵ + k₁v) + μ̂⁻¹ Ŵ̇
        v_g = κ̂⁻¹ (v − k₂F_e + Yθ̂ + Ḟ_dm)
        Ŵ̇ = γ₁v,  μ̂̇ = −γ₂ μ̂⁻¹(Ŵ + k₁v) v,  κ̂̇ = γ₃ κ̂⁻¹ (v − k₂F_e + Yθ̂ + Ḟ_dm) F_e,
        θ̂̇ = −γ₄ Yᵀ F_e
    """
    mu_inv = 1.0 / mu
    load = W + p.k1 * v
    F_d = mu_inv * load
    F_e = F_a - F_d
    Y1 = mu_inv * p.k1
    Y2 = -mu_inv * p.k1 * F_a
    if adapt:
        W_dot = p.gamma1 * v
        mu_dot = -p.gamma2 * mu_inv * load * v
        if mu <= p.friction_min and mu_dot < 0:
            mu_dot = 0.0 * mu_dot
    else:
        W_dot = 0.0 * v
        mu_dot = 0.0 * v
    F_dm_dot = -mu_inv * mu_inv * mu_dot * load + mu_inv * W_dot
    u = v - p.k2 * F_e + Y1 * theta1 + Y2 * theta2 + F_dm_dot
    v_g = u / kappa
    if adapt:
        kappa_dot = p.gamma3 * u / kappa * F_e
        if kappa <= p.stiffness_min and kappa_dot < 0:
            kappa_dot = 0.0 * kappa_dot
        theta1_dot = -p.gamma4 * Y1 * F_e
        theta2_dot = -p.gamma4 * Y2 * F_e
    else:
        kappa_dot = theta1_dot = theta2_dot = 0.0 * u
    return v_g, F_d, F_e, (W_dot, mu_dot, kappa_dot, theta1_dot, theta2_dot)


def slip_lyapunov(p: SlipAdaptiveGraspParams, *, m: float, W: float, mu: float, kappa: float,
                  v, F_a, W_hat, mu_hat, kappa_hat, theta_hat) -> float:
    """V = ½mv² + ½γ₁⁻¹W̃² + ½γ₂⁻¹μ̃² + ½μF_e² + ½γ₃⁻¹μκ̃² + ½γ₄⁻¹μθ̃ᵀθ̃ (DESIGN.md §5.2).

    ``m, W, mu, kappa`` are the true object mass, weight, friction and gripper gain of the
    ideal model; θ = [W/m, μ/m]. Along its trajectories V̇ = −k₁v² − μk₂F_e² ≤ 0.
    """
    F_e = F_a - (W_hat + p.k1 * v) / mu_hat
    theta = np.array([W / m, mu / m])
    theta_err = theta - np.asarray(theta_hat, dtype=float)
    return float(0.5 * m * v**2 + 0.5 / p.gamma1 * (W - W_hat)**2
                 + 0.5 / p.gamma2 * (mu - mu_hat)**2 + 0.5 * mu * F_e**2
                 + 0.5 / p.gamma3 * mu * (kappa - kappa_hat)**2
                 + 0.5 / p.gamma4 * mu * float(theta_err @ theta_err))


#: Layout of the discrete state.
W_HAT, MU_HAT, KAPPA_HAT, THETA1_HAT, THETA2_HAT, FORCE_ERROR, DESIRED_FORCE, \
    FINGER_VELOCITY, SLIP_HELD, INVALID_TIME, ARMED = range(11)
NUM_DISCRETE_STATES = 11
NUM_ESTIMATES = 5


@TemplateSystem.define("SlipAdaptiveGraspController_", T_list=[float, AutoDiffXd])
def SlipAdaptiveGraspController_(T):

    class Impl(LeafSystem_[T]):
        """Grasp force that adapts to slip: the UCF-MANUS Lyapunov law for a parallel gripper.

        .. pydrake_system::

            name: SlipAdaptiveGraspController
            input_ports:
            - applied_force
            - slip_velocity
            output_ports:
            - finger_velocity
            - desired_force
            - estimates

        Model (DESIGN.md §5.2, the minus signs the paper's print lost restored): the object
        slips along gravity as m v̇ = W − μF_a, the grip force follows Ḟ_a = κ v_g. With the
        desired force F_d = μ̂⁻¹(Ŵ + k₁v) and F_e = F_a − F_d the law (:func:`slip_law`) ::

            v_g = κ̂⁻¹ (v − k₂F_e + Yθ̂ + Ḟ_dm),        Y = [μ̂⁻¹k₁, −μ̂⁻¹k₁F_a]
            Ŵ̇ = γ₁v,  μ̂̇ = −γ₂μ̂⁻¹(Ŵ + k₁v)v,  κ̂̇ = γ₃κ̂⁻¹(v − k₂F_e + Yθ̂ + Ḟ_dm)F_e,
            θ̂̇ = −γ₄YᵀF_e                              (projection keeps μ̂, κ̂ > 0)

        makes V = ½mv² + ½γ₁⁻¹W̃² + ½γ₂⁻¹μ̃² + ½μF_e² + ½γ₃⁻¹μκ̃² + ½γ₄⁻¹μθ̃ᵀθ̃ decrease as
        V̇ = −k₁v² − μk₂F_e², so v, F_e → 0; at rest F_d = Ŵ/μ̂, the smallest force that
        stopped the slip. Source: Kim, Behal et al., UCF-MANUS (Robotics 2019 / [44]),
        §3.1, eqs. (1)–(11).

        Inputs: ``applied_force`` F_a (N, the finger force sensor), ``slip_velocity`` v (m/s,
        object relative to the fingers along gravity, positive when it slides out downward).
        Outputs: ``finger_velocity`` v_g (m/s, closing speed of each finger: the gripper drive
        integrates it into the fingers' position command, so κ is the finger servo stiffness
        in series with the contact), ``desired_force`` F_d (N), ``estimates``
        [Ŵ, μ̂, κ̂, θ̂₁, θ̂₂].

        **Discrete law** (``time_step`` > 0, the 1 kHz kernel): forward-Euler update of the
        estimates; state [Ŵ, μ̂, κ̂, θ̂₁, θ̂₂, F_e, F_d, v_g, v_held, t_missing, armed]; the
        outputs are state outputs (one sample of delay). With ``adapt_from_slip`` the
        estimates stay frozen (the law holds F_d = Ŵ(0)/μ̂(0)) until the first non-zero slip
        reading, as on UCF-MANUS where the adaptive law activates at slip detection. Missing
        readings (non-finite): a missing slip velocity is replaced by the last valid one for
        ``dropout_hold_s``, then by 0; a missing force freezes the estimates and holds the
        fingers (v_g = 0); while any reading is missing v_g ≥ 0 (the gripper may tighten,
        never open) and nothing non-finite enters the state.

        **Continuous law** (``time_step`` = 0, for analysis on the ideal model): state
        [Ŵ, μ̂, κ̂, θ̂₁, θ̂₂], outputs computed from state and inputs; always adapting; a
        non-finite slip reading counts as 0, a non-finite force holds (v_g = 0, no adaptation).

        Args:
            params: :class:`SlipAdaptiveGraspParams`.
        """

        def _construct(self, params: SlipAdaptiveGraspParams = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = SlipAdaptiveGraspParams() if params is None else params
            params.validate()
            self._p = params
            self._h = float(params.time_step)
            self._force = self.DeclareVectorInputPort(name="applied_force", size=1)
            self._slip = self.DeclareVectorInputPort(name="slip_velocity", size=1)
            x0 = self.initial_estimates()
            if self._h > 0:
                state0 = np.zeros(NUM_DISCRETE_STATES)
                state0[:NUM_ESTIMATES] = x0
                state0[DESIRED_FORCE] = x0[W_HAT] / x0[MU_HAT]
                self._state = self.DeclareDiscreteState(vector=state0)
                self.DeclarePeriodicDiscreteUpdateEvent(
                    period_sec=self._h, offset_sec=0.0, update=self._update)
                deps = {self.xd_ticket()}
                self._v_g = self.DeclareVectorOutputPort(
                    name="finger_velocity", size=1, calc=self._calc_from_state(FINGER_VELOCITY),
                    prerequisites_of_calc=deps)
                self._F_d = self.DeclareVectorOutputPort(
                    name="desired_force", size=1, calc=self._calc_from_state(DESIRED_FORCE),
                    prerequisites_of_calc=deps)
                self._estimates = self.DeclareVectorOutputPort(
                    name="estimates", size=NUM_ESTIMATES, calc=self._calc_estimates,
                    prerequisites_of_calc=deps)
            else:
                self._state = self.DeclareContinuousState(
                    model_vector=BasicVector_[T](_array(x0)))
                self._v_g = self.DeclareVectorOutputPort(
                    name="finger_velocity", size=1, calc=self._calc_continuous(0))
                self._F_d = self.DeclareVectorOutputPort(
                    name="desired_force", size=1, calc=self._calc_continuous(1))
                self._estimates = self.DeclareVectorOutputPort(
                    name="estimates", size=NUM_ESTIMATES, calc=self._calc_estimates,
                    prerequisites_of_calc={self.xc_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._p, converter=converter)

        # Ports -----------------------------------------------------------------------------
        def get_input_port_applied_force(self):
            return self._force

        def get_input_port_slip_velocity(self):
            return self._slip

        def get_output_port_finger_velocity(self):
            return self._v_g

        def get_output_port_desired_force(self):
            return self._F_d

        def get_output_port_estimates(self):
            return self._estimates

        @property
        def params(self) -> SlipAdaptiveGraspParams:
            return self._p

        def is_discrete(self) -> bool:
            return self._h > 0

        def initial_estimates(self) -> np.ndarray:
            """[Ŵ(0), μ̂(0), κ̂(0), θ̂₁(0), θ̂₂(0)] from the parameters."""
            p = self._p
            return np.array([p.initial_force_N * p.initial_friction, p.initial_friction,
                             p.initial_stiffness, *p.initial_theta], dtype=float)

        def estimates(self, context) -> np.ndarray:
            """[Ŵ, μ̂, κ̂, θ̂₁, θ̂₂] in ``context``."""
            if self.is_discrete():
                return context.get_discrete_state(self._state).CopyToVector()[:NUM_ESTIMATES]
            return context.get_continuous_state_vector().CopyToVector()

        # Calculations ----------------------------------------------------------------------
        def _calc_from_state(self, index):
            def calc(context, output):
                output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(index))
            return calc

        def _calc_estimates(self, context, output):
            output.SetFromVector(self.estimates(context))

        def _inputs(self, context):
            return self._force.Eval(context)[0], self._slip.Eval(context)[0]

        def _calc_continuous(self, which):
            def calc(context, output):
                v_g, F_d, _ = self._continuous_law(context)
                output.SetAtIndex(0, (v_g, F_d)[which])
            return calc

        def _continuous_law(self, context):
            W, mu, kappa, th1, th2 = self.estimates(context)
            F_a, v = self._inputs(context)
            if not _finite(F_a):
                _, F_d, _, rates = slip_law(self._p, W, mu, kappa, th1, th2, 0.0 * W,
                                            0.0 * W, adapt=False)
                return 0.0 * W, F_d, tuple(0.0 * W for _ in rates)
            if not _finite(v):
                v = 0.0 * W
            v_g, F_d, _, rates = slip_law(self._p, W, mu, kappa, th1, th2, F_a, v)
            return v_g, F_d, rates

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.is_discrete():
                return
            _, _, rates = self._continuous_law(context)
            derivatives.get_mutable_vector().SetFromVector(_array(rates))

        def _update(self, context, discrete_state):
            p, h = self._p, self._h
            x = context.get_discrete_state(self._state).CopyToVector()
            W, mu, kappa, th1, th2 = x[:NUM_ESTIMATES]
            F_a, v_in = self._inputs(context)
            force_ok, slip_ok = _finite(F_a), _finite(v_in)
            new = list(x)
            if slip_ok:
                v = v_in
                new[SLIP_HELD], new[INVALID_TIME] = v_in, 0.0 * W
            else:
                new[INVALID_TIME] = x[INVALID_TIME] + h
                v = x[SLIP_HELD] if _value(new[INVALID_TIME]) <= p.dropout_hold_s + 1e-12 \
                    else 0.0 * W
            if not force_ok:  # hold: fingers still, estimates frozen, nothing non-finite stored
                new[FINGER_VELOCITY] = 0.0 * W
                discrete_state.get_mutable_vector(self._state).SetFromVector(_array(new))
                return
            armed = _value(x[ARMED]) > 0.5 or (slip_ok and _value(v) != 0.0) \
                or not p.adapt_from_slip
            v_g, F_d, F_e, rates = slip_law(p, W, mu, kappa, th1, th2, F_a, v, adapt=armed)
            if not slip_ok and _value(v_g) < 0:
                v_g = 0.0 * v_g
            W_dot, mu_dot, kappa_dot, th1_dot, th2_dot = rates
            new[W_HAT] = W + h * W_dot
            new[MU_HAT] = _at_least(mu + h * mu_dot, p.friction_min)
            new[KAPPA_HAT] = _at_least(kappa + h * kappa_dot, p.stiffness_min)
            new[THETA1_HAT] = th1 + h * th1_dot
            new[THETA2_HAT] = th2 + h * th2_dot
            new[FORCE_ERROR], new[DESIRED_FORCE], new[FINGER_VELOCITY] = F_e, F_d, v_g
            new[ARMED] = 1.0 if armed else 0.0
            discrete_state.get_mutable_vector(self._state).SetFromVector(_array(new))

    def _array(values):
        if T == float:
            return np.array([float(v) for v in values])
        return np.array([v if isinstance(v, AutoDiffXd) else AutoDiffXd(float(v))
                         for v in values], dtype=object)

    def _at_least(x, low):
        return x if _value(x) >= low else 0.0 * x + low

    return Impl


SlipAdaptiveGraspController = SlipAdaptiveGraspController_[None]
