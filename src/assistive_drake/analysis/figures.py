"""Figures of runs, drawn with matplotlib's object API (no pyplot, so no GUI backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_hold_run", "save_figure"]


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Saves ``fig`` as PNG (or the format of ``path``'s suffix)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def plot_hold_run(t: np.ndarray, q_arm: np.ndarray, tcp_xyz: np.ndarray,
                  bottle_xyz: np.ndarray | None = None, title: str = "") -> Figure:
    """Joint drift of the held arm, TCP drift and bottle height over time.

    Args:
        t: sample times (N,); q_arm: arm joint angles (n, N); tcp_xyz: TCP position (3, N);
        bottle_xyz: bottle position (3, N) or None.
    """
    fig = Figure(figsize=(9, 6.5), layout="constrained")
    ax_q, ax_p, ax_b = fig.subplots(3, 1, sharex=True)
    for i, q in enumerate(q_arm):
        ax_q.plot(t, np.degrees(q - q[0]), label=f"joint {i + 1}")
    ax_q.set_ylabel("q − q(0) [deg]")
    ax_q.legend(ncol=7, fontsize="small", loc="upper left")
    drift = np.linalg.norm(tcp_xyz - tcp_xyz[:, :1], axis=0)
    ax_p.plot(t, 1e3 * drift, color="tab:red")
    ax_p.set_ylabel("TCP drift [mm]")
    if bottle_xyz is not None:
        ax_b.plot(t, 1e3 * (bottle_xyz[2] - bottle_xyz[2, 0]), color="tab:blue")
        ax_b.set_ylabel("bottle z − z(0) [mm]")
    else:
        ax_b.set_visible(False)
    ax_b.set_xlabel("time [s]")
    for ax in (ax_q, ax_p, ax_b):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "arm held by gravity compensation + joint damping")
    return fig
