"""Logs of a top-level diagram: :func:`add_logs` and what it returns (:class:`Logs`)."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

__all__ = ["LogTrace", "Logs", "add_logs"]


@dataclasses.dataclass
class LogTrace:
    """What a set of logs recorded in one simulation (one context)."""
    times: np.ndarray
    data: dict[str, np.ndarray]
    """name → (size, samples), trimmed to the samples every log has."""

    def trace(self, name: str) -> np.ndarray:
        """The (size, samples) array logged for ``name``."""
        if name not in self.data:
            raise KeyError(f"no log named {name!r} (logged: {', '.join(self.data)})")
        return self.data[name]

    def at(self, t: float) -> dict[str, np.ndarray]:
        """Every log's sample at the last sample time ≤ t."""
        k = max(0, int(np.searchsorted(self.times, t + 1e-12, side="right")) - 1)
        return {name: d[:, k] for name, d in self.data.items()}

    def index(self, t: float) -> int:
        return max(0, int(np.searchsorted(self.times, t + 1e-12, side="right")) - 1)


@dataclasses.dataclass
class Logs:
    """Vector logs of named ports, all at one period (systems named ``<name>_log``)."""
    sinks: dict[str, VectorLogSink]
    period: float

    def read(self, context: Context) -> LogTrace:
        """The logged samples in ``context`` (a root context of the built diagram)."""
        logs = {name: sink.FindLog(context) for name, sink in self.sinks.items()}
        if not logs:
            return LogTrace(np.zeros(0), {})
        n = min(log.num_samples() for log in logs.values())
        first = next(iter(logs.values()))
        return LogTrace(first.sample_times()[:n].copy(),
                        {name: log.data()[:, :n].copy() for name, log in logs.items()})


def add_logs(builder: DiagramBuilder, ports: dict[str, OutputPort], period: float) -> Logs:
    """Logs each port every ``period`` seconds into a ``VectorLogSink`` named ``<name>_log``."""
    if not period > 0:
        raise ValueError(f"add_logs: period must be > 0 s, got {period}")
    sinks = {}
    for name, port in ports.items():
        sink = LogVectorOutput(port, builder, publish_period=period)
        sink.set_name(f"{name}_log")
        sinks[name] = sink
    return Logs(sinks, period)
