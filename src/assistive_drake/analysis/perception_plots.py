"""Figures of the perception scenarios: face tracking, virtual visual servoing, the fetch."""

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_face_tracking", "plot_fetch", "plot_vvs_convergence"]


def plot_face_tracking(t_frames, tracked, truth, flag, t, p_tcp, mouth) -> Figure:
    """Tracked vs true mouth, the tracking error, the sudden-motion flag and the hand–mouth
    distance.

    Args:
        t_frames: (N,) frame times; tracked, truth: (3, N) tracked and true mouth positions;
        flag: (N,) sudden-motion flag; t: (M,) times; p_tcp, mouth: (3, M) TCP and true mouth.
    """
    fig = Figure(figsize=(10, 8), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True, height_ratios=[3, 1.2, 0.8, 1.2])
    ax = axes[0]
    for i, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
        ax.plot(t_frames, truth[i] - truth[i, 0], color=color, label=f"mouth {name}")
        ax.plot(t_frames, tracked[i] - truth[i, 0], color=color, ls="--", lw=1,
                label=f"tracked {name}")
    ax.set_ylabel("mouth − start [m]")
    ax.legend(ncol=3, fontsize="small")
    axes[1].plot(t_frames, 1e3 * np.linalg.norm(tracked - truth, axis=0), color="tab:purple")
    axes[1].set_ylabel("3-D error [mm]")
    axes[2].step(t_frames, flag, where="post", color="tab:orange")
    axes[2].set_yticks([0, 1], ["", "sudden"])
    axes[2].set_ylabel("flag")
    axes[3].plot(t, np.linalg.norm(p_tcp - mouth, axis=0), color="tab:brown")
    axes[3].set_ylabel("hand–mouth [m]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle("Stereo face tracking (ISAC two 1-D searches) and the hand's offset servo")
    return fig


def plot_vvs_convergence(residuals_px, errors_m=None, errors_rad=None) -> Figure:
    """Image residual ‖s − s*‖ (px) per VVS iteration, and pose errors if given."""
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    k = np.arange(len(residuals_px))
    ax.semilogy(k, np.maximum(residuals_px, 1e-12), marker="o", label="‖s − s*‖ [px]")
    if errors_m is not None:
        ax.semilogy(k, np.maximum(np.asarray(errors_m) * 1e3, 1e-12), marker="s",
                    label="position error [mm]")
    if errors_rad is not None:
        ax.semilogy(k, np.maximum(np.degrees(errors_rad), 1e-12), marker="^",
                    label="orientation error [deg]")
    ax.set_xlabel("iteration")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("Virtual visual servoing (Mobi eqs. 4–9, Algorithm 1)")
    return fig


def plot_fetch(t, base, base_goal, hand_error_m, hand_error_rad, mode, mode_names) -> Figure:
    """The fetch: base path and goal, the hand's pose error, the sequencer's mode.

    Args:
        t: (N,) times; base: (3, N) base pose [x, y, θ]; base_goal: (3,) final goal;
        hand_error_m, hand_error_rad: (N,) arm-servo errors; mode: (N,) mode index;
        mode_names: names of the modes.
    """
    fig = Figure(figsize=(10, 8), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.2, 1])
    ax = top.subplots()
    ax.plot(base[0], base[1], color="tab:blue", label="base path")
    ax.plot(*base_goal[:2], marker="*", ms=14, color="tab:red", ls="", label="base goal")
    ax.set_ylim(min(-0.3, base[1].min() - 0.1), max(0.3, base[1].max() + 0.1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    axes = bottom.subplots(3, 1, sharex=True)
    axes[0].plot(t, hand_error_m, color="tab:purple")
    axes[0].set_ylabel("hand error [m]")
    axes[1].plot(t, np.degrees(hand_error_rad), color="tab:green")
    axes[1].set_ylabel("[deg]")
    axes[2].step(t, mode, where="post", color="tab:orange")
    axes[2].set_yticks(range(len(mode_names)), mode_names, fontsize="small")
    axes[2].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle("Fetch: gesture trigger, base visual servo, arm visual servo, grasp")
    return fig
