"""``assistive-drake linearize``: poles of a scenario's closed loop, or of one of its systems,
at a point of its simulated run (:mod:`assistive_drake.experiments.linearization`; how:
:mod:`assistive_drake.analysis.linearization`).

    assistive-drake linearize NAME [--system SYSTEM] [--at SECONDS] [--out FILE]
                               [--method auto|autodiff|fd]
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..analysis.linearization import LinearizeError
from ..experiments.linearization import FIGURE_SUFFIXES, linearize_scenario
from ..validation import number_argument

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "linearize", help="poles of a scenario's closed loop or of one of its systems",
        description="Simulate scenario NAME to --at seconds, linearise its closed loop (or "
                    "the subsystem --system, its inputs fixed at their values there), print "
                    "the poles with natural frequencies and damping ratios, and write a "
                    "pole map.")
    p.add_argument("name", metavar="NAME", help="scenario name (e.g. reach) or file path")
    p.add_argument("--system", default=None, metavar="SYSTEM",
                   help="linearise this subsystem (a name, or a path such as station/plant) "
                        "instead of the closed loop")
    p.add_argument("--at", type=number_argument(float, low=0.0), default=0.0,
                   metavar="SECONDS",
                   help="simulated time to linearise at (default 0: the initial state, "
                        "after the updates due at t = 0)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="pole map figure (.png, .svg or .pdf; default out/NAME/poles.png, "
                        "out/NAME/poles_SYSTEM.png with --system)")
    p.add_argument("--method", choices=("auto", "autodiff", "fd"), default="auto",
                   help="auto: AutoDiffXd, or finite differences for a closed loop with "
                        "systems that do not support AutoDiffXd (default); autodiff; fd")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    if args.out is not None and args.out.suffix.lower() not in FIGURE_SUFFIXES:
        return _fail(f"--out {args.out}: expected a {', '.join(FIGURE_SUFFIXES)} file")
    try:
        _, path = linearize_scenario(args.name, system=args.system, at=args.at,
                                     method=args.method, out=args.out,
                                     echo=lambda line: print(line, flush=True))
    except LinearizeError as e:
        return _fail(str(e))
    print(f"wrote {path}")
    return 0


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2
