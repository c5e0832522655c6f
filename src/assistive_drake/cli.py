"""The ``assistive-drake`` command line.

``assistive-drake run NAME``     simulate a scenario, write replay.html, metrics.json, figure
``assistive-drake render NAME``  write the diagram's Graphviz picture next to its scenario
``assistive-drake list``         the scenarios that ship with the package

Extending it: a diagram module (``assistive_drake/scenarios/NAME.py``) may add options to
``run NAME`` with ``add_arguments(parser)`` / ``apply_arguments(scenario, args)``; a module in
``assistive_drake/commands/`` with ``register(subparsers)`` adds a subcommand (it sets
``handler=`` with ``set_defaults``; the handler takes the parsed args, returns the exit code).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["main"]


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}")
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="assistive-drake",
        description="Build, simulate, analyse and linearise assistive robots on Drake.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="simulate a scenario and write its replay and metrics",
                         description="Simulate a scenario; write DIR/replay.html, "
                                     "DIR/metrics.json and DIR/figure.png.")
    run.add_argument("name", metavar="NAME", help="scenario name (e.g. drinking) or file path")
    run.add_argument("--out", type=Path, default=None,
                     help="output folder (default: out/NAME)")
    run.add_argument("--duration", type=_positive_float, default=None,
                     help="simulated seconds (default: the scenario's)")
    run.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's)")
    run.add_argument("--no-html", action="store_true",
                     help="do not record Meshcat or write replay.html (faster)")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    run.add_argument("--live", action="store_true",
                     help="watch it live: start Meshcat's server, print its URL, run at "
                          "--rate (Ctrl-C stops and writes what was simulated)")
    run.add_argument("--rate", type=_positive_float, default=1.0,
                     help="with --live: the target realtime rate (default 1.0)")
    run.add_argument("--port", type=int, default=None,
                     help="with --live: Meshcat's port (default: the first free from 7000)")
    run.epilog = ("A scenario's diagram may take more options: "
                  "`assistive-drake run NAME --options` lists them.")
    run.add_argument("--options", action="store_true",
                     help="list the options this scenario's diagram adds, and exit")

    render = sub.add_parser("render", help="write the diagram's Graphviz SVG",
                            description="Write NAME.svg (Graphviz) of the built diagram next to "
                                        "the scenario file, or a .dot file if `dot` is missing.")
    render.add_argument("name", metavar="NAME", help="scenario name or file path")
    render.add_argument("--out", type=Path, default=None,
                        help="output file (.svg or .dot; default: next to the scenario)")
    render.add_argument("--max-depth", type=int, default=1, help="Graphviz nesting depth")

    sub.add_parser("list", help="list the scenarios shipped with the package",
                   description="List the scenarios shipped with the package.")
    run.set_defaults(handler=_cmd_run)
    render.set_defaults(handler=_cmd_render)
    sub.choices["list"].set_defaults(handler=_cmd_list)
    _register_commands(sub)
    return parser


def _register_commands(sub) -> None:
    import importlib
    import pkgutil

    from . import commands
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)


def _scenario_options(scenario, extra: list[str]):
    """Parses the options the scenario's diagram module adds to ``run`` (exit 2 if bad);
    returns the scenario with them applied (a new one: a loaded scenario is never mutated)."""
    from .scenario_files import diagram_module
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


def _cmd_run(args) -> int:
    from pydrake.geometry import Meshcat

    from .analysis import save_figure
    from .build import build_diagram
    from .scenario_files import load_scenario
    from .simulate import simulate, write_html, write_metrics

    scenario = load_scenario(args.name)
    scenario = _scenario_options(scenario, ["--help"] if args.options else args.extra)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(
            scenario.simulation, seed=args.seed))
    if args.no_html:
        scenario = dataclasses.replace(scenario, recording=dataclasses.replace(
            scenario.recording, html=False))
    out = args.out if args.out is not None else Path("out") / scenario.name
    meshcat = _live_meshcat(args.port) if args.live else (
        Meshcat() if scenario.recording.html else None)
    built = build_diagram(scenario, meshcat)
    for note in built.notes:
        print(f"note: {note}")
    if args.live:
        print(f"live: open {meshcat.web_url()} (rate {args.rate:g}; Ctrl-C stops)", flush=True)
    result = simulate(built, args.duration, progress=not args.no_progress,
                      target_realtime_rate=args.rate if args.live else None, live=args.live)
    written = [write_metrics(result.metrics, out / "metrics.json")]
    if built.figure is not None:
        written.append(save_figure(built.figure(result.simulator.get_context()),
                                   out / f"{built.figure_name}.png"))
    if scenario.recording.html:
        written.append(write_html(built, out / "replay.html"))
    svg = _write_svg(built.diagram.GetGraphvizString(max_depth=1), out / "diagram.svg")
    if svg is not None:
        written.append(svg)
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


def _live_meshcat(port: int | None):
    """Meshcat's server for ``--live``; a port in use (or out of range) is a one-line
    :class:`ScenarioError`."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from .scenario import ScenarioError
    params = MeshcatParams()
    if port is not None:
        if not 1 <= port <= 65535:
            raise ScenarioError(f"--port: expected 1..65535, got {port}")
        params.port = port
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise ScenarioError(f"--live: cannot start Meshcat on port {port}: "
                            f"{str(e).splitlines()[0]}") from None


def _write_svg(dot_text: str, target: Path) -> Path | None:
    """The Graphviz SVG of ``dot_text`` at ``target`` (None, and a note, without ``dot``)."""
    dot = shutil.which("dot")
    if dot is None:
        print("note: Graphviz `dot` is not installed: no diagram.svg (apt-get install graphviz)")
        return None
    svg = subprocess.run([dot, "-Tsvg"], input=dot_text, capture_output=True, text=True)
    if svg.returncode != 0:
        print(f"note: dot failed, no {target.name}: {svg.stderr.strip()[:200]}")
        return None
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(svg.stdout)
    return target


def _cmd_render(args) -> int:
    from .build import build_diagram
    from .scenario_files import load_scenario

    scenario = load_scenario(args.name)
    built = build_diagram(scenario)
    dot_text = built.diagram.GetGraphvizString(max_depth=args.max_depth)
    target = args.out if args.out is not None else \
        Path(scenario.source).parent / f"{scenario.name}.svg"
    target.parent.mkdir(parents=True, exist_ok=True)
    dot = shutil.which("dot")
    if dot is None or target.suffix == ".dot":
        dot_path = target.with_suffix(".dot")
        dot_path.write_text(dot_text)
        print(f"wrote {dot_path}")
        if dot is None:
            print("Graphviz `dot` is not installed, so no SVG was made: install it "
                  "(Debian/Ubuntu: `apt-get install graphviz`) and run this again.")
        return 0
    svg = subprocess.run([dot, "-Tsvg"], input=dot_text, capture_output=True, text=True)
    if svg.returncode != 0:
        print(f"error: dot failed: {svg.stderr.strip().splitlines()[0:1]}", file=sys.stderr)
        return 1
    target.write_text(svg.stdout)
    print(f"wrote {target}")
    return 0


def _cmd_list(args) -> int:
    from .scenario_files import available_scenarios, load_scenario
    for name in available_scenarios():
        print(f"{name:16s} {load_scenario(name).description}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``assistive-drake``; returns the exit code. Run as the command (no
    ``argv``), it first re-executes itself with mimalloc preloaded where that is installed
    (:mod:`assistive_drake.allocator`)."""
    from .allocator import AllocatorError, reexec_with_fast_allocator
    from .scenario import ScenarioError

    if argv is None:
        try:
            reexec_with_fast_allocator()
        except AllocatorError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    parser = _parser()
    args, extra = parser.parse_known_args(argv)
    if extra and args.command != "run":
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    args.extra = extra
    level = logging.INFO if args.verbose else logging.WARNING
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger("drake").setLevel(level)
    try:
        return args.handler(args)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
