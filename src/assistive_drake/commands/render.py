"""``assistive-drake render NAME``: write the built diagram's Graphviz picture next to its
scenario file (NAME.svg; a .dot file if Graphviz's ``dot`` is missing)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..render import DotError, render_scenario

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
    try:
        lines = render_scenario(args.name, args.out, args.max_depth)
    except DotError as e:
        print(f"error: dot failed: {str(e).splitlines()[0:1]}", file=sys.stderr)
        return 1
    for line in lines:
        print(line)
    return 0
