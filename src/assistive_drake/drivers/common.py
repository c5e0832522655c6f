"""What every driver shares: the ports it exports and one-kind-per-role validation."""

import dataclasses

from pydrake.systems.framework import InputPort, OutputPort, System

from ..validation import ScenarioError

__all__ = ["DriverPorts", "one_kind"]


@dataclasses.dataclass
class DriverPorts:
    """The ports a driver exports from the station (without the ``<role>.`` prefix) and
    its systems by name (for logs and tests)."""
    inputs: dict[str, InputPort] = dataclasses.field(default_factory=dict)
    outputs: dict[str, OutputPort] = dataclasses.field(default_factory=dict)
    systems: dict[str, System] = dataclasses.field(default_factory=dict)


def one_kind(config, kinds: tuple[str, ...], where: str, key: str) -> str:
    """The one driver kind set in ``config`` (e.g. ``kernel`` or ``hold``); else an error."""
    chosen = [k for k in kinds if getattr(config, k) is not None]
    if len(chosen) != 1:
        raise ScenarioError(f"{where}: {key}: expected exactly one of {', '.join(kinds)}, "
                            f"got {', '.join(chosen) if chosen else 'none'}")
    return chosen[0]
