"""The built top-level diagram (:class:`BuiltDiagram`), :func:`finish` that makes it, and
:func:`add_meshcat`."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus

from ..scenario import Scenario
from ..station import Station
from .logs import Logs

__all__ = ["BuiltDiagram", "add_meshcat", "finish"]


def add_meshcat(builder: DiagramBuilder, station: Station, meshcat: Meshcat | None,
                publish_period: float) -> MeshcatVisualizer | None:
    """Adds the station's illustration geometry to ``meshcat`` (if any), named
    ``meshcat_visualizer``."""
    if meshcat is None:
        return None
    params = MeshcatVisualizerParams(publish_period=publish_period, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, station.output("query_object"),
                                                meshcat, params)
    visualizer.set_name("meshcat_visualizer")
    return visualizer


@dataclasses.dataclass
class BuiltDiagram:
    """A built diagram and what running and measuring it needs."""
    diagram: Diagram
    station: Station
    scenario: Scenario
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    logs: Logs | None = None
    parts: dict[str, Any] = dataclasses.field(default_factory=dict)
    """The parts outside the station by name (each a typed dataclass or a system)."""
    start_positions: np.ndarray | None = None
    """The arm's start posture, when the diagram chose one (e.g. by inverse kinematics)."""
    notes: list[str] = dataclasses.field(default_factory=list)
    """What a user should know about this diagram (printed by the CLI)."""
    metrics: Callable[[Context, Context], dict] | None = None
    """``metrics(initial_context, final_context)`` → scenario-specific numbers."""
    figure: Callable[[Context], Figure] | None = None
    """``figure(final_context)`` → the run's figure, drawn from the diagram's logs."""
    figure_name: str = "figure"
    """The figure's file name, without ``.png`` (the drinking task's: ``timeline``)."""
    done: Callable[[Context], bool] | None = None
    """``done(context)`` → True once the task is over: the run may stop before its duration."""
    status: Callable[[Context], str] | None = None
    """``status(context)`` → a few words for the progress bar (e.g. the running skill)."""
    summary: Callable[[dict], list[str]] | None = None
    """``summary(metrics)`` → the lines the CLI prints at the end of a run."""
    build_time_s: float = 0.0

    def create_context(self) -> Context:
        """A default context with the scenario's run-time parameters applied."""
        context = self.diagram.CreateDefaultContext()
        self.station.set_default_parameters(self.station.plant.GetMyMutableContextFromRoot(context))
        return context

    def make_simulator(self, context: Context, monitors=()) -> Simulator:
        """A ``Simulator`` of the diagram on ``context`` that calls the station's step hooks
        (the arm's brakes) and then each of ``monitors`` (``f(root_context)``) after every
        step. Without any, no monitor (no per-step Python call). Not initialised."""
        simulator = Simulator(self.diagram, context)
        hooks = list(self.station.step_hooks) + list(monitors)
        if hooks:
            def monitor(root_context):
                for hook in hooks:
                    hook(root_context)
                return EventStatus.Succeeded()
            simulator.set_monitor(monitor)
        return simulator

    def driver(self, name: str):
        """A system inside the station by name (``grasp_check``, ``collision_detector``)."""
        return self.station.system(name)

    def part(self, name: str):
        if name not in self.parts:
            raise KeyError(f"no part named {name!r} (parts: {', '.join(self.parts)})")
        return self.parts[name]


def finish(builder: DiagramBuilder, station: Station, *, meshcat: Meshcat | None = None,
           logs: Logs | None = None, parts: dict[str, Any] | None = None,
           notes: list[str] | None = None,
           start_positions: np.ndarray | None = None) -> BuiltDiagram:
    """Adds Meshcat (if given), builds the diagram (named after the scenario) and returns the
    :class:`BuiltDiagram`; set its ``metrics`` and ``figure`` afterwards."""
    scenario = station.scenario
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or scenario.diagram)
    return BuiltDiagram(diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
                        visualizer=visualizer, logs=logs, parts=dict(parts or {}),
                        notes=list(notes or []), start_positions=start_positions)
