"""One module per top-level diagram: its scenario schema and its builder.

A scenario file's ``diagram: NAME`` key selects ``assistive_drake/scenarios/NAME.py``, which
must define

* ``SCHEMA``: a dataclass derived from :class:`~assistive_drake.scenario.Scenario` (the typed
  shape of the file; ``yaml_load_typed`` fills it),
* ``build(scenario, meshcat) -> BuiltDiagram``: wires the diagram (named systems),

and may define

* ``check(scenario, where)``: value checks raising a one-line ``ScenarioError``,
* ``add_arguments(parser)`` / ``apply_arguments(scenario, args)``: extra options of
  ``assistive-drake run NAME`` (e.g. ``--offset-y``).

Adding a diagram means adding a module here; nothing else needs editing.
"""

import importlib
import pkgutil
from types import ModuleType

from ..validation import ScenarioError

__all__ = ["available_diagrams", "diagram_module"]


def available_diagrams() -> list[str]:
    """Names of the diagram modules in this package."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def diagram_module(name: str, where: str = "") -> ModuleType:
    """The module of diagram ``name``; a one-line ScenarioError if there is none."""
    known = available_diagrams()
    if name not in known:
        prefix = f"{where}: " if where else ""
        raise ScenarioError(f"{prefix}diagram: expected one of {', '.join(known)}, "
                            f"got {name!r}")
    return importlib.import_module(f"{__name__}.{name}")
