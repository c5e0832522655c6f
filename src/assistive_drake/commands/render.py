"""``assistive-drake render NAME``: write the built diagram's Graphviz picture next to its
scenario file (NAME.svg; a .dot file if Graphviz's ``dot`` is missing)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from ..build import build_diagram
from ..scenario_files import load_scenario

__all__ = ["register"]


def register(subparsers) -> None:
    render = subparsers.add_parser(
        "render", help="write the diagram's Graphviz SVG",
        description="Write NAME.svg (Graphviz) of the built diagram next to the scenario "
                    "file, or a .dot file if `dot` is missing.")
    render.add_argument("name", metavar="NAME", help="scenario name or file path")
    render.add_argument("--out", type=Path, default=None,
                        help="output file (.svg or .dot; default: next to the scenario)")
    render.add_argument("--max-depth", type=int, default=1, help="Graphviz nesting depth")
    render.set_defaults(handler=_run)


def _run(args) -> int:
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
