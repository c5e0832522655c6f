"""The autonomy study's table, figure and comparison with the papers (issue 28): per
assistance and scene, success with its Wilson interval, the UCF-MANUS phases, commands,
wrong-object grasps, objects pushed while aligning and the user's share of control."""

import numpy as np
from matplotlib.figure import Figure

from .intervals import wilson_interval

__all__ = ["AUTONOMY_PAPER", "autonomy_markdown", "autonomy_rows", "is_autonomy_study",
           "plot_autonomy"]

#: UCF-MANUS Table 2 (Ding et al. 2025; an able-bodied experienced user, 5 trials per mode):
#: (reach s, grasp and lift s, total s, commands); reach is detection + reaching.
AUTONOMY_PAPER = {"manual": (24.2, 3.9, 28.1, 10.6), "one-click": (30.7, 4.1, 34.9, 4.0),
                  "move suggestion": (57.2, 4.4, 62.0, 10.0)}
_NAMED = ("manual", "skills", "blend", "hindsight", "skills+blend", "skills+hindsight")


def is_autonomy_study(lines: list[dict]) -> bool:
    """A study whose cells name assistances (not only on/off)."""
    return any(line["cell"].get("assistance") in _NAMED for line in lines)


def _median(values):
    values = [v for v in values if v is not None]
    return float(np.median(values)) if values else None


def autonomy_rows(lines: list[dict]) -> list[dict]:
    """One row per (scenario, assistance) with the comparison's figures (all other
    conditions pooled)."""
    groups: dict[tuple, list[dict]] = {}
    for line in lines:
        if line.get("status") != "ok":
            continue
        cell = line["cell"]
        groups.setdefault((cell.get("scenario", ""), cell.get("assistance", "on")),
                          []).append(line["metrics"])
    rows = []
    for (scene, mode), ms in groups.items():
        won = [m for m in ms if m.get("success")]
        low, high = wilson_interval(len(won), len(ms))
        rows.append({
            "scenario": scene, "assistance": mode, "trials": len(ms), "successes": len(won),
            "success_low": low, "success_high": high,
            "task_time_s": _median(m.get("task_time_s") for m in won),
            "reach_s": _median(m.get("reach_s") for m in ms),
            "grasp_lift_s": _median(m.get("grasp_lift_s") for m in ms),
            "triggers": float(np.mean([m.get("triggers", 0) for m in ms])),
            "wrong_object_grasps": sum(m.get("wrong_object_grasps", 0) for m in ms),
            "pushed_while_aligning": sum(bool(m.get("target_pushed_while_aligning"))
                                         for m in ms),
            "objects_pushed": sum(m.get("objects_pushed", 0) for m in ms),
            "failed_grasps": sum(m.get("failed_grasps", 0) for m in ms),
            "user_dominant": _median(m.get("user_dominant_fraction") for m in ms),
            "path_length_m": _median(m.get("path_length_m") for m in ms),
        })
    order = {m: i for i, m in enumerate(_NAMED)}
    rows.sort(key=lambda r: (r["scenario"], order.get(r["assistance"], len(order))))
    return rows


def _f(x, fmt="{:.1f}") -> str:
    return "–" if x is None else fmt.format(x)


def autonomy_markdown(lines: list[dict], title: str = "") -> str:
    """The table (one row per scene and assistance) and UCF-MANUS Table 2 beside it."""
    rows = autonomy_rows(lines)
    out = [f"# {title or 'The autonomy spectrum'}", "",
           "| scene | assistance | success | 95 % interval | task time (s, median) | "
           "reach (s) | grasp + lift (s) | triggers | wrong-object grasps | target pushed "
           "while aligning | objects pushed | failed grasps | user dominant | path (m) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['scenario'] or '–'} | {r['assistance']} | {r['successes']}/{r['trials']} | "
            f"{r['success_low']:.2f}–{r['success_high']:.2f} | {_f(r['task_time_s'])} | "
            f"{_f(r['reach_s'])} | {_f(r['grasp_lift_s'])} | {r['triggers']:.1f} | "
            f"{r['wrong_object_grasps']} | {r['pushed_while_aligning']}/{r['trials']} | "
            f"{r['objects_pushed']} | {r['failed_grasps']} | "
            f"{_f(r['user_dominant'], '{:.0%}')} | {_f(r['path_length_m'], '{:.2f}')} |")
    out += ["", "UCF-MANUS Table 2 (Ding et al. 2025; one able-bodied, experienced user with a "
            "SpaceMouse, five pick-and-place trials per mode):", "",
            "| mode | reach (detection + reaching, s) | grasp + lift (s) | total (s) | "
            "commands |", "|---|---|---|---|---|"]
    for mode, (reach, grasp, total, commands) in AUTONOMY_PAPER.items():
        out.append(f"| {mode} | {reach} | {grasp} | {total} | {commands:g} |")
    return "\n".join(out) + "\n"


def plot_autonomy(rows: list[dict], title: str = "") -> Figure:
    """Success (Wilson interval), reach time, the trials whose target was pushed while
    aligning, and the user's share, against assistance; one marker per scene."""
    fig = Figure(figsize=(15, 4), layout="constrained")
    axes = fig.subplots(1, 4)
    scenes = list(dict.fromkeys(r["scenario"] for r in rows))
    modes = list(dict.fromkeys(r["assistance"] for r in rows))
    x = {m: i for i, m in enumerate(modes)}
    for j, scene in enumerate(scenes):
        group = [r for r in rows if r["scenario"] == scene]
        xs = np.array([x[r["assistance"]] for r in group]) + 0.08 * (j - 0.5)
        rate = np.array([r["successes"] / r["trials"] for r in group])
        err = np.array([[rt - r["success_low"], r["success_high"] - rt]
                        for rt, r in zip(rate, group)]).T
        axes[0].errorbar(xs, rate, yerr=err, marker="o", capsize=3, ls="", label=scene or "–")
        for ax, key in ((axes[1], "reach_s"), (axes[3], "user_dominant")):
            y = np.array([np.nan if r[key] is None else r[key] for r in group], dtype=float)
            ax.plot(xs, y, marker="o", ls="", label=scene or "–")
        pushed = np.array([r["pushed_while_aligning"] / r["trials"] for r in group])
        axes[2].plot(xs, pushed, marker="s", ls="", label=scene or "–")
    for ax, label, ylim in ((axes[0], "success rate", (-0.05, 1.05)),
                            (axes[1], "reach: start to the valid grasp (s, median)", None),
                            (axes[2], "trials with the target pushed while aligning",
                             (-0.05, 1.05)),
                            (axes[3], "user's command dominant (share of free control)",
                             (-0.05, 1.05))):
        ax.set_xticks(range(len(modes)), modes, rotation=30, ha="right")
        ax.set_ylabel(label)
        if ylim:
            ax.set_ylim(*ylim)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


#: Why our numbers and the papers' differ, one sentence each (what is compared, and what the
#: simulation leaves out or adds).
AUTONOMY_WHY = """
## Beside the papers

- **The user.** UCF-MANUS's Table 2 is one able-bodied, experienced SpaceMouse user (a
  benchmark, the authors say, "for the upper limit of performance"); ours is the simulated
  iBCI participant `dlr_s3` (its decision times, dwell, lapses and noisy 2-D or 3-D
  steering), so every phase is longer and the command counts are triggers, not SpaceMouse
  button presses.
- **The task.** UCF-MANUS times a pick-and-place; ours the DLR drinking task, whose reach
  phase (start to the valid grasp) is what is comparable; grasp and lift are the skills'
  (fixed) or the participant's (manual).
- **Detection.** UCF-MANUS's one-click and suggestion modes spend 14–16 s detecting the
  object; none of our modes detects (the goal inference reads the decoded velocity, the
  policies the objects' true poses), so our reach has no detection phase — and one-click
  and move suggestion are not in the task diagram yet.
- **Shared autonomy.** Dragan & Srinivasa (2013) and Javdani et al. (2018) claim that
  blending helps only once the prediction is confident, while hindsight optimisation helps
  from the start toward what the candidate goals have in common; the `user dominant`
  column shows the price in the user's share of control.
- **DLR.** The DLR participant's two aborted trials were bottles pushed while aligning; the
  `target pushed while aligning` column counts the same event (the bottle moved more than
  1 cm before its valid grasp).
"""
