"""Parts that sit outside the station, and :func:`finish`, which makes a :class:`BuiltDiagram`.

A top-level diagram is the station plus parts, composed (DESIGN §2)::

    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    source = builder.AddNamedSystem("velocity_profile", ...)
    builder.Connect(source.get_output_port(), station.input("arm.V_WT_commanded"))
    logs = add_logs(builder, {"X_WT": station.output("arm.X_WT")}, period=0.005)
    built = finish(builder, station, logs=logs)

Each ``add_*`` returns a dataclass of its systems and ports.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus, OutputPort
from pydrake.systems.primitives import LogVectorOutput, MatrixGain, VectorLogSink

from .hmi import (FuzzyCommandInterpreter, KalmanVelocityDecoder, ParticipantIntent,
                  ScriptedHmiSource, SimulatedParticipant, SwitchHmiSource, TriggerClassifier,
                  UdpHmiSource, load_decoder)
from .perception import StereoFaceTracker
from .safety import HmiLinkFaults
from .scenario import Scenario
from .station import Station
from .validation import ScenarioError

__all__ = ["BuiltDiagram", "FaceTrackerPart", "HmiPart", "LogTrace", "Logs", "add_face_tracker",
           "add_hmi", "add_logs", "add_meshcat", "finish"]


@dataclasses.dataclass
class LogTrace:
    """What a set of logs recorded in one simulation (one context)."""
    times: np.ndarray
    data: dict[str, np.ndarray]
    """name → (size, samples), trimmed to the samples every log has."""

    def trace(self, name: str) -> np.ndarray:
        """The (size, samples) array logged for ``name``."""
        if name not in self.data:
            raise KeyError(f"no log named {name!r} (logged: {', '.join(self.data)})")
        return self.data[name]

    def at(self, t: float) -> dict[str, np.ndarray]:
        """Every log's sample at the last sample time ≤ t."""
        k = max(0, int(np.searchsorted(self.times, t + 1e-12, side="right")) - 1)
        return {name: d[:, k] for name, d in self.data.items()}

    def index(self, t: float) -> int:
        return max(0, int(np.searchsorted(self.times, t + 1e-12, side="right")) - 1)


@dataclasses.dataclass
class Logs:
    """Vector logs of named ports, all at one period (systems named ``<name>_log``)."""
    sinks: dict[str, VectorLogSink]
    period: float

    def read(self, context: Context) -> LogTrace:
        """The logged samples in ``context`` (a root context of the built diagram)."""
        logs = {name: sink.FindLog(context) for name, sink in self.sinks.items()}
        if not logs:
            return LogTrace(np.zeros(0), {})
        n = min(log.num_samples() for log in logs.values())
        first = next(iter(logs.values()))
        return LogTrace(first.sample_times()[:n].copy(),
                        {name: log.data()[:, :n].copy() for name, log in logs.items()})


def add_logs(builder: DiagramBuilder, ports: dict[str, OutputPort], period: float) -> Logs:
    """Logs each port every ``period`` seconds into a ``VectorLogSink`` named ``<name>_log``."""
    if not period > 0:
        raise ValueError(f"add_logs: period must be > 0 s, got {period}")
    sinks = {}
    for name, port in ports.items():
        sink = LogVectorOutput(port, builder, publish_period=period)
        sink.set_name(f"{name}_log")
        sinks[name] = sink
    return Logs(sinks, period)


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


@dataclasses.dataclass
class HmiPart:
    """An HMI's systems and the two ports every HMI has (DESIGN §5.3)."""
    kind: str
    velocity: OutputPort
    """Commanded TCP velocity (2 or 3, m/s, world frame)."""
    trigger: OutputPort
    """1.0 for the bin in which a trigger fires."""
    systems: dict[str, Any]
    inputs: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Inputs left for the caller (participant: ``p_WT``, ``p_WG``, ``trigger_cue``; switch,
    voice: ``command``; voice: ``offset``)."""
    dims: int = 2
    stale: OutputPort | None = None
    """1.0 while the link to the HMI has timed out (a network HMI, or ``hmi_loss``)."""


def add_hmi_link_faults(builder: DiagramBuilder, hmi: HmiPart, faults: list, period: float,
                        seed: int = 0) -> HmiPart:
    """``hmi`` behind the link with the scenario's ``hmi_loss`` faults
    (:class:`~assistive_drake.safety.HmiLinkFaults`, named ``hmi_link``, one packet per
    ``period``); ``hmi`` itself when there are none."""
    if not any(f.kind == "hmi_loss" for f in faults):
        return hmi
    link = builder.AddNamedSystem("hmi_link", HmiLinkFaults(faults, hmi.dims, period, seed))
    builder.Connect(hmi.velocity, link.get_input_port_velocity())
    builder.Connect(hmi.trigger, link.get_input_port_trigger())
    return dataclasses.replace(hmi, velocity=link.get_output_port_velocity(),
                               trigger=link.get_output_port_trigger(),
                               systems={**hmi.systems, "hmi_link": link},
                               stale=link.get_output_port_stale())


def add_hmi(builder: DiagramBuilder, config, *, where: str = "",
            base_dir: str = ".", session: int | None = None) -> HmiPart:
    """Adds the HMI that ``config`` (:class:`~assistive_drake.hmi_config.HmiConfig`) selects.

    ``session`` (the run's seed) gives the simulated participant a new recording session:
    the same neurons (the decoder's), new spike noise and drift.

    Systems are named ``participant``, ``kalman_decoder``, ``trigger_classifier`` (the
    simulated BCI), ``participant_intent``, ``ideal_velocity`` (the ideal HMI: the intention
    itself; its trigger is the intended one, a level), or ``hmi`` (every other kind).
    """
    kind = config.kind(where)
    if kind == "participant":
        c = config.participant
        path = Path(c.decoder)
        path = path if path.is_absolute() else Path(base_dir) / path
        try:
            decoder_file = load_decoder(path)
        except (OSError, ValueError) as e:
            raise ScenarioError(f"{where}: hmi.participant.decoder: {e}") from None
        if decoder_file.trigger is None:
            raise ScenarioError(f"{where}: hmi.participant.decoder: {path} has no trigger model")
        params = c.participant or decoder_file.participant()
        if params is None:
            raise ScenarioError(f"{where}: hmi.participant.participant: the decoder file has "
                                f"no participant; give one")
        if session is not None:
            params = dataclasses.replace(params, population=dataclasses.replace(
                params.population, session=int(session)))
        if c.retry_after_s is not None:
            params = dataclasses.replace(params, intent=dataclasses.replace(
                params.intent, retry_after_s=float(c.retry_after_s)))
        participant = builder.AddNamedSystem("participant", SimulatedParticipant(params))
        decoder = builder.AddNamedSystem(
            "kalman_decoder", KalmanVelocityDecoder(decoder_file.decoder, c.steady_state))
        trigger = builder.AddNamedSystem("trigger_classifier",
                                         TriggerClassifier(decoder_file.trigger))
        counts = participant.get_output_port_spike_counts()
        builder.Connect(counts, decoder.GetInputPort("spike_counts"))
        builder.Connect(counts, trigger.GetInputPort("spike_counts"))
        return HmiPart(kind, decoder.GetOutputPort("velocity"),
                       trigger.GetOutputPort("trigger"),
                       {"participant": participant, "kalman_decoder": decoder,
                        "trigger_classifier": trigger},
                       {"p_WT": participant.get_input_port_p_WT(),
                        "p_WG": participant.get_input_port_p_WG(),
                        "trigger_cue": participant.get_input_port_trigger_cue()},
                       dims=decoder_file.decoder.dims)
    if kind == "ideal":
        c = config.ideal
        intent = builder.AddNamedSystem("participant_intent", ParticipantIntent(c.intent))
        select = builder.AddNamedSystem("ideal_velocity", MatrixGain(np.eye(3)[:c.dims]))
        builder.Connect(intent.get_output_port_velocity_intended(), select.get_input_port())
        return HmiPart(kind, select.get_output_port(),
                       intent.get_output_port_trigger_intended(),
                       {"participant_intent": intent, "ideal_velocity": select},
                       {"p_WT": intent.get_input_port_p_WT(),
                        "p_WG": intent.get_input_port_p_WG(),
                        "trigger_cue": intent.get_input_port_trigger_cue()}, dims=c.dims)
    if kind == "scripted":
        c = config.scripted
        system = ScriptedHmiSource([e.t for e in c.entries], [e.velocity for e in c.entries],
                                   [e.trigger for e in c.entries], bin_s=c.bin_s)
        inputs, dims = {}, len(c.entries[0].velocity)
    elif kind == "switch":
        system = SwitchHmiSource(config.switch)
        inputs, dims = {"command": system.GetInputPort("command")}, config.switch.dims
    elif kind == "voice":
        system = FuzzyCommandInterpreter(config.voice)
        inputs = {"command": system.GetInputPort("command"),
                  "offset": system.GetInputPort("offset")}
        dims = system.GetOutputPort("velocity").size()
    else:
        try:
            system = UdpHmiSource(config.udp)
        except ValueError as e:
            raise ScenarioError(f"{where}: hmi.udp: {e}") from None
        inputs, dims = {}, config.udp.dims
    system = builder.AddNamedSystem("hmi", system)
    return HmiPart(kind, system.GetOutputPort("velocity"), system.GetOutputPort("trigger"),
                   {"hmi": system}, inputs, dims=dims,
                   stale=system.GetOutputPort("stale") if kind == "udp" else None)


@dataclasses.dataclass
class FaceTrackerPart:
    """The stereo face tracker (ISAC, DESIGN §5.5) on two of the station's cameras."""
    tracker: Any
    """The :class:`~assistive_drake.perception.StereoFaceTracker` (named ``face_tracker``)."""
    cameras: tuple
    """(left, right) :class:`~assistive_drake.perception.PinholeCamera` models, world frame."""
    camera_names: tuple[str, str]
    """The station's cameras the images come from (``<name>.rgb_image``)."""
    p_WMouth: OutputPort
    p_WForehead: OutputPort
    v_WHead: OutputPort
    sudden_motion: OutputPort
    """1.0 while the head moves toward the arm faster than ``sudden_speed`` (and the hold)."""
    valid: OutputPort
    pixels: OutputPort
    period: float
    """The tracker's frame period, s."""


def add_face_tracker(builder: DiagramBuilder, station: Station, config) -> FaceTrackerPart:
    """Adds the stereo face tracker (``face_tracker``) that ``config``
    (:class:`~assistive_drake.perception.FaceTrackerConfig`) describes, fed by the images of
    the station's cameras ``config.cameras`` (its ``drivers.cameras``, fixed in the world);
    the offsets from the tracked point to the forehead and mouth come from the user's frames
    in the default context."""
    scenario, plant = station.scenario, station.plant
    where = scenario.source or scenario.name
    config.check(where, "perception")
    cameras = []
    for name in config.cameras:
        camera = scenario.drivers.cameras.get(name)
        if camera is None:
            raise ScenarioError(f"{where}: perception.cameras: no camera {name!r} in "
                                f"drivers.cameras (it has: "
                                f"{', '.join(scenario.drivers.cameras) or 'none'})")
        if camera.parent != "world":
            raise ScenarioError(f"{where}: drivers.cameras.{name}.parent: the face tracker's "
                                f"cameras must be fixed in the world, got {camera.parent!r}")
        cameras.append(camera.camera())
    if not plant.HasModelInstanceNamed(config.user_model):
        raise ScenarioError(f"{where}: perception.user_model: no model instance named "
                            f"{config.user_model!r} in the directives")
    user = plant.GetModelInstanceByName(config.user_model)
    context = plant.CreateDefaultContext()
    try:
        frames = [plant.GetFrameByName(f, user).CalcPoseInWorld(context).translation()
                  for f in ("forehead", "mouth")]
    except RuntimeError:
        raise ScenarioError(f"{where}: perception.user_model: {config.user_model!r} has no "
                            f"'forehead' and 'mouth' frames (seated_user_articulated.sdf)") \
            from None
    try:
        tracker = StereoFaceTracker(*cameras, config.tracker, initial_forehead=frames[0],
                                    initial_mouth=frames[1])
    except ValueError as e:
        raise ScenarioError(f"{where}: drivers.cameras: {e}") from None
    tracker = builder.AddNamedSystem("face_tracker", tracker)
    left, right = config.cameras
    builder.Connect(station.output(f"{left}.rgb_image"), tracker.get_input_port_left_image())
    builder.Connect(station.output(f"{right}.rgb_image"), tracker.get_input_port_right_image())
    return FaceTrackerPart(
        tracker=tracker, cameras=tuple(cameras), camera_names=(left, right),
        p_WMouth=tracker.get_output_port_p_WMouth(),
        p_WForehead=tracker.get_output_port_p_WForehead(),
        v_WHead=tracker.get_output_port_v_WHead(),
        sudden_motion=tracker.get_output_port_sudden_motion(),
        valid=tracker.get_output_port_valid(), pixels=tracker.get_output_port_pixels(),
        period=config.tracker.period)
