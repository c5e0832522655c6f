"""A study's results per cell: success rate (Wilson 95 % interval), task time, assistive
fraction; written as ``summary.csv``, ``summary.md`` and ``summary.png``."""

import csv
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .autonomy_summary import (AUTONOMY_WHY, autonomy_markdown, autonomy_rows,
                               is_autonomy_study, plot_autonomy)
from .figures import save_figure
from .intervals import wilson_interval

__all__ = ["PAPER", "failure_reason", "markdown_table", "paper_markdown", "plot_summary",
           "summarize", "wilson_interval", "write_summary"]


def _mean_interval(values) -> tuple[float | None, float | None, float | None]:
    """Mean and its normal 95 % interval (None if empty)."""
    values = np.asarray([v for v in values if v is not None], dtype=float)
    if values.size == 0:
        return None, None, None
    mean = float(values.mean())
    if values.size == 1:
        return mean, mean, mean
    half = 1.96 * float(values.std(ddof=1)) / math.sqrt(values.size)
    return mean, mean - half, mean + half


def summarize(lines: list[dict]) -> list[dict]:
    """One row per cell (in the order cells first appear): trials, failed (raised),
    successes, success rate with its interval, task time and assistive fraction of the
    successful trials (mean and interval), failed grasps, drops."""
    cells: dict[str, list[dict]] = {}
    for line in lines:
        label = " ".join(f"{k}={v}" for k, v in line["cell"].items())
        cells.setdefault(label, []).append(line)
    rows = []
    for label, group in cells.items():
        ok = [g for g in group if g.get("status") == "ok"]
        won = [g["metrics"] for g in ok if g["metrics"].get("success")]
        low, high = wilson_interval(len(won), len(ok))
        time_mean, time_low, time_high = _mean_interval(m["task_time_s"] for m in won)
        frac, frac_low, frac_high = _mean_interval(m["assistive_fraction"] for m in won)
        rows.append({
            "cell": label, **group[0]["cell"], "trials": len(group),
            "errors": len(group) - len(ok), "successes": len(won),
            "success_rate": len(won) / len(ok) if ok else None,
            "success_low": low, "success_high": high,
            "task_time_s": time_mean, "task_time_low": time_low, "task_time_high": time_high,
            "assistive_fraction": frac, "assistive_low": frac_low, "assistive_high": frac_high,
            "failed_grasps": sum(g["metrics"].get("failed_grasps", 0) for g in ok),
            "dropped": sum(bool(g["metrics"].get("dropped")) for g in ok),
        })
    return rows


def _fmt(value, digits=2) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(rows: list[dict]) -> str:
    head = ("| cell | trials | success | 95 % interval | task time (s) | assistive | "
            "failed grasps | dropped |\n|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        raised = f" ({r['errors']} raised)" if r["errors"] else ""
        lines.append(
            f"| {r['cell']} | {r['trials']}{raised} | {r['successes']}/"
            f"{r['trials'] - r['errors']} | {_fmt(r['success_low'])}–"
            f"{_fmt(r['success_high'])} | {_fmt(r['task_time_s'], 1)} | "
            f"{_fmt(r['assistive_fraction'])} | {r['failed_grasps']} | {r['dropped']} |\n")
    return head + "".join(lines)


def _with_interval(rows: list[dict], key: str, low: str, high: str):
    """Values (NaN where None) and their asymmetric error bars (2 × n)."""
    y = np.array([r[key] if r[key] is not None else np.nan for r in rows])
    err = np.array([[r[key] - r[low], r[high] - r[key]] if r[key] is not None else [0, 0]
                    for r in rows]).T
    return y, err


def plot_summary(rows: list[dict], title: str = "") -> Figure:
    """Success rate and task time per cell, grouped by assistance, with 95 % intervals;
    against the units if the grid varies them."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    ax_s, ax_t = fig.subplots(1, 2)
    by_units = all("n_tuned" in r for r in rows)
    groups: dict[str, list[dict]] = {}
    for r in rows:
        key = ", ".join(f"{k} {r[k]}" for k in ("assistance", "hmi", "modulation_hz",
                                                "visual_delay_s") if k in r)
        groups.setdefault(key or "all", []).append(r)
    for i, (label, group) in enumerate(groups.items()):
        x = (np.array([r["n_tuned"] for r in group], dtype=float) if by_units
             else np.arange(len(group)) + 0.1 * i)
        for ax, key, low, high in ((ax_s, "success_rate", "success_low", "success_high"),
                                   (ax_t, "task_time_s", "task_time_low", "task_time_high")):
            y, err = _with_interval(group, key, low, high)
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
    xlabel = "well-tuned units" if by_units else "cell"
    ax_s.set(xlabel=xlabel, ylabel="success rate", ylim=(-0.05, 1.05),
             title="success (95 % Wilson interval)")
    ax_t.set(xlabel=xlabel, ylabel="task time of the successes (s)",
             title="task time (mean, 95 % interval)")
    ax_s.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def write_summary(out: Path, lines: list[dict], title: str = "",
                  participant=None) -> list[Path]:
    """Writes ``summary.csv``, ``summary.md``, ``paper.md`` and ``summary.png`` into ``out``;
    ``participant``: the study's :class:`~assistive_drake.hmi.ParticipantProfile`, if any
    (``paper.md`` then says who it is, and a cohort's spread)."""
    out = Path(out)
    rows = summarize(lines)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with (out / "summary.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    (out / "summary.md").write_text((f"# {title}\n\n" if title else "") + markdown_table(rows))
    if is_autonomy_study(lines):
        paper = autonomy_markdown(lines, title) + AUTONOMY_WHY
        if participant is not None:
            paper += "\n".join(participant_markdown(participant)) + "\n"
        (out / "paper.md").write_text(paper)
        png = save_figure(plot_autonomy(autonomy_rows(lines), title), out / "summary.png")
    else:
        (out / "paper.md").write_text(paper_markdown(lines, title, participant))
        png = save_figure(plot_summary(rows, title), out / "summary.png")
    return [out / "summary.csv", out / "summary.md", out / "paper.md", Path(png)]


#: The papers' numbers (../shared/PAPER_RESULTS.md): DLR drinking (assistance on), and
#: UCF-MANUS Table 2 (manual mode vs. one-click assisted mode of their pick task).
PAPER = {"dlr_success": (4, 6), "dlr_task_time_s": (80.0, 130.0),
         "dlr_assistive": (0.25, 0.47), "manus_manual": (10.6, 28.1),
         "manus_one_click": (4.0, 34.9)}

#: Why ours differ, one sentence each (what the simulation leaves out or adds).
WHY = {
    "success": "Our participant never tires and retries a stuck hand, and the contact "
               "reflex stops most pushes into the bottle; what remains fails as the "
               "paper's two aborts did: the bottle pushed while aligning (here until it "
               "falls over).",
    "failures": "With assistance the grasp, lift and release are skills (the release "
                "lowers the bottle to the table first); without it the participant opens "
                "the hand itself, often before the bottle is down, and with few units the "
                "trigger may never come near enough to the bottle for a skill to start.",
    "task_time": "The simulated participant steers straight at each sub-goal at up to "
                 "0.12 m/s with a 0.2 s visual delay and no pauses, hesitation or rest "
                 "between sub-goals; the DLR participant's valid grasps came at about 20 s.",
    "assistive": "The share depends on our skills' durations (lift 20 cm at 8 cm/s, a 50° "
                 "tilt at up to 0.6 rad/s, release at 4 cm/s, 8 s of drinking) and on the "
                 "free-control time, which is shorter here; the paper's skill speeds are "
                 "not given.",
    "commands": "UCF-MANUS counts button presses of a joystick-like interface in a pick "
                "task; ours are decoded BCI triggers of the drinking task, so only the "
                "ratio between manual and assisted compares.",
}


def failure_reason(metrics: dict) -> str:
    """What ended a failed trial: the bottle knocked over, dropped, every sub-goal done but
    the bottle not put back as the task requires, or the time ran out (with ``every
    trigger away from the bottle`` when no trigger started a skill)."""
    if metrics.get("knocked_over"):
        return "knocked over"
    if metrics.get("dropped"):
        return "dropped"
    if metrics.get("task_complete"):
        return "done, but the bottle not put back in place"
    triggers = metrics.get("triggers", 0)
    if triggers and metrics.get("ignored_triggers", 0) == triggers:
        return "out of time (every trigger away from the bottle)"
    return "out of time"


#: With a participant profile, the sentences that described the proportional participant.
WHY_PROFILE = {
    "success": "The participant is the profile's (below): its steering noise, pauses and "
               "short trigger attempts are what a failed trial is made of, besides the "
               "physics of pushing the bottle.",
    "task_time": "The participant is the profile's (below): the task time is its "
                 "steering, deciding, dwelling, resting and retrying; what was chosen to "
                 "match the DLR's trial and what is held out is listed there.",
}


def participant_markdown(profile) -> list[str]:
    """Who the participant is: a profile's name, description, sources and cohort spread."""
    out = ["", f"## The participant: `{profile.name}`", "", " ".join(profile.description.split()),
           ""]
    out += [f"- {source}" for source in profile.sources]
    if profile.cohort:
        out += ["", "A virtual cohort: every seed draws another person from",
                "", "| parameter | distribution |", "|---|---|"]
        out += [f"| `{path}` | {d.spread()} |" for path, d in sorted(profile.cohort.items())]
    return out


def paper_markdown(lines: list[dict], title: str = "", participant=None) -> str:
    """Our numbers per assistance condition (all other conditions pooled) next to the
    papers', with one sentence on each difference; ``participant``: the study's profile
    (:func:`participant_markdown`)."""
    out = [f"# {title or 'The study against the papers'}\n",
           "| | ours: assistance on | ours: assistance off | paper |", "|---|---|---|---|"]
    stats = {}
    for mode in ("on", "off"):
        ok = [g["metrics"] for g in lines
              if g.get("status") == "ok" and g["cell"].get("assistance", "on") == mode]
        won = [m for m in ok if m.get("success")]
        times = [m["task_time_s"] for m in won]
        frac = [m["assistive_fraction"] for m in won]
        triggers = [m["triggers"] for m in ok if "triggers" in m]
        ended = {}
        for m in ok:
            if not m.get("success"):
                reason = failure_reason(m)
                ended[reason] = ended.get(reason, 0) + 1
        stats[mode] = {
            "failures": ", ".join(f"{n} {reason}" for reason, n in sorted(
                ended.items(), key=lambda item: -item[1])) or "none" if ok else "–",
            "success": f"{len(won)}/{len(ok)}" if ok else "–",
            "task_time": (f"{min(times):.0f}–{max(times):.0f} s (median "
                          f"{float(np.median(times)):.0f})" if times else "–"),
            "assistive": (f"{100 * min(frac):.0f}–{100 * max(frac):.0f} %" if frac else "–"),
            "commands": f"{np.mean(triggers):.1f} triggers" if triggers else "–"}
    d = PAPER
    rows = [("trials that succeed", "success",
             f"DLR: {d['dlr_success'][0]} of {d['dlr_success'][1]}"),
            ("what ended the failed trials", "failures",
             "DLR: 2 aborted (bottle pushed while aligning)"),
            ("task time of the successes", "task_time",
             f"DLR: {d['dlr_task_time_s'][0]:.0f}–{d['dlr_task_time_s'][1]:.0f} s"),
            ("time in assistive skills", "assistive",
             f"DLR: {100 * d['dlr_assistive'][0]:.0f}–{100 * d['dlr_assistive'][1]:.0f} %"),
            ("commands per trial", "commands",
             f"UCF-MANUS: manual {d['manus_manual'][0]} ({d['manus_manual'][1]} s), one-click "
             f"{d['manus_one_click'][0]:.0f} ({d['manus_one_click'][1]} s)")]
    for label, key, paper in rows:
        out.append(f"| {label} | {stats['on'][key]} | {stats['off'][key]} | {paper} |")
    out.append("")
    why = {**WHY, **WHY_PROFILE} if participant is not None else WHY
    out += [f"- **{label}**: {why[key]}" for label, key, _ in rows]
    if participant is not None:
        out += participant_markdown(participant)
    return "\n".join(out) + "\n"
