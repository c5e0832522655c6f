"""Wires the whole ``Diagram`` of a scenario: named systems, named ports.

Each top-level diagram has a builder registered in :data:`DIAGRAM_BUILDERS` under the name a
scenario's ``diagram:`` key gives. A builder returns a :class:`BuiltDiagram`.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from matplotlib.figure import Figure
from pydrake.systems.primitives import (Demultiplexer, LogVectorOutput, MatrixGain,
                                        Multiplexer)
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role

from .analysis import plot_hold_run
from .control import JointHoldController
from .scenario import Scenario, ScenarioError
from .station import Station, add_station, make_robot_plant, robot_state_permutation

__all__ = ["BuiltDiagram", "DIAGRAM_BUILDERS", "build_diagram", "build_drinking",
           "add_robot_ports"]


@dataclasses.dataclass
class BuiltDiagram:
    """A built diagram and what running and measuring it needs."""
    diagram: Diagram
    station: Station
    scenario: Scenario
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    notes: list[str] = dataclasses.field(default_factory=list)
    """What a user should know about this diagram (printed by the CLI)."""
    metrics: Callable[[Context, Context], dict] | None = None
    """``metrics(initial_context, final_context)`` → scenario-specific numbers."""
    figure: Callable[[Context], Figure] | None = None
    """``figure(final_context)`` → the run's figure, drawn from the diagram's loggers."""
    build_time_s: float = 0.0

    def create_context(self) -> Context:
        """A default context with the scenario's run-time parameters applied."""
        context = self.diagram.CreateDefaultContext()
        plant = self.station.plant
        self.station.set_default_parameters(plant.GetMyMutableContextFromRoot(context))
        return context


def add_robot_ports(builder: DiagramBuilder, station: Station):
    """Adds the glue between a robot controller and the plant's per-instance ports.

    Returns ``(state_output, actuation_input)``: the robot state ``[q_arm, q_hand, v_arm,
    v_hand]`` (system ``robot_state``) and the robot actuation ``[u_arm, u_hand]`` (system
    ``robot_actuation``), in the order of :func:`~assistive_drake.station.make_robot_plant`.
    """
    plant = station.plant
    instances = [i for i in (station.arm, station.hand) if i is not None]
    state_sizes = [plant.num_multibody_states(i) for i in instances]
    mux = builder.AddNamedSystem("robot_state_mux", Multiplexer(state_sizes))
    for k, instance in enumerate(instances):
        builder.Connect(plant.get_state_output_port(instance), mux.get_input_port(k))
    reorder = builder.AddNamedSystem("robot_state", MatrixGain(robot_state_permutation(station)))
    builder.Connect(mux.get_output_port(0), reorder.get_input_port())
    demux = builder.AddNamedSystem(
        "robot_actuation", Demultiplexer([plant.num_actuated_dofs(i) for i in instances]))
    for k, instance in enumerate(instances):
        builder.Connect(demux.get_output_port(k), plant.get_actuation_input_port(instance))
    return reorder.get_output_port(), demux.get_input_port(0)


def add_meshcat(builder: DiagramBuilder, station: Station, meshcat: Meshcat | None,
                publish_period: float) -> MeshcatVisualizer | None:
    """Adds illustration geometry to ``meshcat`` (if any), named ``meshcat_visualizer``."""
    if meshcat is None:
        return None
    params = MeshcatVisualizerParams(publish_period=publish_period, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, station.scene_graph, meshcat, params)
    visualizer.set_name("meshcat_visualizer")
    return visualizer


def _hold_controller(station: Station, scenario: Scenario) -> JointHoldController:
    """Gravity compensation + damping for the arm, a weak PD for the hand's open posture."""
    robot = make_robot_plant(station)
    p = scenario.systems.hold
    n_arm = station.plant.num_positions(station.arm)
    n = robot.num_positions()
    if len(p.arm_damping) != n_arm:
        raise ScenarioError(f"{scenario.source}: systems.hold.arm_damping: expected {n_arm} "
                            f"numbers (one per arm joint), got {len(p.arm_damping)}")
    kp = np.r_[np.zeros(n_arm), np.full(n - n_arm, p.hand_stiffness)]
    kd = np.r_[p.arm_damping, np.full(n - n_arm, p.hand_damping)]
    context = station.plant.CreateDefaultContext()
    q0 = np.concatenate([station.plant.GetPositions(context, i)
                         for i in (station.arm, station.hand) if i is not None])
    _check_explicit_gains(robot, q0, kp, kd, scenario)
    return JointHoldController(robot, kp, kd, q0)


def _check_explicit_gains(robot, q0, kp, kd, scenario: Scenario) -> None:
    """Refuses gains that an explicit 1 kHz loop would make unstable at the held pose.

    The controller's output is sampled once per plant step dt, so per joint the damping acts
    explicitly: kd·dt/M_ii must stay well below 2 (we ask < 0.5), and kp·dt²/M_ii < 0.5.
    """
    dt = scenario.plant_config.time_step
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q0)
    m = np.diag(robot.CalcMassMatrix(context))
    names = robot.GetPositionNames(add_model_instance_prefix=False)
    for i in range(len(m)):
        if kd[i] * dt / m[i] >= 0.5 or kp[i] * dt**2 / m[i] >= 0.5:
            raise ScenarioError(
                f"{scenario.source}: systems.hold: gains kp={kp[i]:g}, kd={kd[i]:g} of joint "
                f"{names[i]} are too stiff for its inertia {m[i]:.3g} kg·m² at a {dt:g} s step "
                f"(need kd·dt/M < 0.5 and kp·dt²/M < 0.5)")


def _drinking_metrics(built: "BuiltDiagram"):
    station = built.station
    plant = station.plant
    tcp = plant.GetFrameByName("tcp", station.hand) if station.hand is not None else \
        plant.GetFrameByName("flange", station.arm)

    def metrics(initial: Context, final: Context) -> dict:
        c0 = plant.GetMyContextFromRoot(initial)
        c1 = plant.GetMyContextFromRoot(final)
        q_drift = plant.GetPositions(c1, station.arm) - plant.GetPositions(c0, station.arm)
        p0 = tcp.CalcPoseInWorld(c0).translation()
        p1 = tcp.CalcPoseInWorld(c1).translation()
        out = {"arm_joint_drift_max_rad": float(np.max(np.abs(q_drift))),
               "tcp_drift_m": float(np.linalg.norm(p1 - p0))}
        if station.bottle is not None:
            (b,) = plant.GetBodyIndices(station.bottle)
            body = plant.get_body(b)
            d = (body.EvalPoseInWorld(c1).translation()
                 - body.EvalPoseInWorld(c0).translation())
            out["bottle_displacement_m"] = float(np.linalg.norm(d))
            out["bottle_mass_kg"] = float(body.get_mass(c1))
        return out

    return metrics


def _hold_figure(built: "BuiltDiagram", state_log):
    station = built.station
    plant = station.plant
    tcp = (plant.GetFrameByName("tcp", station.hand) if station.hand is not None
           else plant.GetFrameByName("flange", station.arm))

    def figure(context: Context) -> Figure:
        log = state_log.FindLog(context)
        t, x = log.sample_times(), log.data()
        scratch = plant.CreateDefaultContext()
        q_arm, tcp_xyz, bottle_xyz = [], [], []
        body = (plant.get_body(plant.GetBodyIndices(station.bottle)[0])
                if station.bottle is not None else None)
        for k in range(x.shape[1]):
            plant.SetPositionsAndVelocities(scratch, x[:, k])
            q_arm.append(plant.GetPositions(scratch, station.arm))
            tcp_xyz.append(tcp.CalcPoseInWorld(scratch).translation())
            if body is not None:
                bottle_xyz.append(body.EvalPoseInWorld(scratch).translation())
        return plot_hold_run(t, np.array(q_arm).T, np.array(tcp_xyz).T,
                             np.array(bottle_xyz).T if body is not None else None,
                             title=f"{built.scenario.name}: arm held by gravity compensation "
                                   f"+ joint damping, hand open, bottle resting")

    return figure


def build_drinking(scenario: Scenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """The drinking scene: arm and hand on the table edge, bottle on the table, user across.

    Until the assistive planner lands, the arm is held by gravity compensation plus joint
    damping and the hand is held open (:class:`~assistive_drake.control.JointHoldController`).
    """
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    state, actuation = add_robot_ports(builder, station)
    hold = builder.AddNamedSystem("hold_controller", _hold_controller(station, scenario))
    builder.Connect(state, hold.get_input_port_estimated_state())
    builder.Connect(hold.get_output_port_actuation(), actuation)
    plant = station.plant
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=0.02)
    state_log.set_name("plant_state_log")
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "drinking")
    built = BuiltDiagram(
        diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
        visualizer=visualizer,
        notes=["the assistive planner has not landed yet: the drinking diagram holds the arm "
               "with gravity compensation plus joint damping and keeps the hand open"])
    built.metrics = _drinking_metrics(built)
    built.figure = _hold_figure(built, state_log)
    return built


DIAGRAM_BUILDERS: dict[str, Callable[[Scenario, Meshcat | None], BuiltDiagram]] = {
    "drinking": build_drinking,
}


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Builds the diagram a scenario names in its ``diagram:`` key."""
    builder = DIAGRAM_BUILDERS.get(scenario.diagram)
    if builder is None:
        raise ScenarioError(f"{scenario.source or scenario.name}: diagram: expected one of "
                            f"{', '.join(sorted(DIAGRAM_BUILDERS))}, got {scenario.diagram!r}")
    start = time.perf_counter()
    built = builder(scenario, meshcat)
    built.build_time_s = time.perf_counter() - start
    return built
