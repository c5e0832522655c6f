"""Figures of the HMI: decoding accuracy vs. units, decoded vs. intended velocity, the
trigger raster, the calibration sessions (matplotlib's object API, no pyplot)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_correlation_vs_units", "plot_decoded_vs_intended", "plot_trigger_raster",
           "plot_calibration"]

_AXES = "xyz"


def plot_correlation_vs_units(results: dict, bars: dict | None = None) -> Figure:
    """Held-out correlation per axis vs. well-tuned units.

    Args:
        results: {dims: [{"units", "seed", "correlation"}]} (from
            :func:`~assistive_drake.experiments.calibration.decoding_vs_units`); several
            seeds per unit count are drawn as mean and min–max.
        bars: {dims: the issue's bar} drawn as dashed lines (default 0.9 for 2-D, 0.8 3-D).
    """
    bars = bars if bars is not None else {2: 0.9, 3: 0.8}
    dims_list = sorted(results)
    fig = Figure(figsize=(4.8 * len(dims_list), 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(dims_list), sharey=True))
    for ax, dims in zip(axes, dims_list):
        rows = results[dims]
        units = sorted({r["units"] for r in rows})
        for i in range(dims):
            per = [np.array([r["correlation"][i] for r in rows if r["units"] == n])
                   for n in units]
            mean = np.array([p.mean() for p in per])
            ax.plot(units, mean, "o-", label=f"{_AXES[i]}")
            ax.fill_between(units, [p.min() for p in per], [p.max() for p in per], alpha=0.2)
        if dims in bars:
            ax.axhline(bars[dims], color="k", ls="--", lw=1, label=f"bar {bars[dims]:g}")
        ax.set_title(f"{dims}-D center-out (held out)")
        ax.set_xlabel("well-tuned units (of 96 channels)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize="small")
    axes[0].set_ylabel("correlation decoded vs intended")
    return fig


def plot_decoded_vs_intended(log, dims: int, seconds: float = 40.0,
                             decoded: np.ndarray | None = None) -> Figure:
    """The first ``seconds`` of a session: intended and decoded velocity per axis."""
    decoded = log["velocity_decoded"] if decoded is None else decoded
    t = log.t
    keep = t <= t[0] + seconds
    fig = Figure(figsize=(9, 1.8 * dims + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(dims, 1, sharex=True))
    for i, ax in enumerate(axes):
        ax.plot(t[keep], 100 * log["velocity_intended"][keep, i], color="k", lw=1.2,
                label="intended")
        ax.plot(t[keep], 100 * decoded[keep, i], color="tab:orange", lw=1, label="decoded")
        ax.set_ylabel(f"v{_AXES[i]} [cm/s]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", ncol=2, fontsize="small")
    axes[-1].set_xlabel("time [s]")
    return fig


def plot_trigger_raster(log, n_units: int = 15, seconds: float = 60.0,
                        threshold: float | None = None) -> Figure:
    """Spike raster of the tuned units, the LDA posterior, intended vs fired triggers."""
    t = log.t
    keep = t <= t[0] + seconds
    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax_r, ax_p, ax_t = fig.subplots(3, 1, sharex=True, height_ratios=[3, 1.2, 0.8])
    counts = log["spike_counts"][keep, :n_units]
    for i in range(counts.shape[1]):
        times = t[keep][counts[:, i] > 0]
        ax_r.vlines(times, i + 0.6, i + 1.4, lw=0.6, color="k")
    ax_r.set_ylabel("unit")
    ax_r.set_ylim(0.5, counts.shape[1] + 0.5)
    intended = log["trigger_intended"][keep, 0] > 0.5
    for ax in (ax_r, ax_p, ax_t):
        ax.fill_between(t[keep], 0, 1, where=intended, transform=ax.get_xaxis_transform(),
                        color="tab:green", alpha=0.15, lw=0)
    if "trigger_posterior" in log:
        ax_p.plot(t[keep], log["trigger_posterior"][keep, 0], color="tab:blue", lw=1)
        if threshold is not None:
            ax_p.axhline(threshold, color="k", ls="--", lw=0.8)
    ax_p.set_ylabel("posterior")
    ax_p.set_ylim(-0.05, 1.05)
    if "trigger" in log:
        fired = t[keep][log["trigger"][keep, 0] > 0.5]
        ax_t.vlines(fired, 0, 1, color="tab:red", lw=2, label="fired")
    ax_t.set_yticks([])
    ax_t.set_ylabel("trigger")
    ax_t.set_xlabel("time [s]  (green: trigger intended)")
    return fig


def plot_calibration(result) -> Figure:
    """Cursor paths (top view) of the open-loop and the closed-loop runs, and α."""
    runs = result.closed_loop
    fig = Figure(figsize=(4 * (1 + len(runs)) if runs else 4, 7), layout="constrained")
    grid = fig.add_gridspec(2, 1 + len(runs), height_ratios=[3, 1])
    paths = [("open loop", result.open_loop)] + [
        (f"closed loop {i + 1}\nα {h['alpha'][0]:.2f}→{h['alpha'][1]:.2f}", log)
        for i, (h, log) in enumerate(zip(result.history, runs))]
    for j, (title, log) in enumerate(paths):
        ax = fig.add_subplot(grid[0, j])
        p = log["p_WT"]
        ax.plot(100 * p[:, 0], 100 * p[:, 1], lw=0.6)
        goals = np.unique(np.round(log["p_WG"], 6), axis=0)
        ax.plot(100 * goals[:, 0], 100 * goals[:, 1], "o", mfc="none", ms=14, color="tab:red")
        ax.set_aspect("equal")
        ax.set_title(title, fontsize="small")
        ax.set_xlabel("x [cm]")
        if j == 0:
            ax.set_ylabel("y [cm]")
    ax = fig.add_subplot(grid[1, :])
    t0 = 0.0
    for log in runs:
        ax.plot(t0 + log.t, log["alpha"][:, 0], color="tab:purple")
        t0 += log.t[-1]
    ax.set_ylabel("α (D17)")
    ax.set_xlabel("closed-loop time [s]")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    return fig
