"""The poles of a scenario's closed loop, or of one of its systems, at a point of its
simulated run (``assistive-drake linearize``): the scenario is built, simulated and
linearised (:func:`~assistive_drake.analysis.linearization.linearize_at`), its poles
reported and their map written."""

from __future__ import annotations

import time
from pathlib import Path

from ..analysis.figures import save_figure
from ..analysis.linearization import Linearization, linearize_at, report_lines
from ..analysis.pole_plots import plot_poles
from ..build import build_diagram
from ..scenario_files import load_scenario

__all__ = ["FIGURE_SUFFIXES", "linearize_scenario", "pole_map_path"]

#: The pole map's file types.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def pole_map_path(scenario_name: str, system: str | None) -> Path:
    """``out/NAME/poles.png``, or ``out/NAME/poles_SYSTEM.png`` (a path's ``/`` as ``_``)."""
    stem = "poles" if system is None else "poles_" + system.replace("/", "_")
    return Path("out") / scenario_name / f"{stem}.png"


def linearize_scenario(name: str, *, system: str | None = None, at: float = 0.0,
                       method: str = "auto", out: Path | None = None,
                       echo=print) -> tuple[Linearization, Path]:
    """Builds scenario ``name`` (a shipped name or a file), simulates it to ``at`` seconds,
    linearises its closed loop or the subsystem ``system`` there, and writes the pole map to
    ``out`` (default :func:`pole_map_path`). ``echo`` is given each line to report (the
    progress of the simulation every 5 s of wall time, the poles). Returns the linearisation
    and the figure's path; raises
    :class:`~assistive_drake.analysis.linearization.LinearizeError` when it cannot."""
    scenario = load_scenario(name)
    built = build_diagram(scenario)
    what = "closed loop" if system is None else system
    echo(f"{scenario.name}: simulating to t = {at:g} s to linearise the {what} there ...")
    start = time.perf_counter()
    last = [start]

    def progress(t, total):
        now = time.perf_counter()
        if now - last[0] > 5.0 or t >= total:
            last[0] = now
            echo(f"  t = {t:.2f} / {total:g} s ({now - start:.0f} s)")

    result = linearize_at(built, system=system, at=at, method=method, progress=progress)
    for line in report_lines(result):
        echo(line)
    what = "closed loop" if system is None else result.name
    figure = plot_poles(result.poles, result.period,
                        title=f"{scenario.name}: {what} at t = {result.time:g} s")
    path = save_figure(figure, out if out is not None else pole_map_path(scenario.name, system))
    return result, path
