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

from ..analysis.contact_force_meter import ContactForceMeter
from ..analysis.fault_metrics import fault_metrics, wall_penetration
from ..analysis.kernel_plots import plot_reach
from ..control import VelocityProfileSource
from ..control.virtual_environment import walls_from_params
from ..grasp_placement import arm_posture_hook
from ..head_script import HeadScript, add_head_script
from ..hmi_config import HmiConfig
from ..parts import BuiltDiagram, add_hmi, add_logs, finish
from ..perception.frame_position import FramePosition
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_number, check_numbers

__all__ = ["ReachScenario", "ReachSegment", "SCHEMA", "build"]


@dataclasses.dataclass(frozen=True)
class ReachSegment:
    name: str = ""
    duration: float = 1.0
    """Seconds this velocity is commanded."""
    velocity: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 3)
    """Commanded TCP linear velocity in world, m/s."""
    angular_velocity: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 3)
    """Commanded TCP angular velocity in world, rad/s."""


@dataclasses.dataclass(frozen=True)
class ReachScenario(Scenario):
    profile: typing.List[ReachSegment] = dataclasses.field(default_factory=list)
    """The scripted command, segment after segment; zero after the last."""
    log_period: float = 0.005
    contact_with: typing.List[str] = dataclasses.field(default_factory=lambda: ["table"])
    """The model instances whose contact force (and pressure proxy) on the robot the meter
    measures (``seated_user``: the face-contact case)."""
    start_positions: typing.List[float] = dataclasses.field(default_factory=list)
    """The arm's joint positions at the start (rad); empty: the model's defaults."""
    hmi: typing.Optional[HmiConfig] = None
    """An HMI (``{udp: {port: P}}``: a decoder process, ``assistive-drake hmi-send``;
    ``scripted``, ``switch``, ...) commands the TCP's linear velocity instead of ``profile``
    (its 2 or 3 components; a 2-D HMI moves the hand parallel to the table)."""
    head: HeadScript = dataclasses.field(default_factory=HeadScript)
    """The articulated user's head (a scene with ``seated_user_articulated.sdf``): its
    scripted motion (empty: held at rest). A static user has no head to script."""


SCHEMA = ReachScenario


def check(scenario: ReachScenario, where: str) -> None:
    arm = scenario.drivers.arm
    if arm is None or arm.kernel is None:
        raise ScenarioError(f"{where}: drivers.arm.kernel: the reach diagram drives the arm "
                            f"with the control kernel")
    if scenario.hmi is not None:
        scenario.hmi.check(where)
        if scenario.hmi.kind(where) in ("participant", "ideal"):
            raise ScenarioError(f"{where}: hmi: the reach diagram has no task for a "
                                f"participant; use udp, scripted, switch or voice")
    elif not scenario.profile:
        raise ScenarioError(f"{where}: profile: expected at least one segment")
    for i, segment in enumerate(scenario.profile):
        check_number(where, f"profile[{i}].duration", segment.duration, low=0.0, low_open=True)
        for key in ("velocity", "angular_velocity"):
            value = getattr(segment, key)
            check_numbers(where, f"profile[{i}].{key}", value, 3)
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)
    scenario.head.check(where, "head", required=False)
    for i, x in enumerate(scenario.start_positions):
        check_number(where, f"start_positions[{i}]", x)
    if not scenario.contact_with:
        raise ScenarioError(f"{where}: contact_with: expected at least one model instance")


def profile_source(segments: list[ReachSegment]) -> VelocityProfileSource:
    times = np.cumsum([0.0] + [s.duration for s in segments[:-1]])
    velocities = [list(s.angular_velocity) + list(s.velocity) for s in segments]
    return VelocityProfileSource(times, velocities, hold=segments[-1].duration)


def _add_hmi_command(builder, scenario, station):
    """The scenario's HMI into ``arm.V_WT_commanded``: its velocity as the linear part."""
    from pydrake.systems.primitives import MatrixGain
    where = scenario.source or scenario.name
    hmi = add_hmi(builder, scenario.hmi, where=where)
    if hmi.inputs:
        raise ScenarioError(f"{where}: hmi: a {hmi.kind} HMI needs inputs the reach diagram "
                            f"does not give ({', '.join(hmi.inputs)}); use udp or scripted")
    embed = np.zeros((6, hmi.dims))
    embed[3:3 + hmi.dims, :] = np.eye(hmi.dims)
    gain = builder.AddNamedSystem("hmi_to_V_WT", MatrixGain(embed))
    builder.Connect(hmi.velocity, gain.get_input_port())
    builder.Connect(gain.get_output_port(), station.input("arm.V_WT_commanded"))
    return hmi


def segment_times(segments) -> list[tuple[str, float, float]]:
    """(name, start, end) of each segment."""
    ends = np.cumsum([s.duration for s in segments])
    return [(s.name, float(e - s.duration), float(e)) for s, e in zip(segments, ends)]


def _metrics(built: BuiltDiagram, meter: ContactForceMeter):
    walls = walls_from_params(built.scenario.drivers.arm.kernel.walls)
    segments = [] if built.scenario.hmi else segment_times(built.scenario.profile)

    def metrics(initial: Context, final: Context) -> dict:
        log = built.logs.read(final)
        t, level = log.times, log.trace("collision")[0]
        p, p_d = log.trace("pose")[4:], log.trace("desired")[4:]
        error = np.linalg.norm(p_d - p, axis=0)
        free = np.zeros_like(t, dtype=bool)
        for name, start, end in segments:
            if name == "toward_target":
                free |= (t >= start + 0.2) & (t < end)  # after the start-up transient
        # From the plant's TCP: the kernel's own (p) comes from the encoders, which a fault
        # may corrupt.
        penetration = wall_penetration(walls, log.trace("tcp_true")[4:])
        detected = np.flatnonzero(level >= 1)
        out = {
            "tracking_rmse_m": float(np.sqrt(np.mean(error[free] ** 2))) if free.any()
            else float("nan"),
            "max_wall_penetration_m": max(penetration.values()),
            "wall_penetration_m": penetration,
            "contact_detected": bool(detected.size),
            "contact_detected_s": float(t[detected[0]]) if detected.size else None,
            "peak_contact_force_N": float(meter.get_output_port_peak_force().Eval(
                meter.GetMyContextFromRoot(final))[0]),
            "peak_contact_pressure_N_per_cm2": float(
                meter.get_output_port_peak_pressure().Eval(
                    meter.GetMyContextFromRoot(final))[0]),
        }
        out.update(fault_metrics(built.station, final))
        if detected.size:
            after = t >= t[detected[0]] + 0.5
            if after.any():
                drift = np.linalg.norm(p[:, after] - p[:, after][:, :1], axis=0)
                out["tcp_motion_after_stop_m"] = float(drift.max())
        return out

    return metrics


def _figure(built: BuiltDiagram):
    def figure(context: Context) -> Figure:
        log = built.logs.read(context)
        return plot_reach(log.times, log.trace("pose")[4:], log.trace("desired")[4:],
                          log.trace("collision")[0], log.trace("force")[0],
                          [] if built.scenario.hmi else
                          segment_times(built.scenario.profile),
                          built.scenario.drivers.arm.kernel.walls)
    return figure


def build(scenario: ReachScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Station (arm: kernel, hand: hold) + scripted velocity + contact-force meter (robot
    against ``contact_with``) + logs."""
    builder = DiagramBuilder()
    hooks = {}
    if scenario.start_positions:
        hooks["pre_finalize"] = arm_posture_hook(scenario.drivers.arm.model_instance,
                                                 scenario.start_positions)
    station = add_station(builder, scenario, **hooks)
    where = scenario.source or scenario.name
    if scenario.start_positions and len(scenario.start_positions) != \
            station.plant.num_positions(station.arm):
        raise ScenarioError(f"{where}: start_positions: expected "
                            f"{station.plant.num_positions(station.arm)} numbers (the arm's "
                            f"joints), got {len(scenario.start_positions)}")
    parts = {}
    user = scenario.head.model_instance
    if station.plant.HasModelInstanceNamed(user) and station.plant.num_actuated_dofs(
            station.plant.GetModelInstanceByName(user)) > 0:
        parts["head_motion"] = add_head_script(builder, station, scenario.head, "head")
    elif scenario.head.head_motion:
        raise ScenarioError(f"{where}: head.head_motion: the scene has no articulated user "
                            f"{user!r} (seated_user_articulated.sdf) to move")
    if scenario.hmi is not None:
        source = _add_hmi_command(builder, scenario, station)
        parts["hmi"] = source
    else:
        source = builder.AddNamedSystem("velocity_profile", profile_source(scenario.profile))
        builder.Connect(source.get_output_port_V_WT_commanded(),
                        station.input("arm.V_WT_commanded"))
    plant = station.plant
    others = []
    for i, name in enumerate(scenario.contact_with):
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"{where}: contact_with[{i}]: no model instance {name!r}")
        others.append(plant.GetModelInstanceByName(name))
    meter = builder.AddNamedSystem("contact_force_meter", ContactForceMeter(
        plant, station.scene_graph, [station.arm, station.hand], others))
    builder.Connect(station.output("contact_results"), meter.get_input_port_contact_results())
    tcp_true = builder.AddNamedSystem("tcp_true", FramePosition(
        plant, plant.GetFrameByName("tcp", station.hand)))
    builder.Connect(station.output("body_poses"), tcp_true.get_input_port_body_poses())
    logs = add_logs(builder, {"pose": station.output("arm.X_WT"),
                              "tcp_true": tcp_true.get_output_port_X_WF(),
                              "desired": station.output("arm.X_WT_desired"),
                              "collision": station.output("arm.collision"),
                              "force": meter.get_output_port_force()}, scenario.log_period)
    built = finish(builder, station, meshcat=meshcat, logs=logs,
                   parts={"velocity_profile": source, "meter": meter, **parts})
    if scenario.hmi is not None:
        del built.parts["velocity_profile"]
    built.metrics = _metrics(built, meter)
    built.figure = _figure(built)
    return built
