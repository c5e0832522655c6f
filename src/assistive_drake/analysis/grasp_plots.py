"""Figures of grasp runs and of the grasp outcome against the hand's offset."""

import dataclasses

import numpy as np
from matplotlib.figure import Figure

from ..hand.grasp_truth import bottle_in_hand

__all__ = ["SITUATION_COLORS", "SITUATION_ORDER", "plot_grasp_log", "plot_grasp_run",
           "plot_offset_sweep"]

#: The four situations of Vogel et al. 2015, Fig. 4, in plotting order.
SITUATION_ORDER = ("no_contact", "valid", "not_enclosed", "pushed_out")
SITUATION_COLORS = {"no_contact": "0.6", "valid": "tab:green", "not_enclosed": "tab:orange",
                    "pushed_out": "tab:red"}
_FINGERS = ("thumb", "index", "middle", "ring", "little")


def plot_grasp_run(t, q_hand, bottle_in_hand, t_state, state, angle, error, script,
                   title: str = "") -> Figure:
    """One grasp run: finger angles, the bottle in the hand, γ̃ and f̃, the grasp state.

    Args:
        t: sample times (n).
        q_hand: hand joint positions (15 × n), joint order of hand5.
        bottle_in_hand: bottle origin in the tcp frame (3 × n), m.
        t_state, state: times and GraspState values of the check.
        angle, error: γ̃ (5 × m, rad) and f̃ (5 × m, N) at ``t_state``.
        script: the scenario's GraspScript (for the phase marks).
    """
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    marks = [("grasp", script.close_time), ("check", script.check_time),
             ("lifted", script.lift_end)]
    ax = axes[0, 0]
    for i, finger in enumerate(_FINGERS):
        ax.plot(t, q_hand[3 * i + 1], color=f"C{i}", label=f"{finger} proximal")
        ax.plot(t, q_hand[3 * i + 2], color=f"C{i}", ls="--")
    ax.set_ylabel("flexion (rad)")
    ax.set_title("finger joints (solid proximal, dashed distal)")
    ax.legend(fontsize=7, ncol=2)
    ax = axes[0, 1]
    for k, name in enumerate(("x (stacking)", "y (closing)", "z (approach)")):
        ax.plot(t, 1000 * (bottle_in_hand[k] - bottle_in_hand[k, 0] * (k == 0)),
                label=name if k else f"{name} − start")
    ax.set_ylabel("bottle in the tcp frame (mm)")
    ax.set_title("where the bottle is in the hand")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for i, finger in enumerate(_FINGERS):
        ax.plot(t_state, np.degrees(angle[i]), color=f"C{i}", label=finger)
    ax.set_ylim(0, 180)
    ax.set_ylabel("γ̃ (deg)")
    ax.set_xlabel("time (s)")
    ax.set_title("angle between estimated and desired fingertip force")
    ax.legend(fontsize=8)
    ax2 = axes[1, 1]
    for i, finger in enumerate(_FINGERS):
        ax2.plot(t_state, error[i], color=f"C{i}", label=finger)
    ax2.set_ylabel("f̃ = ‖f_ext‖ − ‖f_fd‖ (N)")
    ax2.set_xlabel("time (s)")
    labels = {0: "no contact", 1: "valid", 2: "not enclosed", 3: "pushed out"}
    ax3 = ax2.twinx()
    ax3.step(t_state, state, where="post", color="k", lw=1.5)
    ax3.set_yticks(list(labels), [labels[k] for k in labels])
    ax3.set_ylim(-0.3, 3.3)
    ax2.set_title("force error and grasp state (black)")
    for ax in axes.ravel():
        for name, when in marks:
            ax.axvline(when, color="0.7", lw=0.8)
            ax.text(when, ax.get_ylim()[1], name, fontsize=7, ha="left", va="top",
                    color="0.4")
    fig.suptitle(title, fontsize=10)
    return fig


def plot_offset_sweep(offsets_mm, check, truth, lift_slip_mm=None, axis_mm=None,
                      valid_range_mm=None, title: str = "") -> Figure:
    """Grasp outcome against the lateral offset of the hand.

    Args:
        offsets_mm: the offsets (n).
        check, truth: per offset, the check's state and the ground truth (labels).
        lift_slip_mm: optional slip during the lift per offset (NaN where not lifted).
        axis_mm: optional (2 × n) bottle centre relative to the tcp at the check, (y, z)
            (NaN where the bottle was knocked over).
        valid_range_mm: optional (low, high) to shade.
    """
    offsets_mm = np.asarray(offsets_mm, dtype=float)
    rows = 2 if axis_mm is not None or lift_slip_mm is not None else 1
    fig = Figure(figsize=(11, 3.2 * rows + 0.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    ax = axes[0]
    level = {s: k for k, s in enumerate(SITUATION_ORDER)}
    for label, states, marker, y_shift in (("grasp check", check, "o", 0.08),
                                           ("ground truth", truth, "x", -0.08)):
        y = np.array([level[s] for s in states]) + y_shift
        colors = [SITUATION_COLORS[s] for s in states]
        ax.scatter(offsets_mm, y, c=colors, marker=marker, s=40, label=label)
    ax.set_yticks(range(len(SITUATION_ORDER)), [s.replace("_", " ") for s in SITUATION_ORDER])
    ax.set_ylim(-0.5, len(SITUATION_ORDER) - 0.5)
    if valid_range_mm is not None:
        ax.axvspan(*valid_range_mm, color="tab:green", alpha=0.12,
                   label=f"valid: {valid_range_mm[0]:+.0f} … {valid_range_mm[1]:+.0f} mm")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(title or "grasp outcome against the lateral offset")
    ax.grid(alpha=0.3)
    if rows > 1:
        ax = axes[1]
        if axis_mm is not None:
            axis_mm = np.asarray(axis_mm, dtype=float)
            ax.plot(offsets_mm, axis_mm[1], "o-", color="tab:blue",
                    label="bottle beyond the tcp\nalong the approach (mm)")
            ax.plot(offsets_mm, axis_mm[0], "s-", color="tab:purple",
                    label="bottle lateral to the tcp (mm)")
            over = np.isnan(axis_mm[1])
            if np.any(over):
                ax.plot(offsets_mm[over], np.zeros(np.count_nonzero(over)), "v", color="0.3",
                        label="bottle knocked over (tilt > 30°)")
        if lift_slip_mm is not None:
            ax.plot(offsets_mm, lift_slip_mm, "^-", color="tab:green",
                    label="slip during the 10 cm lift (mm)")
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set_ylabel("mm")
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("lateral offset of the bottle from the tcp, toward the four "
                        "fingers (mm)")
    return fig


def plot_grasp_log(station, log, scenario) -> Figure:
    """:func:`plot_grasp_run` of a grasp diagram's logs (a LogTrace with ``state``,
    ``grasp_state``, ``force_angle``, ``force_error``)."""
    plant = station.plant
    scratch = plant.CreateDefaultContext()
    q0 = plant.GetJointByName(f"{_FINGERS[0]}_abduction", station.hand).position_start()
    x = log.trace("state")
    bottle = np.array([bottle_in_hand(station, scratch, x[:, k]).translation()
                       for k in range(x.shape[1])]).T.reshape(3, -1)
    return plot_grasp_run(log.times, x[q0:q0 + 3 * len(_FINGERS)], bottle, log.times,
                          log.trace("grasp_state")[0], log.trace("force_angle"),
                          log.trace("force_error"), scenario.script,
                          title=f"{scenario.name}: placement "
                                f"{dataclasses.asdict(scenario.placement)}, "
                                f"{scenario.bottle.fill} bottle")
