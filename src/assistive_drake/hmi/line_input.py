"""Text lines as an HMI input (``assistive-drake hmi-send --stdin``): one packet per line
``vx vy vz [trigger]`` (m/s; trigger 0/1), for scripts and tests."""

from __future__ import annotations

import math

__all__ = ["parse_line"]


def parse_line(line: str):
    """``vx vy vz [trigger]`` → (velocity, trigger); None for a blank or # comment line."""
    text = line.split("#", 1)[0].strip()
    if not text:
        return None
    parts = text.replace(",", " ").split()
    if len(parts) not in (3, 4):
        raise ValueError("expected 'vx vy vz [trigger]'")
    try:
        v = [float(x) for x in parts[:3]]
        trigger = bool(int(parts[3])) if len(parts) == 4 else False
    except ValueError:
        raise ValueError("expected numbers 'vx vy vz [trigger]'") from None
    if not all(math.isfinite(x) for x in v):
        raise ValueError("velocities must be finite")
    return v, trigger
