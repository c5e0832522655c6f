"""The reach diagram: the arm follows a scripted TCP velocity through the control kernel.

Toward a target (free motion), then into and along a virtual wall, then down onto the table
at 5 cm/s until the momentum observer detects the contact and the reflex stops the arm.
"""

import dataclasses
import typing

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..analysis.contact_force_meter import ContactForceMeter
from ..analysis.kernel_plots import plot_reach
from ..build import (BuiltDiagram, ControlKernelParams, add_control_kernel, add_hand_hold,
                     add_meshcat)
from ..control import VelocityProfileSource
from ..control.virtual_environment import walls_from_params
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_number

__all__ = ["ReachScenario", "ReachSegment", "SCHEMA", "build"]


@dataclasses.dataclass
class ReachSegment:
    name: str = ""
    duration: float = 1.0
    """Seconds this velocity is commanded."""
    velocity: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 3)
    """Commanded TCP linear velocity in world, m/s."""
    angular_velocity: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 3)
    """Commanded TCP angular velocity in world, rad/s."""


@dataclasses.dataclass
class ReachScenario(Scenario):
    kernel: ControlKernelParams = dataclasses.field(default_factory=ControlKernelParams)
    profile: typing.List[ReachSegment] = dataclasses.field(default_factory=list)
    """The scripted command, segment after segment; zero after the last."""
    log_period: float = 0.005


SCHEMA = ReachScenario


def check(scenario: ReachScenario, where: str) -> None:
    scenario.kernel.check(where, "kernel")
    if not scenario.profile:
        raise ScenarioError(f"{where}: profile: expected at least one segment")
    for i, segment in enumerate(scenario.profile):
        check_number(where, f"profile[{i}].duration", segment.duration, low=0.0, low_open=True)
        for key in ("velocity", "angular_velocity"):
            value = getattr(segment, key)
            if len(value) != 3:
                raise ScenarioError(f"{where}: profile[{i}].{key}: expected 3 numbers, "
                                    f"got {len(value)}")
            for k, x in enumerate(value):
                check_number(where, f"profile[{i}].{key}[{k}]", x)
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)


def profile_source(segments: list[ReachSegment]) -> VelocityProfileSource:
    times = np.cumsum([0.0] + [s.duration for s in segments[:-1]])
    velocities = [list(s.angular_velocity) + list(s.velocity) for s in segments]
    return VelocityProfileSource(times, velocities, hold=segments[-1].duration)


def segment_times(segments) -> list[tuple[str, float, float]]:
    """(name, start, end) of each segment."""
    ends = np.cumsum([s.duration for s in segments])
    return [(s.name, float(e - s.duration), float(e)) for s, e in zip(segments, ends)]


def _metrics(built: BuiltDiagram, logs: dict, kernel_params: ControlKernelParams):
    walls = walls_from_params(kernel_params.walls)
    segments = segment_times(built.scenario.profile)

    def metrics(initial: Context, final: Context) -> dict:
        t, pose, desired, level, force = _read(logs, final)
        p, p_d = pose[4:], desired[4:]
        error = np.linalg.norm(p_d - p, axis=0)
        free = np.zeros_like(t, dtype=bool)
        for name, start, end in segments:
            if name == "toward_target":
                free |= (t >= start + 0.2) & (t < end)  # after the start-up transient
        penetration = {w.name: float(max(0.0, -min(
            float(w.signed_distance_and_normal(p[:, k])[0]) for k in range(len(t)))))
            for w in walls}
        detected = np.flatnonzero(level >= 1)
        out = {
            "tracking_rmse_m": float(np.sqrt(np.mean(error[free] ** 2))) if free.any()
            else float("nan"),
            "max_wall_penetration_m": max(penetration.values()),
            "wall_penetration_m": penetration,
            "contact_detected": bool(detected.size),
            "contact_detected_s": float(t[detected[0]]) if detected.size else None,
            "peak_contact_force_N": float(
                built.meter.get_output_port_peak_force().Eval(
                    built.meter.GetMyContextFromRoot(final))[0]),
        }
        if detected.size:
            after = t >= t[detected[0]] + 0.5
            if after.any():
                drift = np.linalg.norm(p[:, after] - p[:, after][:, :1], axis=0)
                out["tcp_motion_after_stop_m"] = float(drift.max())
        return out

    return metrics


def _read(logs: dict, context: Context):
    pose_log = logs["pose"].FindLog(context)
    t = pose_log.sample_times()
    desired = logs["desired"].FindLog(context).data()
    level = logs["collision"].FindLog(context).data()[0]
    force = logs["force"].FindLog(context).data()[0]
    n = min(len(t), desired.shape[1], len(level), len(force))
    return t[:n], pose_log.data()[:, :n], desired[:, :n], level[:n], force[:n]


def _figure(built: BuiltDiagram, logs: dict):
    def figure(context: Context) -> Figure:
        t, pose, desired, level, force = _read(logs, context)
        return plot_reach(t, pose[4:], desired[4:], level, force,
                          segment_times(built.scenario.profile), built.scenario.kernel.walls)
    return figure


def build(scenario: ReachScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Plant + control kernel (1 kHz) + hand hold + scripted velocity + logs."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    kernel = add_control_kernel(builder, station, scenario.kernel)
    add_hand_hold(builder, station)
    source = builder.AddNamedSystem("velocity_profile", profile_source(scenario.profile))
    builder.Connect(source.get_output_port_V_WT_commanded(), kernel.V_WT_commanded)
    plant = station.plant
    meter = builder.AddNamedSystem("robot_table_force", ContactForceMeter(
        plant, station.scene_graph, [station.arm, station.hand],
        [plant.GetModelInstanceByName("table")]))
    builder.Connect(plant.get_contact_results_output_port(), meter.get_input_port_contact_results())
    period = scenario.log_period
    logs = {
        "pose": LogVectorOutput(kernel.tcp.get_output_port_X_WT(), builder, period),
        "desired": LogVectorOutput(kernel.integrator.get_output_port_X_WT_desired(), builder,
                                   period),
        "collision": LogVectorOutput(kernel.detector.get_output_port_collision(), builder,
                                     period),
        "force": LogVectorOutput(meter.get_output_port_force(), builder, period),
    }
    for name, log in logs.items():
        log.set_name(f"{name}_log")
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "reach")
    built = BuiltDiagram(diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
                         visualizer=visualizer)
    built.kernel, built.meter = kernel, meter
    built.metrics = _metrics(built, logs, scenario.kernel)
    built.figure = _figure(built, logs)
    return built
