"""Meshcat's server for watching a run live (``assistive-drake run NAME --live``), with the
mistakes a user makes starting it -- a port in use or out of range -- as one-line errors."""

from __future__ import annotations

from pydrake.geometry import Meshcat, MeshcatParams

from .validation import ScenarioError

__all__ = ["live_meshcat"]


def live_meshcat(port: int | None = None) -> Meshcat:
    """Meshcat's server on ``port`` (None: the first free from 7000); a port in use (or out
    of range) is a one-line :class:`ScenarioError`."""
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
