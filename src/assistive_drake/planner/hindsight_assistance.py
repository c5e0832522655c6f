"""Shared autonomy by hindsight optimisation over the goal belief (Javdani, Admoni,
Pellegrinelli, Srinivasa, Bagnell, "Shared autonomy via hindsight optimization for
teleoperation and teaming", IJRR 2018), with the distance-based cost to each goal."""

# No `from __future__ import annotations`: HindsightParams is loaded from scenario YAML.
import dataclasses

import numpy as np

from ..validation import ScenarioError, check_number
from .goal_inference import distance_cost_gradient
from .policy_blending import user_share
from .shared_control_policy import SharedControlPolicy

__all__ = ["HindsightAssistance", "HindsightParams", "hindsight_action", "hindsight_command"]


def hindsight_action(p, goals, posterior, gain: float, delta: float, dims: int = 2):
    """a_r = −k Σ_g b(g) ∇V_g(x) (first ``dims`` axes): the belief-weighted robot action of
    :class:`HindsightAssistance`. Goals with a NaN coordinate or a non-finite or zero belief
    are left out; the rest of the belief is renormalised (Σ b = 1 over them); none: 0."""
    goals = np.asarray(goals, dtype=float).reshape(-1, 3)
    b = np.asarray(posterior, dtype=float)
    keep = np.isfinite(b) & (b > 0) & np.all(np.isfinite(goals), axis=1)
    p = np.asarray(p, dtype=float)
    if not keep.any() or not np.all(np.isfinite(p)):
        return np.zeros(dims)
    w = b[keep] / b[keep].sum()
    grads = distance_cost_gradient(p, goals[keep], delta, dims)
    return -gain * (w @ grads)


def hindsight_command(u_user, p, goals, posterior, params: "HindsightParams"):
    """(u, α, user share, a_r) of :class:`HindsightAssistance`."""
    dims = params.dims
    u_user = np.asarray(u_user, dtype=float)[:dims]
    if not np.all(np.isfinite(u_user)):
        u_user = np.zeros(dims)
    a_r = hindsight_action(p, goals, posterior, params.gain, params.delta, dims)
    u = u_user + a_r
    speed = float(np.linalg.norm(u))
    if speed > params.max_speed:
        u = u * (params.max_speed / speed)
    return u, float(np.linalg.norm(a_r)) / params.gain, user_share(u_user, a_r), a_r


@dataclasses.dataclass(frozen=True)
class HindsightParams:
    """Parameters of :class:`HindsightAssistance`."""
    gain: float = 0.06
    """k = Δ/λ, m/s: the robot's speed when the whole belief agrees on a direction, far
    from the goals. Our choice: half the participant's full push (0.12 m/s), so a user who
    disagrees with the help always out-pushes it."""
    max_speed: float = 0.15
    """The applied command's speed is clipped to this, m/s (our choice: 1.25× the user's
    full push, below the kernel's 0.25 m/s speed limit)."""
    delta: float = 0.04
    """Huber δ of the distance cost, m (as :class:`~.goal_inference.GoalInferenceParams`):
    within δ of a goal the help toward it falls as d/δ."""
    dims: int = 2
    """Velocity components: 2 (parallel to the table) or 3."""

    def check(self, where: str = "HindsightParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}gain", self.gain, low=0.0, low_open=True, high=10.0)
        check_number(where, f"{p}max_speed", self.max_speed, low=0.0, low_open=True,
                     high=10.0)
        check_number(where, f"{p}delta", self.delta, low=0.0, low_open=True, high=10.0)
        if self.dims not in (2, 3):
            raise ScenarioError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")


class HindsightAssistance(SharedControlPolicy):
    """Shared autonomy that helps toward what the likely goals have in common.

    .. pydrake_system::

        name: HindsightAssistance
        input_ports:
        - velocity
        - p_WT
        - p_WGoals
        - posterior
        output_ports:
        - velocity
        - alpha
        - user_share
        - robot_velocity

    Javdani et al., "Shared autonomy via hindsight optimization for teleoperation and
    teaming", IJRR 2018: the goal is unknown, so the robot acts in the POMDP whose hidden
    state is the goal; hindsight optimisation (QMDP) approximates its action value by the
    belief-expected value of each goal's known-goal problem, and the robot takes::

        a_r = argmin_a Σ_g b(g) Q_g(x, u, a)

    Derivation (with the distance cost V_g of :func:`~.goal_inference.distance_cost`):
    expand each goal's cost-to-go to first order in the robot's action over one period Δ and
    charge the action quadratically, Q_g(x, u, a) ≈ V_g(x) + ∇V_g(x)·aΔ + (λ/2)‖a‖² (the user's
    own u adds the same term to every a). Then ∂/∂a Σ_g b(g) Q_g = Δ Σ_g b(g)∇V_g + λ a = 0
    gives::

        a_r = −k Σ_g b(g) ∇V_g(x),   k = Δ/λ (m/s)
        u = clip(u_user + a_r, max_speed)              (the norm clipped)

    Because Σ b(g)∇V_g is the belief-weighted mean of unit vectors (beyond δ), the help
    points where the likely goals agree and cancels where they disagree: it helps toward
    objects clustered together even before the belief is confident, where blending waits
    for confidence (Javdani et al.'s argument against predict-then-act). With the whole
    belief on one goal it is that goal's policy, −k∇V_g, slowing within δ.

    ``velocity`` (``dims``, world; non-finite: zero) is the user's command, ``p_WT`` the
    hand, ``p_WGoals`` (3n, world; a goal with a NaN coordinate is ignored and the belief
    renormalised over the rest) and ``posterior`` (n) the goal inference's. Outputs (direct
    feedthrough, one cache entry): ``velocity`` (dims, the command), ``alpha`` (1,
    ‖a_r‖/k ∈ [0, 1]: how much of the full help the belief's agreement gives — the analogue
    of the blend's α, for logs that compare them), ``user_share`` (1, ‖u_user‖ / (‖u_user‖ +
    ‖a_r‖), 1 when both are 0) and ``robot_velocity`` (dims, a_r). No state.
    """

    def __init__(self, n_goals: int, params: HindsightParams | None = None):
        super().__init__("HindsightAssistance", n_goals, params if params is not None else HindsightParams(),
                         hindsight_command)
