"""Timeline of an assisted task (the DLR paper's Fig. 13): which mode the planner was in when,
and whether each transition was caused by the user or by a sensor (matplotlib's object API, no
pyplot).

A transition record is anything with the attributes ``t`` (s), ``source`` (the mode left),
``target`` (the mode entered) and ``cause`` (a string starting with ``"user"`` for a user
trigger or ``"sensor"`` for the grasp check, contact, position, timeout or face tracker). The run
starts in ``"MOVE"`` at t = 0. The two free-control modes are ``"MOVE"`` (hand empty) and
``"MOVE_WITH_OBJECT"``; every other mode name is a skill.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..planner import FREE_MODES, SAFE_STOP

__all__ = ["assistive_fraction", "mode_intervals", "plot_task_timeline"]

START_MODE = "MOVE"
NOT_SKILLS = FREE_MODES + (SAFE_STOP,)
"""Modes that are no assistive skill: free control and the stop after a fault."""
_FREE_LABELS = {"MOVE": "free control, hand empty",
                "MOVE_WITH_OBJECT": "free control, with object"}
_FREE_COLORS = {"MOVE": "0.55", "MOVE_WITH_OBJECT": "0.3"}
_TRIGGER_LABEL = "trigger"


def _check(transitions, t_end: float) -> tuple:
    """The records as a tuple, after checking t_end, times, the mode chain and the causes."""
    if not isinstance(t_end, (int, float, np.integer, np.floating)) or not math.isfinite(t_end) \
            or t_end <= 0:
        raise ValueError(f"t_end must be a finite number > 0 s, got {t_end!r}")
    records = tuple(transitions)
    mode, t_prev = START_MODE, 0.0
    for i, r in enumerate(records):
        try:
            t, source, target, cause = float(r.t), r.source, r.target, r.cause
        except AttributeError:
            raise ValueError(f"transition {i} lacks t/source/target/cause: {r!r}") from None
        except (TypeError, ValueError):
            raise ValueError(f"transition {i}: t must be a number, got {r.t!r}") from None
        if not all(isinstance(s, str) for s in (source, target, cause)):
            raise ValueError(f"transition {i}: source, target and cause must be strings: {r!r}")
        if not math.isfinite(t) or t < 0:
            raise ValueError(f"transition {i} at t={t!r} s: times must be finite and >= 0")
        if t > t_end:
            raise ValueError(f"transition {i} at t={t:g} s is after t_end={t_end:g} s")
        if t < t_prev:
            raise ValueError(f"transition {i} at t={t:g} s is before the previous one "
                             f"({t_prev:g} s): transitions must be in time order")
        if source != mode:
            raise ValueError(f"transition {i} at t={t:g} s leaves {source!r} but the run is in "
                             f"{mode!r} (the run starts in {START_MODE!r})")
        _cause_kind(cause, i)
        mode, t_prev = target, t
    return records


def _cause_kind(cause: str, i: int) -> str:
    c = cause.strip().lower()
    for kind in ("user", "sensor"):
        if c.startswith(kind):
            return kind
    raise ValueError(f"transition {i}: cause must start with 'user' or 'sensor', got {cause!r}")


def mode_intervals(transitions: Iterable, t_end: float) -> list[tuple[str, float, float]]:
    """The intervals spent in each mode, in time order: ``[(mode, t0, t1), ...]``.

    The run starts in ``"MOVE"`` at 0 and the last mode lasts until ``t_end``. Intervals of zero
    length (two transitions at the same time, or one at ``t_end``) are left out.

    Raises:
        ValueError: t_end ≤ 0, a transition before 0 or after t_end, transitions out of time
            order, a transition whose source is not the mode the run is in, or a cause that
            starts with neither "user" nor "sensor".
    """
    records = _check(transitions, t_end)
    out = []
    mode, t0 = START_MODE, 0.0
    for r in records:
        t = float(r.t)
        if t > t0:
            out.append((mode, t0, t))
        mode, t0 = r.target, t
    if t_end > t0:
        out.append((mode, t0, float(t_end)))
    return out


def assistive_fraction(transitions: Iterable, t_end: float,
                       free_modes: Sequence[str] = NOT_SKILLS) -> float:
    """Fraction of [0, t_end] the planner spent in skills (any mode not in ``free_modes``:
    free control, ``SAFE_STOP``)."""
    spent = sum(t1 - t0 for mode, t0, t1 in mode_intervals(transitions, t_end)
                if mode not in free_modes)
    return spent / float(t_end)


def _rows(records, skill_order) -> list[str]:
    seen = [m for r in records for m in (r.source, r.target)]
    if skill_order is not None:
        skill_order = list(skill_order)
        bad = [s for s in skill_order if s in FREE_MODES]
        if bad:
            raise ValueError(f"skill_order must not name the free-control modes: {bad}")
        if len(set(skill_order)) != len(skill_order):
            raise ValueError(f"skill_order names a skill twice: {skill_order}")
        first = skill_order
    else:
        first = []
    skills = list(dict.fromkeys(first + [m for m in seen if m not in FREE_MODES]))
    return list(FREE_MODES) + skills


def plot_task_timeline(transitions: Iterable, t_end: float, *,
                       skill_order: Sequence[str] | None = None,
                       triggers: Sequence[float] | np.ndarray | None = None,
                       faults: Sequence[tuple] = (),
                       title: str = "") -> Figure:
    """The task's timeline: a row per mode with a bar for each interval spent in it.

    Rows from top to bottom: "free control, hand empty" (MOVE), "free control, with object"
    (MOVE_WITH_OBJECT), the skills (in ``skill_order``, then any others in order of first
    appearance; skills of ``skill_order`` that never ran keep an empty row), and, when
    ``triggers`` is given, a "trigger" row with a tick at each time the decoded trigger fired
    (also the triggers the planner ignored). At each transition a marker sits on the entered
    row at the transition's time: a star for a user-caused one, a circle for a sensor-caused one.
    Each of ``faults`` is a red band from its start to its end (or the run's), labelled; the
    stop it causes is the ``SAFE_STOP`` row's bar.

    Args:
        transitions: records with attributes ``t, source, target, cause`` in time order.
        t_end: end of the run [s]; the x axis spans [0, t_end].
        skill_order: order of the skill rows.
        triggers: times [s] at which the decoded trigger fired, within [0, t_end].
        faults: (start, end or None, label) of each injected fault.
        title: the figure's title; the skills' share of the run is appended.

    Raises:
        ValueError: as :func:`mode_intervals`; triggers not a 1-D array of times in [0, t_end].
    """
    records = tuple(transitions)
    intervals = mode_intervals(records, t_end)
    rows = _rows(records, skill_order)
    if triggers is not None:
        trig = np.asarray(triggers, dtype=float)
        if trig.ndim != 1:
            raise ValueError(f"triggers must be a 1-D array of times, got shape {trig.shape}")
        if trig.size and (not np.all(np.isfinite(trig)) or trig.min() < 0 or trig.max() > t_end):
            raise ValueError(f"trigger times must be finite and within [0, {t_end:g}] s")
        rows.append(_TRIGGER_LABEL)
    y = {m: i for i, m in enumerate(rows)}
    n_skills = len(rows) - len(FREE_MODES) - (triggers is not None)
    skill_colors = _skill_colors(rows[len(FREE_MODES):len(FREE_MODES) + n_skills])

    fig = Figure(figsize=(10, max(3.0, 1.0 + 0.3 * len(rows))), layout="constrained")
    ax = fig.add_subplot()
    h = 0.6
    for mode, t0, t1 in intervals:
        color = _FREE_COLORS.get(mode) or skill_colors[mode]
        ax.broken_barh([(t0, t1 - t0)], (y[mode] - h / 2, h), facecolors=color,
                       edgecolors="none")
    # The two free-control rows are set apart from the skills, as in the paper's panels.
    ax.axhline(len(FREE_MODES) - 0.5, color="0.7", lw=0.8)
    marks = {"user": ([], []), "sensor": ([], [])}
    for i, r in enumerate(records):
        xs, ys = marks[_cause_kind(r.cause, i)]
        xs.append(float(r.t))
        ys.append(y[r.target])
    ax.plot(*marks["user"], ls="none", marker="*", ms=11, mfc="gold", mec="k", mew=0.7,
            zorder=3, label="user command")
    ax.plot(*marks["sensor"], ls="none", marker="o", ms=6.5, mfc="white", mec="k", mew=1.0,
            zorder=3, label="sensor decision")
    handles = ax.get_lines()[-2:]
    for start, end, label in faults:
        if start <= t_end:
            ax.axvspan(start, t_end if end is None else min(end, t_end), color="tab:red",
                       alpha=0.12, zorder=0)
            ax.axvline(start, color="tab:red", lw=1.2)
            ax.text(start, -0.45, f" {label}", color="tab:red", fontsize="small",
                    va="top", ha="left")
    if faults:
        handles.append(Line2D([], [], color="tab:red", lw=1.2, label="injected fault"))
    if triggers is not None:
        yt = y[_TRIGGER_LABEL]
        ax.axhspan(yt - 0.5, yt + 0.5, color="0.93", zorder=0)
        ax.vlines(trig, yt - 0.3, yt + 0.3, color="tab:red", lw=1.0)
        handles.append(Line2D([], [], color="tab:red", lw=1.0, label="decoded trigger"))
    ax.set_yticks(range(len(rows)),
                  labels=[_FREE_LABELS.get(m, m) for m in rows])
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ax.set_xlim(0.0, float(t_end))
    ax.set_xlabel("time (s)")
    ax.grid(True, axis="x", alpha=0.3)
    ax.tick_params(axis="y", length=0)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
              frameon=False)
    share = sum(t1 - t0 for m, t0, t1 in intervals if m not in NOT_SKILLS) / float(t_end)
    summary = f"assistive skills {100 * share:.0f} % of {float(t_end):g} s"
    fig.suptitle(f"{title} — {summary}" if title else summary)
    return fig


def _skill_colors(skills: Sequence[str]) -> dict[str, tuple]:
    """A colour per skill, leaving out the greys that draw the free-control rows."""
    from matplotlib import colormaps
    if len(skills) <= 9:
        palette = [c for i, c in enumerate(colormaps["tab10"].colors) if i != 7]
    else:
        palette = [c for i, c in enumerate(colormaps["tab20"].colors) if i not in (14, 15)]
    return {s: palette[i % len(palette)] for i, s in enumerate(skills)}
