"""Where the finger loop rests before a run starts: the hand is powered and holds its open
posture against gravity.

The cascade (D8, D9) has no gravity term, so at rest in free space (q̇ = 0, no contact:
τ_f = 0) its drive torque is τ = (1 + K_T) K_P (q_fd − q) and the fingers sag until that
torque carries their weight, τ + τ_g(q) = 0 (τ_g: the plant's gravity forces on the hand's
joints, which depend on the arm's posture). Started instead at q = q_fd with the loop's states
at zero, the fingers fall freely for the loop's two samples of delay (hand5's abduction joints
at ≈ 300 rad/s²) and swing to that sag: the arm's momentum observer, whose hand is one rigid
body, reads the reaction as an external torque of up to 1.2 N·m on the shoulder and 0.4 N·m
on the wrist in the first 5 ms (0.6 N·m with the plant's ports computed when read, over the
wrist's 0.5 N·m contact threshold).
"""

import dataclasses

import numpy as np

__all__ = ["FingerLoopRest", "finger_loop_rest"]


@dataclasses.dataclass(frozen=True)
class FingerLoopRest:
    """The finger loop at rest (per hand joint, in the model's order)."""
    q: np.ndarray
    """Joint positions: q_fd with the position PD's gravity sag, inside the joint limits."""
    tau_fd: np.ndarray
    """The position PD's torque K_P (q_fd − q) (D8)."""
    tau: np.ndarray
    """The drive's torque (1 + K_T) τ_fd (D9 with τ_f = 0), within the effort limits: what
    the cascade commands and the drive applies."""


def finger_loop_rest(plant, context, hand, kp, k_t: float, q_fd, effort,
                     tolerance: float = 1e-12, max_iterations: int = 50) -> FingerLoopRest:
    """The rest state of the finger loop of ``hand`` (a model instance of ``plant``) with the
    rest of the plant as in ``context`` (a plant context; its hand positions are changed).

    Solves τ(q) + τ_g(q) = 0 by the fixed point q ← clip(q_fd + τ_g(q) / ((1 + K_T) K_P))
    (a contraction while the fingers' gravity stiffness is below the loop's, as for any
    usable K_P). A joint that gravity pushes onto a limit rests on it; a joint with
    K_P = 0 stays at q_fd.

    Raises:
        ValueError: no rest posture (gravity beats K_P or the drive's effort limit).
    """
    kp, q_fd, effort = (np.asarray(x, dtype=float).reshape(-1) for x in (kp, q_fd, effort))
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(hand)
              if plant.get_joint(j).num_velocities() == 1]
    if not (len(joints) == kp.size == q_fd.size == effort.size):
        raise ValueError(f"finger_loop_rest: {len(joints)} hand joints, got {kp.size} K_P, "
                         f"{q_fd.size} q_fd, {effort.size} effort limits")
    v_index = [j.velocity_start() for j in joints]
    lower = np.array([j.position_lower_limits()[0] for j in joints])
    upper = np.array([j.position_upper_limits()[0] for j in joints])
    gain = (1.0 + k_t) * kp
    held = gain > 0
    q = np.clip(q_fd, lower, upper)
    for _ in range(max_iterations):
        plant.SetPositions(context, hand, q)
        tau_g = plant.CalcGravityGeneralizedForces(context)[v_index]
        q_next = q.copy()
        q_next[held] = np.clip(q_fd[held] + tau_g[held] / gain[held], lower[held], upper[held])
        step = np.abs(q_next - q).max()
        q = q_next
        if step <= tolerance:
            break
    else:
        raise ValueError(f"finger_loop_rest: the fingers find no rest posture within "
                         f"{max_iterations} iterations (K_P too weak against gravity?)")
    plant.SetPositions(context, hand, q)
    tau_fd = kp * (q_fd - q)
    tau = gain * (q_fd - q)
    if np.any(np.abs(tau) > effort):
        worst = int(np.argmax(np.abs(tau) / effort))
        raise ValueError(f"finger_loop_rest: joint {joints[worst].name()} needs "
                         f"{abs(tau[worst]):.3g} N·m to hold its posture, over its effort "
                         f"limit {effort[worst]:.3g} N·m")
    return FingerLoopRest(q=q, tau_fd=tau_fd, tau=tau)
