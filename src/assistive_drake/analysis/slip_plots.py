"""Figures and event times of the slip-adaptive grasp runs (like UCF-MANUS Figs. 4 and 5)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_slip_run", "slip_distances", "slip_events"]


def slip_events(t: np.ndarray, slip_measured: np.ndarray, slip_true: np.ndarray, *,
                lift_start: float, deadband: float, dropped: bool) -> dict:
    """Slip detection (the first non-zero reading after the lift starts) and arrest (the true
    slip velocity stays within the sensor's resolution for the rest of the run, ≥ 0.2 s;
    None if the object dropped or the lift has not started), s."""
    after = t >= lift_start
    hits = np.flatnonzero(after & np.isfinite(slip_measured)
                          & (np.abs(np.nan_to_num(slip_measured)) > 0))
    detected = float(t[hits[0]]) if hits.size else None
    slipping = np.flatnonzero(after & (np.abs(slip_true) > deadband))
    arrested = None
    if dropped or t[-1] < lift_start:
        arrested = None
    elif not slipping.size:
        arrested = float(lift_start)
    elif t[-1] - t[slipping[-1]] >= 0.2:
        arrested = float(t[slipping[-1]])
    return {"detected": detected, "arrested": arrested}


def slip_distances(t: np.ndarray, slip_distance: np.ndarray, *, lift_start: float,
                   arrested: float | None) -> tuple[float, float | None]:
    """(slip from the lift's start to the arrest or the end, creep after the arrest), m."""
    s0 = float(np.interp(lift_start, t, slip_distance)) if t[-1] >= lift_start \
        else float(slip_distance[-1])
    t_stop = arrested if arrested is not None else float(t[-1])
    at_stop = float(np.interp(t_stop, t, slip_distance))
    creep = float(slip_distance[-1] - at_stop) if arrested is not None else None
    return at_stop - s0, creep


def plot_slip_run(t: np.ndarray, applied: np.ndarray, measured: np.ndarray,
                  desired: np.ndarray, slip_measured: np.ndarray, slip_true: np.ndarray,
                  slip_distance: np.ndarray, t_state: np.ndarray, bottle_z: np.ndarray,
                  gripper_z: np.ndarray, *, min_force: float | None = None,
                  deadband: float = 0.0, lift_start: float | None = None,
                  detected: float | None = None, arrested: float | None = None,
                  title: str = "") -> Figure:
    """Applied, measured and desired force; slip velocity; slip distance; heights.

    Args:
        t: sample times of the 1 kHz signals (N,).
        applied: true normal force on the sensed finger, N (N,).
        measured: the force sensor's reading, N (N,).
        desired: the controller's desired force F_d, N (N,).
        slip_measured, slip_true: slip velocity read by the sensor (NaN in dropouts) and
            true, m/s (N,).
        slip_distance: the bottle's displacement relative to the pad along gravity, m (N,).
        t_state, bottle_z, gripper_z: times and heights of the bottle's bottom and the pads'
            centre above their start, m.
        min_force: the physical minimum holding force m·g/(2μ), N (a dashed line).
        deadband: the slip sensor's resolution, m/s (a shaded band).
        lift_start, detected, arrested: event times, s (vertical lines).
    """
    fig = Figure(figsize=(9, 8.5), layout="constrained")
    ax_f, ax_v, ax_d, ax_z = fig.subplots(4, 1, sharex=True)
    ax_f.plot(t, applied, color="tab:blue", label="applied force (true)")
    ax_f.plot(t, measured, color="tab:cyan", lw=0.6, alpha=0.7, label="force sensor")
    ax_f.plot(t, desired, color="tab:orange", ls="--", label="desired force F_d")
    if min_force is not None:
        ax_f.axhline(min_force, color="k", ls=":", lw=1,
                     label=f"m·g/(2μ) = {min_force:.2f} N")
    ax_f.set_ylabel("grip force [N]")
    top = np.nanmax(np.r_[applied, desired, 0.0])
    ax_f.set_ylim(0.0, 1.15 * max(top, min_force or 0.0, 0.5))
    ax_f.legend(fontsize="small", loc="upper left")
    ax_v.plot(t, 1e3 * slip_true, color="tab:gray", lw=1, label="true")
    ax_v.plot(t, 1e3 * slip_measured, color="tab:red", lw=1, label="slip sensor")
    if deadband > 0:
        ax_v.axhspan(-1e3 * deadband, 1e3 * deadband, color="tab:red", alpha=0.1,
                     label=f"resolution ±{1e3 * deadband:.1f} mm/s")
    ax_v.set_ylabel("slip velocity [mm/s]")
    ax_v.legend(fontsize="small", loc="upper left")
    ax_d.plot(t, 1e3 * slip_distance, color="tab:purple")
    ax_d.set_ylabel("slip distance [mm]")
    ax_z.plot(t_state, 1e3 * gripper_z, color="tab:green", label="gripper (pads)")
    ax_z.plot(t_state, 1e3 * bottle_z, color="tab:blue", label="bottle")
    ax_z.set_ylabel("height − start [mm]")
    ax_z.set_xlabel("time [s]")
    ax_z.legend(fontsize="small", loc="upper left")
    for ax in (ax_f, ax_v, ax_d, ax_z):
        ax.grid(True, alpha=0.3)
        for when, style, label in ((lift_start, "-", "lift"), (detected, "--", "slip detected"),
                                   (arrested, ":", "slip arrested")):
            if when is not None:
                ax.axvline(when, color="k", ls=style, lw=0.8, alpha=0.6)
    labels = [f"{name} {when:.2f} s" for name, when in (("lift", lift_start),
              ("slip detected", detected), ("arrested", arrested)) if when is not None]
    fig.suptitle((title or "slip-adaptive grasp") + ("\n" + ", ".join(labels) if labels else ""))
    return fig
