"""``assistive-drake list``: the scenarios that ship with the package, one a line with its
description."""

from __future__ import annotations

from ..scenario_files import available_scenarios, load_scenario

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser("list", help="list the scenarios shipped with the package",
                              description="List the scenarios shipped with the package.")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    for name in available_scenarios():
        print(f"{name:16s} {load_scenario(name).description}")
    return 0
