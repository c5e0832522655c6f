"""Builds the diagram a scenario names: :func:`build_diagram` dispatches on ``diagram:`` to
the ``build`` of its module (:data:`assistive_drake.scenario_files.DIAGRAMS`), which composes
the station (:mod:`assistive_drake.station`) and parts (:mod:`assistive_drake.parts`)."""

import time

from pydrake.geometry import Meshcat

from .parts import BuiltDiagram
from .safety import check_applied
from .scenario import Scenario, ScenarioError
from .scenario_files import diagram_module

__all__ = ["BuiltDiagram", "build_diagram"]


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Builds the diagram a scenario names in its ``diagram:`` key."""
    where = scenario.source or scenario.name
    module = diagram_module(scenario.diagram, where)
    if not isinstance(scenario, module.SCHEMA):
        raise ScenarioError(f"{where}: diagram: diagram {scenario.diagram!r} needs a "
                            f"{module.SCHEMA.__name__}, got a {type(scenario).__name__}")
    start = time.perf_counter()
    built = module.build(scenario, meshcat)
    if scenario.faults:
        check_applied(scenario.faults, built.diagram, built.station.diagram, where)
    built.build_time_s = time.perf_counter() - start
    return built
