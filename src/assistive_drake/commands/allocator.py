"""``assistive-drake allocator``: which memory allocator a run gets, and how to preload it.

    assistive-drake allocator            # e.g. "mimalloc (/…/libmimalloc.so)"
    env $(assistive-drake allocator --preload) python script.py

See :mod:`assistive_drake.allocator`.
"""

from __future__ import annotations

from ..allocator import active_allocator, mimalloc_library, preload_line

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "allocator", help="show the memory allocator runs use (mimalloc where installed)",
        description="Print the allocator this command runs with (mimalloc, preloaded, where "
                    "the cmeel-mimalloc wheel is installed; ASSISTIVE_DRAKE_ALLOCATOR=system "
                    "turns it off), or with --preload the LD_PRELOAD=... setting that gives "
                    "a Python script the same.")
    p.add_argument("--preload", action="store_true",
                   help="print only LD_PRELOAD=... (nothing if mimalloc is not used)")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    if args.preload:
        print(preload_line())
        return 0
    active = active_allocator()
    library = mimalloc_library()
    print(f"{active}" + (f" ({library})" if active == "mimalloc" and library else "")
          + ("" if library else " (cmeel-mimalloc is not installed)"))
    return 0
