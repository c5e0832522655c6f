"""Goal inference for shared autonomy: a posterior over the candidate goals from the decoded
velocity history (the Boltzmann-rational user of Dragan & Srinivasa 2013 and Javdani et al.
2018), and the distance-based cost to a goal that the assistance policies share."""

# No `from __future__ import annotations`: GoalInferenceParams is loaded from scenario YAML.
import dataclasses
import math
import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..validation import ScenarioError, check_number

__all__ = ["GoalInference", "GoalInferenceParams", "belief_update", "distance_cost",
           "distance_cost_gradient", "entropy", "normalize_log"]


# The law: pure functions of arrays ----------------------------------------------------------

def _offsets(p, goals, dims):
    """p − g over the first ``dims`` axes: (..., dims)."""
    p = np.asarray(p, dtype=float)
    goals = np.asarray(goals, dtype=float)
    dims = p.shape[-1] if dims is None else dims
    return p[..., :dims] - goals[..., :dims]


def distance_cost(p, g, delta: float, dims: int | None = None):
    """V_g(p): the Huber cost of the distance d = ‖p − g‖ over the first ``dims`` axes (None:
    all): d²/(2δ) for d < δ, d − δ/2 beyond (continuous, with a continuous gradient). ``g`` may
    be (n, ≥dims) goals: then (n,) costs; a goal with a NaN coordinate gives NaN.

    Far from the goal the cost is the distance still to go (the optimal remaining path length
    of a user who moves straight, Dragan & Srinivasa 2013 §goal prediction; Javdani et al.
    2018's distance-based cost); within δ it is quadratic, so the small corrections of a user
    aligning on a goal in all directions count as little evidence against it."""
    d = np.linalg.norm(_offsets(p, g, dims), axis=-1)
    return np.where(d < delta, d * d / (2.0 * delta), d - 0.5 * delta)


def distance_cost_gradient(p, g, delta: float, dims: int | None = None):
    """∇_p V_g(p) (the first ``dims`` axes; shape of ``p − g`` there): (p − g)/δ within δ
    (magnitude d/δ), (p − g)/d beyond (magnitude 1); 0 at the goal."""
    e = _offsets(p, g, dims)
    d = np.linalg.norm(e, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(d < delta, e / delta, e / np.where(d > 0, d, 1.0))


def normalize_log(log_b):
    """``log_b`` shifted so that Σ exp = 1 (log-sum-exp, max subtracted first); −∞ entries
    (ignored goals) stay −∞; all −∞: all −∞ (no goal)."""
    log_b = np.asarray(log_b, dtype=float)
    finite = np.isfinite(log_b)
    if not finite.any():
        return np.full(log_b.shape, -np.inf)
    m = log_b[finite].max()
    return log_b - (m + math.log(np.exp(log_b[finite] - m).sum()))


def entropy(b) -> float:
    """H(b) = −Σ b log b in nats (0 log 0 = 0): log n for a uniform belief over n goals."""
    b = np.asarray(b, dtype=float)
    b = b[b > 0]
    return float(-(b * np.log(b)).sum())


def belief_update(log_b, p, u, goals, dt: float, beta: float, delta: float, dims: int = 2,
                  floor: float = 0.0):
    """One period of Bayesian goal inference: the new normalised log-belief.

    With the hand at ``p`` (3) and the decoded velocity ``u`` (the first ``dims`` axes,
    world) held for ``dt``, each goal g (row of ``goals``, (n, 3)) gains the log-likelihood of a
    Boltzmann-rational user (Javdani et al. 2018, p(u | x, g) ∝ exp(−(Q_g(x, u) − V_g(x))),
    Q_g(x, u) = cost of the step + V_g of where it leads)::

        log b_g ← log b_g − β (‖u‖Δ + V_g(x + uΔ) − V_g(x))

    then normalised (log-sum-exp). Summed over a path S → U that the hand follows (x ← x + uΔ)
    this is Dragan & Srinivasa's P(g | ξ_S→U) ∝ exp(−C(ξ_S→U) − V_g(U)) / exp(−V_g(S)) · P(g)
    with β the rationality (the ‖u‖Δ term, C, is the same for every goal and drops out of the
    normalisation: only the progress toward each goal counts). A non-finite
    ``u`` or ``p`` counts as no motion: no evidence. A goal with a NaN coordinate is ignored
    (log-belief −∞, posterior 0).

    ``floor`` ε > 0 (at most 1/m, m the goals not ignored) then mixes the belief with the
    uniform one, b ← (1 − mε) b + ε: the user may change their mind to any goal with
    probability mε per period (a goal-switching hidden Markov model), so no goal's belief
    falls below ε and a change of mind is recovered from in bounded evidence. Without it
    the evidence of a hand that does not follow the command (blocked by a wall or a
    contact while the user pushes on) grows without bound, and so does the evidence a
    change of mind must undo."""
    log_b = np.asarray(log_b, dtype=float).copy()
    goals = np.asarray(goals, dtype=float).reshape(-1, 3)
    valid = np.all(np.isfinite(goals), axis=1)
    log_b[~valid] = -np.inf
    p = np.asarray(p, dtype=float)
    u = np.asarray(u, dtype=float)[:dims]
    if valid.any() and np.all(np.isfinite(u)) and np.all(np.isfinite(p)):
        step = np.zeros(3)
        step[:dims] = u * dt
        g = goals[valid]
        q = (np.linalg.norm(step) + distance_cost(p + step, g, delta, dims)
             - distance_cost(p, g, delta, dims))
        log_b[valid] -= beta * q
    log_b = normalize_log(log_b)
    m = int(valid.sum())
    if floor > 0.0 and m > 0:
        b = np.exp(log_b[valid])
        log_b[valid] = np.log((1.0 - m * floor) * b + floor)
        log_b = normalize_log(log_b)  # exact to rounding; keeps Σ b = 1 to the last bit
    return log_b


# The system ----------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class GoalInferenceParams:
    """Parameters of :class:`GoalInference`."""
    beta: float = 100.0
    """Rationality β of the Boltzmann user, 1/m: a goal's odds fall by e for every 1/β = 1 cm
    the commands make less progress toward it than toward another. Our choice, about half
    the β of a Gaussian user with this project's default participant — for u = v_g + ε,
    ε ~ N(0, σ²I) per bin, the log-likelihood ratio is u·(v_g − v_h)/σ², i.e. β = s/(σ²Δ) =
    0.12/(0.18² · 0.02) ≈ 185 /m at the full push s = 0.12 m/s and the intention noise σ =
    0.18 m/s (``PolicyParams``) — halved because the model is wrong in ways that make a full
    β overconfident (the user steers from a delayed estimate, pushes less than s near the
    start and the goal). Set on three tuning layouts of the participant test
    (``tests/planner/test_goal_inference.py``: 3 goals 8–13 cm apart, 0.3–0.37 m away,
    seeds 100–109, 90 runs; ε = 10⁻⁴): b_k passed 0.9 before the last 5 cm in 0/90 runs at
    β = 20, 69/90 at 60, 89/90 at 100, 90/90 at 150, 200, 300 — but a wrong goal passed 0.9
    (before 5 cm) in 0, 0, 0, 3, 7, 19 of them: a larger β commits earlier and more often
    wrongly. The papers leave β to the user and the interface: a smoother decoder (the Kalman's
    correlated output) needs a smaller one."""
    delta: float = 0.04
    """Huber δ of the distance cost, m: quadratic within δ (the DLR target radius, 4 cm, the
    participant's trigger radius: the corrections of aligning there are weak evidence)."""
    prior: typing.List[float] = dataclasses.field(default_factory=list)
    """P(g), one non-negative weight per goal (normalised); empty: uniform."""
    period: float = 0.02
    """Update period Δ, s (the HMI's 50 Hz bins)."""
    dims: int = 2
    """Decoded velocity components: 2 (parallel to the table: the distance is horizontal) or
    3."""
    belief_floor: float = 1e-4
    """ε: no goal's probability falls below it (:func:`belief_update`'s mix with the uniform
    belief: with 3 goals the user is assumed to redraw its goal about once per 67 s). A goal
    at ε needs ≈ ln(0.9/ε)/β ≈ 9 cm more progress toward it than toward the others to reach
    0.9 again; a collapsed double-precision belief (a blocked hand while the user pushes on)
    would need metres. Not larger: the mix adds ε to every goal every period, so a wrong
    goal's belief settles near ε/r (r: the log-evidence against it per period) — at 10⁻³,
    slow evidence (a neighbour 9 cm to the side of the approach) kept b_k below 0.9 in 4 of
    10 participant runs that pass at 10⁻⁴. 0: none. At most 1/n. Our choice."""

    def check(self, where: str = "GoalInferenceParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}beta", self.beta, low=0.0, low_open=True, high=1e4)
        check_number(where, f"{p}delta", self.delta, low=0.0, low_open=True, high=10.0)
        check_number(where, f"{p}period", self.period, low=0.0, low_open=True, high=10.0)
        if self.dims not in (2, 3):
            raise ScenarioError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")
        check_number(where, f"{p}belief_floor", self.belief_floor, low=0.0, high=0.5)
        for i, w in enumerate(self.prior):
            check_number(where, f"{p}prior[{i}]", w, low=0.0)
        if self.prior and not sum(self.prior) > 0.0:
            raise ScenarioError(f"{where}: {p}prior: expected weights with a positive sum, "
                                f"got {list(self.prior)!r}")

    def check_goals(self, n_goals: int, where: str = "GoalInferenceParams",
                    key: str = "") -> None:
        """What depends on the number of goals: the prior's length, ε ≤ 1/n."""
        p = f"{key}." if key else ""
        if self.prior and len(self.prior) != n_goals:
            raise ScenarioError(f"{where}: {p}prior: expected {n_goals} weights (one per "
                                f"goal) or none, got {len(self.prior)}")
        if self.belief_floor * n_goals > 1.0:
            raise ScenarioError(f"{where}: {p}belief_floor: expected at most 1/{n_goals} "
                                f"(one per goal), got {self.belief_floor!r}")


class GoalInference(LeafSystem):
    """Which of n candidate goals the user is going for: a posterior from the decoded velocity.

    .. pydrake_system::

        name: GoalInference
        input_ports:
        - velocity
        - p_WT
        - p_WGoals
        - reset (optional)
        output_ports:
        - posterior
        - entropy
        - most_likely

    Every ``period`` Δ (50 Hz, at the bin boundaries, so it reads the HMI's command of the
    bin that just ended) the log-belief (discrete state, n) takes one step of
    :func:`belief_update` — the Boltzmann-rational (max-entropy) user of
    Dragan & Srinivasa, "A policy-blending formalism for shared control", IJRR 2013 (§ goal
    prediction: P(g | ξ_S→U) ∝ exp(−C(ξ_S→U) − V_g(U)) / exp(−V_g(S)) · P(g)), in the
    recursive form of Javdani et al., "Shared autonomy via hindsight optimization for
    teleoperation and teaming", IJRR 2018 (p(u | x, g) ∝ exp(−(Q_g(x, u) − V_g(x))))::

        log b_g ← log b_g − β (‖u‖Δ + V_g(x + uΔ) − V_g(x)),  normalised,
        b ← (1 − mε) b + ε                                      (ε: belief_floor)

    with u = ``velocity`` (``dims`` components, world), x = ``p_WT`` (3, the hand) and V_g the
    Huber distance cost to goal g (:func:`distance_cost`, horizontal in 2-D). ``p_WGoals``
    (3n) are the goals' world positions (e.g. the grasp points of a bottle, a glass, a cup);
    a goal with a NaN coordinate is ignored — its posterior is 0 while it is NaN; when it
    comes back it re-enters at ε (never, with ε = 0; all goals back after none was valid: at
    the prior). A non-finite velocity is no motion.
    While ``reset`` ≥ 0.5 (unconnected: never) the belief is held at the prior. The prior
    (over the goals not ignored at initialization) is set at initialization.

    Outputs are state (a cache entry over the state): ``posterior`` (n, Σ = 1 over the goals
    not ignored; all 0 with no goal), ``entropy`` (1, nats: log m for a uniform belief over m
    goals) and ``most_likely`` (1, the index of the largest posterior; −1 with no goal).
    """

    def __init__(self, n_goals: int, params: GoalInferenceParams | None = None):
        super().__init__()
        self._params = params = params if params is not None else GoalInferenceParams()
        params.check("GoalInference", "params")
        if isinstance(n_goals, bool) or not isinstance(n_goals, (int, np.integer)) \
                or n_goals < 1:
            raise ScenarioError(f"GoalInference: n_goals: expected an integer >= 1, got "
                                f"{n_goals!r}")
        params.check_goals(int(n_goals), "GoalInference", "params")
        self._n = n = int(n_goals)
        prior = np.asarray(params.prior if params.prior else np.ones(n), dtype=float)
        with np.errstate(divide="ignore"):
            self._log_prior = np.log(prior / prior.sum())
        self._velocity = self.DeclareVectorInputPort(name="velocity", size=params.dims)
        self._p_WT = self.DeclareVectorInputPort(name="p_WT", size=3)
        self._p_WGoals = self.DeclareVectorInputPort(name="p_WGoals", size=3 * n)
        self._reset = self.DeclareVectorInputPort(name="reset", size=1)
        self._state = self.DeclareDiscreteState(vector=normalize_log(self._log_prior))
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)
        # The three outputs share one exponentiation of the state.
        self._belief = self.DeclareCacheEntry(
            description="posterior",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(n)),
                                         calc=self._calc_belief),
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        b = {self._belief.ticket()}
        self._posterior = self.DeclareVectorOutputPort(
            name="posterior", size=n, calc=self._calc_posterior, prerequisites_of_calc=b)
        self._entropy = self.DeclareVectorOutputPort(
            name="entropy", size=1, calc=self._calc_entropy, prerequisites_of_calc=b)
        self._most_likely = self.DeclareVectorOutputPort(
            name="most_likely", size=1, calc=self._calc_most_likely, prerequisites_of_calc=b)

    @property
    def params(self) -> GoalInferenceParams:
        return self._params

    @property
    def n_goals(self) -> int:
        return self._n

    def get_input_port_velocity(self):
        return self._velocity

    def get_input_port_p_WT(self):
        return self._p_WT

    def get_input_port_p_WGoals(self):
        return self._p_WGoals

    def get_input_port_reset(self):
        return self._reset

    def get_output_port_posterior(self):
        return self._posterior

    def get_output_port_entropy(self):
        return self._entropy

    def get_output_port_most_likely(self):
        return self._most_likely

    def log_belief(self, context) -> np.ndarray:
        """The log-belief in ``context`` (n; −∞ for ignored goals)."""
        return context.get_discrete_state(self._state).get_value().copy()

    def _goals(self, context) -> np.ndarray:
        return np.asarray(self._p_WGoals.Eval(context), dtype=float).reshape(self._n, 3)

    def _prior_for(self, goals) -> np.ndarray:
        log_b = self._log_prior.copy()
        log_b[~np.all(np.isfinite(goals), axis=1)] = -np.inf
        return normalize_log(log_b)

    def _initialize(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            self._prior_for(self._goals(context)))

    def _update(self, context, discrete_state):
        goals = self._goals(context)
        if self._reset.HasValue(context) and self._reset.Eval(context)[0] >= 0.5:
            log_b = self._prior_for(goals)
        else:
            p = self._params
            log_b = context.get_discrete_state(self._state).get_value().copy()
            valid = np.all(np.isfinite(goals), axis=1)
            if not np.isfinite(log_b[valid]).any():
                # Goals back after none was valid: start from the prior. (One goal back while
                # others were valid re-enters at the floor: belief_update's mixing.)
                log_b = self._prior_for(goals)
            log_b = belief_update(log_b, self._p_WT.Eval(context), self._velocity.Eval(context),
                                  goals, p.period, p.beta, p.delta, p.dims, p.belief_floor)
        discrete_state.get_mutable_vector(self._state).SetFromVector(log_b)

    def _calc_belief(self, context, value):
        value.set_value(np.exp(context.get_discrete_state(self._state).get_value()))

    def _b(self, context) -> np.ndarray:
        return self._belief.Eval(context)

    def _calc_posterior(self, context, output):
        output.SetFromVector(self._b(context))

    def _calc_entropy(self, context, output):
        output.SetAtIndex(0, entropy(self._b(context)))

    def _calc_most_likely(self, context, output):
        b = self._b(context)
        output.SetAtIndex(0, float(np.argmax(b)) if b.max() > 0 else -1.0)
