"""``assistive-drake run NAME``: simulate a scenario; write DIR/replay.html, DIR/metrics.json,
its figure and DIR/diagram.svg.

A diagram module (``assistive_drake/scenarios/NAME.py``, or the task diagram) may add options
to ``run NAME`` with ``add_arguments(parser)`` / ``apply_arguments(scenario, args)``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from pydrake.geometry import Meshcat

from ..build import build_diagram
from ..live import live_meshcat
from ..scenario_files import diagram_module, load_scenario
from ..simulate import simulate, write_run
from ..validation import number_argument

__all__ = ["register"]

_POSITIVE = number_argument(float, low=0.0, low_open=True)


def register(subparsers) -> None:
    run = subparsers.add_parser(
        "run", help="simulate a scenario and write its replay and metrics",
        description="Simulate a scenario; write DIR/replay.html, DIR/metrics.json and "
                    "DIR/figure.png.")
    run.add_argument("name", metavar="NAME", help="scenario name (e.g. drinking) or file path")
    run.add_argument("--out", type=Path, default=None,
                     help="output folder (default: out/NAME)")
    run.add_argument("--duration", type=_POSITIVE, default=None,
                     help="simulated seconds (default: the scenario's)")
    run.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's)")
    run.add_argument("--no-html", action="store_true",
                     help="do not record Meshcat or write replay.html (faster)")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    run.add_argument("--live", action="store_true",
                     help="watch it live: start Meshcat's server, print its URL, run at "
                          "--rate (Ctrl-C stops and writes what was simulated)")
    run.add_argument("--rate", type=_POSITIVE, default=1.0,
                     help="with --live: the target realtime rate (default 1.0)")
    run.add_argument("--port", type=int, default=None,
                     help="with --live: Meshcat's port (default: the first free from 7000)")
    run.epilog = ("A scenario's diagram may take more options: "
                  "`assistive-drake run NAME --options` lists them.")
    run.add_argument("--options", action="store_true",
                     help="list the options this scenario's diagram adds, and exit")
    run.set_defaults(handler=_run)


def _scenario_options(scenario, extra: list[str]):
    """Parses the options the scenario's diagram module adds to ``run`` (exit 2 if bad);
    returns the scenario with them applied (a new one: a loaded scenario is never mutated)."""
    module = diagram_module(scenario.diagram, scenario.source)
    parser = argparse.ArgumentParser(prog=f"assistive-drake run {scenario.name}",
                                     description=f"Options of the {scenario.diagram} diagram.")
    add = getattr(module, "add_arguments", None)
    if add is not None:
        add(parser)
    args = parser.parse_args(extra)
    apply = getattr(module, "apply_arguments", None)
    if apply is None:
        return scenario
    changed = apply(scenario, args)
    return scenario if changed is None else changed


def _run(args) -> int:
    scenario = load_scenario(args.name)
    scenario = _scenario_options(scenario, ["--help"] if args.options else args.extra)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(
            scenario.simulation, seed=args.seed))
    if args.no_html:
        scenario = dataclasses.replace(scenario, recording=dataclasses.replace(
            scenario.recording, html=False))
    out = args.out if args.out is not None else Path("out") / scenario.name
    meshcat = live_meshcat(args.port) if args.live else (
        Meshcat() if scenario.recording.html else None)
    built = build_diagram(scenario, meshcat)
    for note in built.notes:
        print(f"note: {note}")
    if args.live:
        print(f"live: open {meshcat.web_url()} (rate {args.rate:g}; Ctrl-C stops)", flush=True)
    result = simulate(built, args.duration, progress=not args.no_progress,
                      target_realtime_rate=args.rate if args.live else None, live=args.live)
    written = write_run(built, result, out, html=scenario.recording.html)
    m = result.metrics
    if built.summary is not None:
        for line in built.summary(m):
            print(line)
    print(f"{scenario.name}: simulated {m['sim_time_s']:.2f} s in {m['wall_time_s']:.2f} s "
          f"(realtime factor {m['realtime_factor']:.2f})"
          f"{'; interrupted, what was simulated is written' if m.get('interrupted') else ''}")
    for path in written:
        print(f"wrote {path}")
    return 0
