"""Linear policy blending toward the most likely goal, arbitrated by the goal's confidence
(Dragan & Srinivasa, "A policy-blending formalism for shared control", IJRR 2013)."""

# No `from __future__ import annotations`: PolicyBlendingParams is loaded from scenario YAML.
import dataclasses

import numpy as np

from ..validation import ScenarioError, check_number
from .goal_inference import distance_cost_gradient
from .shared_control_policy import SharedControlPolicy

__all__ = ["PolicyBlending", "PolicyBlendingParams", "arbitration", "blend", "user_share"]


def arbitration(confidence: float, alpha_max: float, c_low: float, c_high: float) -> float:
    """α = α_max · clip((c − c_low)/(c_high − c_low), 0, 1): Dragan & Srinivasa's arbitration
    as a function of the confidence c in the predicted goal (linear, between "timid" — no
    help — and "aggressive" — α_max)."""
    if not np.isfinite(confidence):
        return 0.0
    return float(alpha_max * np.clip((confidence - c_low) / (c_high - c_low), 0.0, 1.0))


def user_share(user, robot) -> float:
    """‖user‖ / (‖user‖ + ‖robot‖) of the two contributions to a command; 1 when both are 0."""
    a, r = float(np.linalg.norm(user)), float(np.linalg.norm(robot))
    return 1.0 if a + r == 0.0 else a / (a + r)


def blend(u_user, p, goals, posterior, params: "PolicyBlendingParams"):
    """(u, α, user share, u_robot) of Dragan & Srinivasa's blend (:class:`PolicyBlending`)."""
    dims = params.dims
    u_user = np.asarray(u_user, dtype=float)[:dims]
    if not np.all(np.isfinite(u_user)):
        u_user = np.zeros(dims)
    goals = np.asarray(goals, dtype=float).reshape(-1, 3)
    b = np.asarray(posterior, dtype=float)
    b = np.where(np.isfinite(b) & np.all(np.isfinite(goals), axis=1), b, 0.0)
    p = np.asarray(p, dtype=float)
    u_robot, alpha = np.zeros(dims), 0.0
    if b.max() > 0.0 and np.all(np.isfinite(p)):
        k = int(np.argmax(b))
        u_robot = -params.v_max * distance_cost_gradient(p, goals[k], params.delta, dims)
        alpha = arbitration(float(b[k]), params.alpha_max, params.c_low, params.c_high)
    user, robot = (1.0 - alpha) * u_user, alpha * u_robot
    return user + robot, alpha, user_share(user, robot), u_robot


@dataclasses.dataclass(frozen=True)
class PolicyBlendingParams:
    """Parameters of :class:`PolicyBlending`."""
    alpha_max: float = 0.5
    """α at full confidence: the robot's largest share. Our choice: at 0.5 the user can
    always cancel the robot's help by pushing against it at ``v_max`` (Dragan & Srinivasa's
    users preferred more help when the prediction was right, and could not recover from a
    wrong aggressive one)."""
    c_low: float = 0.5
    """Below this posterior of the most likely goal, no help (α = 0): 0.5, the goal is more
    likely than all the others together (our choice)."""
    c_high: float = 0.9
    """From this posterior on, α = α_max: 0.9, the confidence the issue asks the inference to
    reach before the hand is within 5 cm (our choice)."""
    v_max: float = 0.12
    """The robot's policy's speed far from the goal, m/s: the participant's usual speed (the
    full push of ``PolicyParams``, ``NeuralPopulationParams.velocity_scale_mps``)."""
    delta: float = 0.04
    """Huber δ of the distance cost, m (as :class:`~.goal_inference.GoalInferenceParams`):
    within δ the robot slows as v_max·d/δ, an exponential arrival (time constant δ/v_max =
    0.33 s) without overshoot."""
    dims: int = 2
    """Velocity components: 2 (parallel to the table) or 3."""

    def check(self, where: str = "PolicyBlendingParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}alpha_max", self.alpha_max, low=0.0, high=1.0)
        check_number(where, f"{p}c_low", self.c_low, low=0.0, high=1.0)
        check_number(where, f"{p}c_high", self.c_high, low=0.0, high=1.0)
        if not self.c_high > self.c_low:
            raise ScenarioError(f"{where}: {p}c_high: expected a number > c_low "
                                f"({self.c_low:g}), got {self.c_high!r}")
        check_number(where, f"{p}v_max", self.v_max, low=0.0, low_open=True, high=10.0)
        check_number(where, f"{p}delta", self.delta, low=0.0, low_open=True, high=10.0)
        if self.dims not in (2, 3):
            raise ScenarioError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")


class PolicyBlending(SharedControlPolicy):
    """Shared control by linear policy blending toward the most likely goal.

    .. pydrake_system::

        name: PolicyBlending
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

    Dragan & Srinivasa, "A policy-blending formalism for shared control", IJRR 2013 (the
    blend u = A(U, P) = (1 − α) U + α P of the user's input U and the robot's prediction P,
    α from the confidence in the prediction)::

        g* = argmax_g b(g),  c = b(g*)                          (b: posterior)
        α = α_max · clip((c − c_low)/(c_high − c_low), 0, 1)
        u_robot = −v_max ∇V_g*(x)                               (the Huber cost's gradient)
        u = (1 − α) u_user + α u_robot

    with u_user = ``velocity`` (``dims``, world; non-finite: zero), x = ``p_WT`` and the goals
    ``p_WGoals`` (3n, world; a goal with a NaN coordinate is ignored, as a NaN posterior
    entry). The robot's policy moves at v_max far from the goal and slows as v_max·d/δ
    within δ, so it arrives without overshoot. No goal (all posteriors 0): α = 0, u = u_user.

    Outputs (direct feedthrough, one cache entry): ``velocity`` (dims, the blend), ``alpha``
    (1), ``user_share`` (1: ‖(1 − α)u_user‖ / (‖(1 − α)u_user‖ + ‖α u_robot‖), 1 when both are
    0) and ``robot_velocity`` (dims, u_robot). No state.
    """

    def __init__(self, n_goals: int, params: PolicyBlendingParams | None = None):
        super().__init__("PolicyBlending", n_goals, params if params is not None else PolicyBlendingParams(),
                         blend)
