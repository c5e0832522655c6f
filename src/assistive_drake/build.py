"""Builds the diagram a scenario names: :func:`build_diagram` dispatches on ``diagram:`` to
``build`` of ``assistive_drake/scenarios/<diagram>.py``, which composes the station
(:mod:`assistive_drake.station`) and parts (:mod:`assistive_drake.parts`)."""

import time

from pydrake.geometry import Meshcat

from .parts import BuiltDiagram
from .scenario import Scenario, ScenarioError

__all__ = ["BuiltDiagram", "build_diagram"]


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Builds the diagram a scenario names in its ``diagram:`` key."""
    from .scenarios import diagram_module
    where = scenario.source or scenario.name
    module = diagram_module(scenario.diagram, where)
    if not isinstance(scenario, module.SCHEMA):
        raise ScenarioError(f"{where}: diagram: diagram {scenario.diagram!r} needs a "
                            f"{module.SCHEMA.__name__}, got a {type(scenario).__name__}")
    start = time.perf_counter()
    built = module.build(scenario, meshcat)
    if scenario.faults:
        from .safety import check_applied
        check_applied(scenario.faults, built.diagram, built.station.diagram, where)
    built.build_time_s = time.perf_counter() - start
    return built
