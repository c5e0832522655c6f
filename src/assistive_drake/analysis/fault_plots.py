"""The fault matrix as a figure: kind × joint per phase, each cell the verdict, its delay,
the worst wall penetration of the true TCP and the peak force on the table."""

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

__all__ = ["plot_fault_matrix"]

_GOOD, _QUIET, _BAD = "#9fd49f", "#e8e3a6", "#ee9a9a"


def _cell(row: dict) -> tuple[str, str]:
    """(colour, text) of one case: green right verdict, yellow an actuator fault that never
    lost enough torque to be seen (and moved nothing), red anything else."""
    if row["correct"]:
        colour = _GOOD
        delay = row.get("delay_observable_s", row["delay_s"])
        head = f"{1e3 * delay:.0f} ms"
    elif row["verdict"] == 0 and row.get("observable_at_s", 0.0) is None:
        colour, head = _QUIET, "unseen"
    else:
        colour = _BAD
        head = f"{row['verdict']}@j{row['verdict_joint']}" if row["verdict"] else "missed"
    force = row.get("peak_table_force_N") or 0.0
    text = f"{head}\n{1e3 * row['max_wall_penetration_m']:.0f} mm\n{force:.0f} N"
    return colour, text


def plot_fault_matrix(rows: list[dict], title: str = "fault matrix") -> Figure:
    """One panel per phase (reach, lift, carry): rows the fault kinds, columns the joints."""
    phases = list(dict.fromkeys(r["phase"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    joints = sorted({r["joint"] for r in rows})
    figure = Figure(figsize=(1.1 * len(joints) + 2.0, 0.75 * len(kinds) * len(phases) + 1.0),
                    layout="constrained")
    axes = figure.subplots(len(phases), 1, squeeze=False)[:, 0]
    for ax, phase in zip(axes, phases):
        mine = {(r["kind"], r["joint"]): r for r in rows if r["phase"] == phase}
        ax.set_xlim(-0.5, len(joints) - 0.5)
        ax.set_ylim(len(kinds) - 0.5, -0.5)
        for i, kind in enumerate(kinds):
            for k, joint in enumerate(joints):
                row = mine.get((kind, joint))
                if row is None:
                    continue
                colour, text = _cell(row)
                ax.add_patch(_rect(k, i, colour))
                ax.text(k, i, text, ha="center", va="center", fontsize=6.5)
        ax.set_xticks(np.arange(len(joints)), [f"joint {j}" for j in joints], fontsize=8)
        ax.set_yticks(np.arange(len(kinds)), kinds, fontsize=8)
        ax.set_title(phase, fontsize=9, loc="left")
        ax.tick_params(length=0)
    figure.suptitle(f"{title}: verdict delay / worst true-TCP wall penetration / peak table "
                    f"force (green right, yellow never lost enough torque to be seen, red "
                    f"wrong)", fontsize=8)
    return figure


def _rect(x: float, y: float, colour: str) -> Rectangle:
    return Rectangle((x - 0.48, y - 0.48), 0.96, 0.96, facecolor=colour, edgecolor="white")
