"""The memory allocator the simulations run with: mimalloc where it is installed.

Drake's SAP contact solver allocates and frees its buffers every time step; with glibc's
allocator that is about a fifth of the plant's time (``malloc``, ``free`` and
``malloc_consolidate`` in a ``perf`` profile). mimalloc (the ``cmeel-mimalloc`` wheel, a
dependency on Linux) does the same work faster. Measured 2026-12-21 on this project's 2-core
machine (``benchmarks/bench_allocator.py``, medians of 5 alternating processes, drinking's
first 5 s): the plant alone 0.79 of glibc's time, the whole drinking diagram 0.94 (over
0.5–10.5 s of the trial, 4 alternating pairs: 0.86). Results do not depend on the allocator
(tested: the same run gives the same numbers with either).

An allocator has to be in place before the process allocates, so it is loaded with
``LD_PRELOAD`` when the process starts: the ``assistive-drake`` command re-executes itself
once with it (:func:`reexec_with_fast_allocator`); processes it starts (study workers,
benchmarks) inherit it. A Python script gets it started as
``env $(assistive-drake allocator --preload) python script.py`` (:func:`preload_line`).

``ASSISTIVE_DRAKE_ALLOCATOR``: ``auto`` (default: mimalloc where installed) or ``system``
(never re-execute; glibc's allocator).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["ENV", "AllocatorError", "active_allocator", "mimalloc_library", "preload_line",
           "preload_value", "preload_without_mimalloc", "reexec_with_fast_allocator"]

#: The environment variable that chooses the allocator (``auto`` or ``system``).
ENV = "ASSISTIVE_DRAKE_ALLOCATOR"
_CHOICES = ("auto", "system")
_GUARD = "ASSISTIVE_DRAKE_REEXECUTED"


class AllocatorError(ValueError):
    """A bad ``ASSISTIVE_DRAKE_ALLOCATOR`` value."""


def _choice() -> str:
    value = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if value not in _CHOICES:
        raise AllocatorError(f"{ENV}: expected one of {', '.join(_CHOICES)}, got "
                             f"{os.environ[ENV]!r}")
    return value


def mimalloc_library() -> Path | None:
    """The installed ``libmimalloc.so`` (from the ``cmeel-mimalloc`` wheel), or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        from importlib.metadata import PackageNotFoundError, distribution
        dist = distribution("cmeel-mimalloc")
    except PackageNotFoundError:
        return None
    for file in dist.files or ():
        if file.name == "libmimalloc.so":
            path = Path(dist.locate_file(file)).resolve()
            if path.is_file():
                return path
    return None


def active_allocator() -> str:
    """``"mimalloc"`` if mimalloc is loaded into this process, else ``"system"``."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return "system"
    return "mimalloc" if "libmimalloc" in maps else "system"


def preload_without_mimalloc() -> str:
    """What ``LD_PRELOAD`` holds besides mimalloc (``""`` if nothing)."""
    return " ".join(p for p in os.environ.get("LD_PRELOAD", "").replace(":", " ").split()
                    if Path(p).name != "libmimalloc.so")


def preload_value() -> str:
    """The ``LD_PRELOAD`` value that preloads mimalloc (first, then what ``LD_PRELOAD``
    held), or ``""`` if mimalloc is not installed or ``ASSISTIVE_DRAKE_ALLOCATOR=system``."""
    library = mimalloc_library() if _choice() == "auto" else None
    if library is None:
        return ""
    return " ".join(p for p in (str(library), preload_without_mimalloc()) if p)


def preload_line() -> str:
    """``LD_PRELOAD=`` :func:`preload_value`, or ``""`` where that is empty."""
    value = preload_value()
    return f"LD_PRELOAD={value}" if value else ""


def reexec_with_fast_allocator() -> None:
    """Re-executes this process once with mimalloc preloaded, if it is installed and not
    loaded yet (and ``ASSISTIVE_DRAKE_ALLOCATOR`` is not ``system``); returns otherwise.
    Call it first thing in a command's entry point, before any work is done."""
    if _choice() != "auto" or os.environ.get(_GUARD) or active_allocator() == "mimalloc":
        return
    value = preload_value()
    if not value:
        return
    env = dict(os.environ, LD_PRELOAD=value, **{_GUARD: "1"})
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execve(sys.executable, [sys.executable, *sys.orig_argv[1:]], env)
    except OSError:  # cannot re-execute: go on with the system allocator
        return
