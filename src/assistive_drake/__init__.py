"""assistive_drake: semi-autonomous assistive robots on Drake.

Build a scenario's diagram, simulate it, write its replay::

    from assistive_drake import load_scenario, build_diagram, simulate
    built = build_diagram(load_scenario("drinking"))
    result = simulate(built, duration=2.0)
"""

from .build import BuiltDiagram, build_diagram
from .robot_plant import make_robot_plant
from .scenario import Scenario, ScenarioError
from .scenario_files import available_scenarios, load_scenario
from .simulate import RunResult, simulate, write_html, write_metrics
from .station import Station, add_station

__all__ = [
    "BuiltDiagram", "RunResult", "Scenario", "ScenarioError", "Station", "add_station",
    "available_scenarios", "build_diagram", "load_scenario", "make_robot_plant", "simulate",
    "write_html", "write_metrics",
]
__version__ = "0.1.0"
