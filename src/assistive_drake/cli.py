"""The ``assistive-drake`` command line.

``assistive-drake run NAME``     simulate a scenario, write replay.html, metrics.json, figure
``assistive-drake render NAME``  write the diagram's Graphviz picture next to its scenario
``assistive-drake list``         the scenarios that ship with the package

Every subcommand is a module in ``assistive_drake/commands/`` with ``register(subparsers)``
(it sets ``handler=`` with ``set_defaults``; the handler takes the parsed args, returns the
exit code); a module starting with ``_`` adds none. A diagram module
(``assistive_drake/scenarios/NAME.py``) may add options to ``run NAME`` with
``add_arguments(parser)`` / ``apply_arguments(scenario, args)``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys

from .allocator import AllocatorError, reexec_with_fast_allocator
from .validation import ScenarioError

__all__ = ["main"]

#: The subcommands listed first, in this order (the others follow by name).
_FIRST = ("run", "render", "list")


def _parser() -> argparse.ArgumentParser:
    # The command modules import pydrake, and :func:`main` must re-execute itself with the
    # fast allocator preloaded before pydrake is loaded: so they are imported here, after.
    from . import commands

    parser = argparse.ArgumentParser(
        prog="assistive-drake",
        description="Build, simulate, analyse and linearise assistive robots on Drake.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    names = [m.name for m in pkgutil.iter_modules(commands.__path__)
             if not m.name.startswith("_")]
    for name in sorted(names, key=lambda n: (_FIRST.index(n) if n in _FIRST else len(_FIRST),
                                             n)):
        importlib.import_module(f"{commands.__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``assistive-drake``; returns the exit code. Run as the command (no
    ``argv``), it first re-executes itself with mimalloc preloaded where that is installed
    (:mod:`assistive_drake.allocator`)."""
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
