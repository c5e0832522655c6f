"""Graphviz pictures of built diagrams: the ``diagram.svg`` beside a run's outputs
(``assistive-drake run``) and a scenario's ``NAME.svg`` next to its file (``render``). Both
need Graphviz's ``dot``; without it a run skips its picture and ``render`` writes the
``.dot`` text instead, each with a note saying how to install it."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from .build import build_diagram
from .scenario_files import load_scenario

__all__ = ["DotError", "render_scenario", "write_svg"]


class DotError(RuntimeError):
    """Graphviz's ``dot`` failed; the message is its standard error."""


def write_svg(dot_text: str, target: Path) -> Path | None:
    """The Graphviz SVG of ``dot_text`` at ``target`` (None, and a note, without ``dot`` or
    when it fails: a run's outputs do not depend on its picture)."""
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


def render_scenario(name: str, out: Path | None = None, max_depth: int = 1) -> list[str]:
    """Builds scenario ``name`` and writes its diagram's picture (nested ``max_depth`` deep)
    at ``out`` (default: ``NAME.svg`` next to the scenario file): an SVG, or the ``.dot``
    text if ``out`` ends in ``.dot`` or ``dot`` is missing. Returns the lines to tell the
    user; raises :class:`DotError` if ``dot`` fails."""
    scenario = load_scenario(name)
    built = build_diagram(scenario)
    dot_text = built.diagram.GetGraphvizString(max_depth=max_depth)
    target = out if out is not None else Path(scenario.source).parent / f"{scenario.name}.svg"
    target.parent.mkdir(parents=True, exist_ok=True)
    dot = shutil.which("dot")
    if dot is None or target.suffix == ".dot":
        dot_path = target.with_suffix(".dot")
        dot_path.write_text(dot_text)
        lines = [f"wrote {dot_path}"]
        if dot is None:
            lines.append("Graphviz `dot` is not installed, so no SVG was made: install it "
                         "(Debian/Ubuntu: `apt-get install graphviz`) and run this again.")
        return lines
    svg = subprocess.run([dot, "-Tsvg"], input=dot_text, capture_output=True, text=True)
    if svg.returncode != 0:
        raise DotError(svg.stderr.strip())
    target.write_text(svg.stdout)
    return [f"wrote {target}"]
