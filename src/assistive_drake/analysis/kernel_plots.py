"""Figures of the control kernel: reach tracking, walls, contact."""

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_reach"]


def plot_reach(t, p, p_d, level, force, segments, walls_params) -> Figure:
    """TCP position vs desired, the box walls, collision level and robot–table force.

    Args:
        t: (N,) times; p, p_d: (3, N) actual and desired TCP positions; level: (N,)
        collision level; force: (N,) hand–table contact force; segments: [(name, start,
        end)]; walls_params: :class:`VirtualEnvironmentParams`.
    """
    fig = Figure(figsize=(10, 8), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True, height_ratios=[3, 1.2, 1, 1])
    ax = axes[0]
    for i, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
        ax.plot(t, p[i], color=color, label=f"{name}")
        ax.plot(t, p_d[i], color=color, ls="--", lw=1, label=f"{name} desired")
        for bound in (walls_params.box_min[i], walls_params.box_max[i]):
            ax.axhline(bound, color=color, lw=0.6, ls=":")
    if walls_params.table_z is not None:
        ax.axhline(walls_params.table_z, color="k", lw=0.8, ls=":", label="table wall")
    ax.set_ylabel("TCP position [m]")
    ax.legend(ncol=4, fontsize="small")
    axes[1].plot(t, 1e3 * np.linalg.norm(p_d - p, axis=0), color="tab:purple")
    axes[1].set_ylabel("‖x_d − x‖ [mm]")
    axes[2].step(t, level, where="post", color="tab:orange")
    axes[2].set_yticks([0, 1, 2], ["none", "contact", "collision"])
    axes[2].set_ylabel("reflex")
    axes[3].plot(t, force, color="tab:brown")
    axes[3].set_ylabel("robot–table [N]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for name, start, _ in segments:
            ax.axvline(start, color="grey", lw=0.5)
    for name, start, end in segments:
        axes[0].text((start + end) / 2, axes[0].get_ylim()[1], name, ha="center", va="bottom",
                     fontsize="small")
    return fig
