"""The assisted-task diagram: one diagram for every assisted manipulation task.

Station (arm: kernel, hand: cascade) + HMI (``hmi:``) + :class:`AssistivePlanner` over a skill
library (``planner:``) + the simulated participant's sub-goals (:class:`ParticipantTask`,
when the HMI is the participant or its ideal intention) + logs. A task is data, not code: its
scenario file (``diagram: assisted_task``) gives the scene (``directives``), the object, the
skill library, the participant's sub-goals for each library (``task.subgoals``) and what
counts as success (``task.success``); drinking and pick-and-place are two such files
(DESIGN §4). A study cell or a command line changes a task through :class:`TaskOptions`.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer

from ..bottle import BOTTLE_FILL_MASS_KG
from ..grasp_placement import (arm_posture_hook, nominal_grasp_pose, probe_station,
                               solve_arm_ik)
from ..head_script import HeadScript, add_head_script
from ..hmi import ParticipantTask, SubGoal, UdpHmiParams, load_profile
from ..hmi_config import HmiConfig, IdealHmi
from ..parts import (BuiltDiagram, add_face_tracker, add_hmi, add_hmi_link_faults, add_logs,
                     finish)
from ..perception.frame_position import FramePosition
from ..perception.stereo_face_tracker import FaceTrackerConfig
from ..planner import AssistivePlanner, PlannerParams, load_library
from ..scenario import Scenario, ScenarioError
from ..station import add_station
from ..validation import check_number, check_numbers
from ..control import EventLevelParams
from .assistance import (ASSISTANCE, SharedAutonomyConfig, add_event_levels, add_shared_autonomy,
                         assistance_mode, library_of, sharing_of)
from .clutter import ClutterConfig, clutter_directives
from .task_metrics import attach_metrics

__all__ = ["AssistedTaskScenario", "PlannerConfig", "SCHEMA", "SuccessCriteria", "TaskConfig",
           "TaskOptions", "TaskPerception", "add_arguments", "apply_arguments", "apply_options",
           "build", "check"]


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    assistance: typing.Union[bool, str] = True
    """Which assistance (:mod:`~.assistance`): ``manual`` (false, off: the trigger only
    toggles the hand; no automatic lift, release or drink), ``skills`` (true, on: the DLR
    skill machine), ``blend``, ``hindsight``, ``skills+blend``, ``skills+hindsight``."""
    skills: str = ""
    """A shipped skill library (``assisted``, ``manual``) or a ``.skills.yaml`` path;
    default: by ``assistance``."""
    params: PlannerParams = dataclasses.field(default_factory=PlannerParams)
    """``place`` is set from ``task``; ``dims`` from the HMI."""
    sharing: SharedAutonomyConfig = dataclasses.field(default_factory=SharedAutonomyConfig)
    """Goal inference and the blend and hindsight policies (with ``blend``/``hindsight``)."""
    events: typing.Optional[EventLevelParams] = None
    """UCF-MANUS event levels and object-proximity velocity reduction between the planner
    and the kernel, in free control with the hand empty (None: none)."""

    def mode(self, where: str = "") -> str:
        """The canonical assistance (:func:`~.assistance.assistance_mode`)."""
        return assistance_mode(self.assistance, where or "planner")

    def skilled(self) -> bool:
        """The trigger starts the DLR skills (else it only toggles the hand)."""
        return library_of(self.mode()) == "assisted"

    def library_name(self) -> str:
        return self.skills or library_of(self.mode())


@dataclasses.dataclass(frozen=True)
class SuccessCriteria:
    """What counts as success at the end of a trial (every item must hold): all sub-goals
    reached, nothing dropped or knocked over, the object inside the workspace, and these."""
    place_tolerance_m: float = 0.04
    """The object stands within this distance (horizontal) of the place target, m."""
    max_tilt_deg: float = 10.0
    """The object stands upright within this angle, deg."""
    rest_height_m: float = 0.02
    """The object rests at the place target's height within this distance, m (on the table,
    not held above it)."""
    hand_open: bool = True
    """The hand has let go (its command is open)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.place_tolerance_m", self.place_tolerance_m, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.max_tilt_deg", self.max_tilt_deg, low=0.0, low_open=True,
                     high=90.0)
        check_number(where, f"{key}.rest_height_m", self.rest_height_m, low=0.0,
                     low_open=True)


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    object: str = "bottle"
    """The model instance to grasp (it has a ``center`` frame: the grasp point)."""
    start_distance: float = 0.15
    """The open hand starts this far behind the grasp pose, along the approach, m."""
    place_offset: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.0])
    """The place target relative to the object's start, world, m (drinking: put it back)."""
    grasp_height: float = 0.0
    """The grasp point's height above the object's ``center`` frame, m (the glass is short:
    grasped at its centre the hand touches the table)."""
    subgoals: typing.Dict[str, typing.List[SubGoal]] = dataclasses.field(default_factory=dict)
    """The simulated participant's sub-goals, in order (its task knowledge): ``assisted``
    with ``planner.assistance`` (the trigger asks the planner for the next skill), ``manual``
    without (the trigger only toggles the hand). Needed when the HMI is the participant or
    its ideal intention."""
    success: SuccessCriteria = dataclasses.field(default_factory=SuccessCriteria)
    stop_after_done_s: float = 1.0
    """The run ends this long after the last sub-goal began (0: run the full duration)."""
    workspace_min: typing.List[float] = dataclasses.field(
        default_factory=lambda: [-3.0, -3.0, -0.05])
    workspace_max: typing.List[float] = dataclasses.field(
        default_factory=lambda: [3.0, 3.0, 3.0])
    """The box the object must stay in, world, m (default: above the scenes' 6 m × 6 m floor
    slab, whose top is z = 0): an object outside it — off the floor's edge, fallen through —
    ends the trial as a failure, with the reason in ``end_reason``. Nothing falls forever."""
    clutter: ClutterConfig = dataclasses.field(default_factory=ClutterConfig)
    """Candidate objects placed from the seed (``object`` is one of them, the one the
    participant goes for); the hand starts aimed at the row's centre, at none of them."""


@dataclasses.dataclass(frozen=True)
class TaskPerception:
    face_tracker: bool = False
    """The mouth comes from the stereo face tracker (cameras in ``drivers.cameras``), and its
    sudden-motion flag makes the planner back off; otherwise the true mouth frame."""
    tracker: FaceTrackerConfig = dataclasses.field(default_factory=FaceTrackerConfig)
    head: HeadScript = dataclasses.field(default_factory=HeadScript)
    """The articulated user's scripted head (``seated_user_articulated.sdf``; empty: still).
    Ignored for the rigid user."""


@dataclasses.dataclass(frozen=True)
class AssistedTaskScenario(Scenario):
    hmi: HmiConfig = dataclasses.field(default_factory=HmiConfig)
    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)
    task: TaskConfig = dataclasses.field(default_factory=TaskConfig)
    perception: TaskPerception = dataclasses.field(default_factory=TaskPerception)
    log_period: float = 0.02
    """Period of the logs the metrics and the figure read, s."""
    participant: str = ""
    """A participant profile (``participants/<name>.yaml``, or a path relative to this file):
    its behaviour replaces the participant's (``hmi: participant`` or ``ideal``); a cohort
    profile draws the participant of ``simulation.seed``. Empty: the HMI's own."""


def _check_drivers(scenario: AssistedTaskScenario, where: str) -> None:
    d = scenario.drivers
    if d.arm is None or d.arm.kernel is None or d.hand is None or d.hand.cascade is None:
        raise ScenarioError(f"{where}: drivers: the {scenario.diagram} diagram needs arm: "
                            f"{{kernel}} and hand: {{cascade}}")
    scenario.hmi.kind(where)  # exactly one HMI


def check(scenario: AssistedTaskScenario, where: str) -> None:
    """What a file gives is checked when it loads; what building needs, when it builds."""
    if any(getattr(scenario.hmi, k) is not None for k in scenario.hmi.KINDS):
        scenario.hmi.check(where)
    scenario.planner.params.check(where, "planner.params")
    scenario.planner.mode(where)
    scenario.planner.sharing.check(where, "planner.sharing")
    if scenario.planner.events is not None:
        scenario.planner.events.check(where, "planner.events")
    load_library(scenario.planner.library_name(), where)
    if scenario.participant:
        base = Path(scenario.source).parent if scenario.source else None
        try:
            load_profile(scenario.participant, base)
        except ScenarioError as e:
            raise ScenarioError(f"{where}: participant: {e}") from None
    t = scenario.task
    t.clutter.check(where, "task.clutter")
    if t.clutter.objects and t.object not in t.clutter.names:
        raise ScenarioError(f"{where}: task.object: {t.object!r} is not one of "
                            f"task.clutter.objects ({', '.join(t.clutter.names)})")
    check_number(where, "task.start_distance", t.start_distance, low=0.0, high=0.4)
    check_number(where, "task.grasp_height", t.grasp_height, low=-0.1, high=0.1)
    t.success.check(where, "task.success")
    for kind in t.subgoals:
        if kind not in ("assisted", "manual"):
            raise ScenarioError(f"{where}: task.subgoals.{kind}: expected assisted or manual")
    check_number(where, "task.stop_after_done_s", t.stop_after_done_s, low=0.0)
    for key in ("place_offset", "workspace_min", "workspace_max"):
        check_numbers(where, f"task.{key}", getattr(t, key), 3)
    if not all(a < b for a, b in zip(t.workspace_min, t.workspace_max)):
        raise ScenarioError(f"{where}: task.workspace_min: expected below workspace_max in "
                            f"x, y and z, got {t.workspace_min} and {t.workspace_max}")
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True, high=0.1)
    if scenario.perception.face_tracker:
        scenario.perception.tracker.check(where, "perception.tracker")
    scenario.perception.head.check(where, "perception.head", required=False)


def with_clutter(scenario: AssistedTaskScenario) -> AssistedTaskScenario:
    """The scenario with its ``task.clutter`` objects added to the directives where the
    seed places them (unchanged without clutter)."""
    clutter = scenario.task.clutter
    if not clutter.objects:
        return scenario
    added = clutter_directives(clutter, scenario.simulation.seed)
    return dataclasses.replace(scenario, directives=list(scenario.directives) + added)


def _candidate_centers(probe, names) -> np.ndarray:
    plant = probe.plant
    context = plant.CreateDefaultContext()
    return np.array([plant.GetFrameByName("center", plant.GetModelInstanceByName(n))
                     .CalcPoseInWorld(context).translation() for n in names])


def _start_posture(scenario: AssistedTaskScenario):
    """(q_start, X_WT at the grasp, place target) from the scene's default poses. With
    clutter the hand starts behind the row's centre, aimed at none of the objects."""
    where = scenario.source or scenario.name
    probe = probe_station(scenario, scenario.task.object, where, "task.object")
    X_center = nominal_grasp_pose(probe)
    aim = X_center
    if scenario.task.clutter.objects:
        p = _candidate_centers(probe, scenario.task.clutter.names).mean(axis=0)
        aim = nominal_grasp_pose(probe, [p[0], p[1], X_center.translation()[2]])
    X_grasp = RigidTransform(X_center.rotation(),
                             X_center.translation() + [0.0, 0.0, scenario.task.grasp_height])
    X_aim = RigidTransform(aim.rotation(),
                           aim.translation() + [0.0, 0.0, scenario.task.grasp_height])
    approach = X_aim.rotation().matrix()[:, 2]
    X_start = RigidTransform(X_aim.rotation(),
                             X_aim.translation() - scenario.task.start_distance * approach)
    q = _roomiest_posture(probe, X_start)
    if q is None:
        raise ScenarioError(f"{where}: task.start_distance: no arm posture puts the TCP "
                            f"{scenario.task.start_distance} m behind the grasp pose")
    place = X_center.translation() + np.asarray(scenario.task.place_offset, dtype=float)
    return q, X_grasp, place


@dataclasses.dataclass(frozen=True)
class TaskOptions:
    """What a command line (``run drinking --assistance off``) or a study cell changes in a
    task scenario; None keeps the file's."""
    assistance: typing.Optional[typing.Union[bool, str]] = None
    """The assistance (:data:`~.assistance.ASSISTANCE`; False/``off``: ``manual``, the
    trigger only toggles the hand, and the participant moves in 3-D)."""
    hmi: typing.Optional[str] = None
    """``participant`` (the simulated BCI), ``ideal`` (its intention itself, without neurons
    or decoder) or ``udp`` (a decoder process or ``assistive-drake hmi-send``)."""
    udp_port: typing.Optional[int] = None
    """With ``hmi: udp``: the UDP port (default 47474)."""
    dims: typing.Optional[int] = None
    """2: the hand parallel to the table (the default with assistance); 3: also up and down
    (the default without)."""
    participant: typing.Optional[str] = None
    """A participant profile (``participants/<name>.yaml`` or a path): replaces the
    scenario's ``participant``."""

    HMI_KINDS = ("participant", "ideal", "udp")

    def check(self, where: str) -> None:
        if self.assistance is not None:
            assistance_mode(self.assistance, where, "assistance")
        if self.hmi is not None and self.hmi not in self.HMI_KINDS:
            raise ScenarioError(f"{where}: hmi: expected one of {', '.join(self.HMI_KINDS)}, "
                                f"got {self.hmi!r}")
        if self.dims is not None and self.dims not in (2, 3):
            raise ScenarioError(f"{where}: dims: expected 2 or 3, got {self.dims!r}")
        if self.udp_port is not None:
            check_number(where, "udp_port", self.udp_port, low=1, high=65535)
        if self.participant is not None:
            try:
                load_profile(self.participant)
            except ScenarioError as e:
                raise ScenarioError(f"{where}: participant: {e}") from None


def add_arguments(parser) -> None:
    """``run NAME`` options of a task scenario (:class:`TaskOptions`)."""
    parser.add_argument("--assistance", choices=("on", "off", *ASSISTANCE), default=None,
                        help="on = skills (the DLR skill machine), off = manual (the trigger "
                             "only toggles the hand, the participant moves in 3-D: the "
                             "shipped 3-D decoder); blend, hindsight: shared autonomy toward "
                             "the most likely object; skills+blend, skills+hindsight: both")
    parser.add_argument("--hmi", choices=TaskOptions.HMI_KINDS, default=None,
                        help="participant: simulated BCI (default); ideal: its intention "
                             "itself, without neurons or decoder; udp: a decoder process or "
                             "`assistive-drake hmi-send` drives it (with --live)")
    parser.add_argument("--udp-port", type=int, default=None,
                        help="with --hmi udp: the UDP port (default 47474)")
    parser.add_argument("--participant", default=None, metavar="PROFILE",
                        help="a participant profile: a shipped name (proportional, dlr_s3, "
                             "dlr_cohort) or a YAML file (default: the scenario's)")
    parser.add_argument("--dims", type=int, choices=(2, 3), default=None,
                        help="2: the hand parallel to the table (the paper's, the default "
                             "with assistance); 3: also up and down (the shipped 3-D "
                             "decoder; the default without assistance)")


def apply_arguments(scenario: "AssistedTaskScenario", args) -> "AssistedTaskScenario":
    """The scenario with :func:`add_arguments`'s options applied."""
    assistance = args.assistance
    return apply_options(scenario, TaskOptions(
        assistance=assistance, hmi=args.hmi, udp_port=args.udp_port,
        dims=getattr(args, "dims", None), participant=getattr(args, "participant", None)))


def apply_options(scenario: "AssistedTaskScenario",
                  options: TaskOptions) -> "AssistedTaskScenario":
    """The scenario with ``options`` applied (a new scenario; the file's is not changed)."""
    options.check(scenario.source or scenario.name)
    hmi, planner = scenario.hmi, scenario.planner
    if options.assistance is not None:
        planner = dataclasses.replace(planner, assistance=options.assistance)
    dims = options.dims
    if dims is not None or not planner.skilled():
        dims = dims or 3
        other, mine = f"decoder_{5 - dims}d.npz", f"decoder_{dims}d.npz"
        if hmi.participant is not None and hmi.participant.decoder.endswith(other):
            hmi = dataclasses.replace(hmi, participant=dataclasses.replace(
                hmi.participant, decoder=hmi.participant.decoder[:-len(other)] + mine))
    else:
        dims = 2
    if options.hmi == "ideal":
        intent = (hmi.participant.participant.intent
                  if hmi.participant is not None and hmi.participant.participant is not None
                  else IdealHmi().intent)
        if hmi.participant is not None and hmi.participant.retry_after_s is not None:
            intent = dataclasses.replace(intent, retry_after_s=hmi.participant.retry_after_s)
        hmi = HmiConfig(ideal=IdealHmi(intent=intent, dims=dims))
    elif options.hmi == "udp":
        port = options.udp_port if options.udp_port is not None else UdpHmiParams().port
        hmi = HmiConfig(udp=UdpHmiParams(port=port, dims=dims))
    elif hmi.ideal is not None and hmi.ideal.dims != dims:
        hmi = HmiConfig(ideal=dataclasses.replace(hmi.ideal, dims=dims))
    participant = scenario.participant
    if options.participant is not None:
        participant = str(Path(options.participant).resolve()) if options.participant.endswith(
            (".yaml", ".yml")) else options.participant
    return dataclasses.replace(scenario, hmi=hmi, planner=planner, participant=participant)


def _roomiest_posture(probe, X_WT, tries: int = 10):
    """The IK posture (of ``tries`` seeded starts) farthest from the joint limits: the
    task moves the hand far, so a start near a limit (the elbow, the wrist's roll) ends in
    it."""
    plant = probe.plant
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(probe.arm)]
    joints = [j for j in joints if j.num_positions() == 1]
    low = np.array([j.position_lower_limits()[0] for j in joints])
    high = np.array([j.position_upper_limits()[0] for j in joints])
    mid, half = (low + high) / 2, (high - low) / 2
    rng = np.random.default_rng(0)
    best, best_margin = None, -np.inf
    for i in range(tries):
        guess = None if i == 0 else mid + 0.8 * half * rng.uniform(-1.0, 1.0, len(mid))
        try:
            q = solve_arm_ik(probe, X_WT, guess)
        except ValueError:
            continue
        margin = float(np.min(1.0 - np.abs(q - mid) / half))
        if margin > best_margin:
            best, best_margin = q, margin
    return best


def _mounted_hmi(builder, scenario, station):
    where = scenario.source or scenario.name
    base = Path(scenario.source).parent if scenario.source else Path(".")
    # A trial's seed is the participant's recording session (calibration used 0 and up:
    # trials count from 1000): the decoder's neurons, new noise.
    intent = None
    if scenario.participant:
        intent = load_profile(scenario.participant, base).participant(
            scenario.simulation.seed)
    tags = [g.tag for g in _subgoals(scenario, where)] if scenario.task.subgoals else None
    hmi = add_hmi(builder, scenario.hmi, where=where, base_dir=str(base),
                  session=1000 + scenario.simulation.seed, intent=intent, tags=tags)
    return add_hmi_link_faults(builder, hmi, scenario.faults, scenario.planner.params.period,
                               seed=scenario.simulation.seed)


SCHEMA = AssistedTaskScenario


def build(scenario: AssistedTaskScenario, meshcat=None) -> BuiltDiagram:
    """The task's diagram (named systems: ``station``, ``hmi``..., ``planner``,
    ``participant_task``, ...), its metrics, figure and stop test attached."""
    where = scenario.source or scenario.name
    _check_drivers(scenario, where)
    check(scenario, where)
    scenario = with_clutter(scenario)
    q_start, X_grasp, place = _start_posture(scenario)

    at_start_posture = arm_posture_hook(scenario.drivers.arm.model_instance, q_start)
    builder = DiagramBuilder()
    station = add_station(builder, scenario, pre_finalize=at_start_posture)
    plant = station.plant
    hmi = _mounted_hmi(builder, scenario, station)
    library = load_library(scenario.planner.library_name(), where)
    params = dataclasses.replace(scenario.planner.params, dims=hmi.dims,
                                 place=[float(v) for v in place])
    candidates = scenario.task.clutter.names
    masses = [_object_mass(scenario, plant, n) for n in candidates or [scenario.task.object]]
    planner = builder.AddNamedSystem("planner", AssistivePlanner(
        library, params, masses, candidates=candidates))
    obj = plant.GetModelInstanceByName(scenario.task.object)
    p_obj = builder.AddNamedSystem("object_position", FramePosition(
        plant, plant.GetFrameByName("center", obj)))
    builder.Connect(station.output("body_poses"), p_obj.get_input_port_body_poses())
    if candidates:
        p_objects = _add_positions(builder, station, candidates, "object_positions")
        builder.Connect(p_objects.get_output_port(0), planner.get_input_port_p_WObjects())
    parts = {"hmi": hmi, "planner": planner}
    user_model = scenario.perception.tracker.user_model
    user = (plant.GetModelInstanceByName(user_model)
            if plant.HasModelInstanceNamed(user_model) else None)
    if user is not None and plant.num_actuated_dofs(user) > 0:
        parts["head_motion"] = add_head_script(builder, station, scenario.perception.head,
                                               "perception.head")
    mouth = None
    if user is not None and plant.HasFrameNamed("mouth", user):
        mouth = builder.AddNamedSystem("mouth_position", FramePosition(
            plant, plant.GetFrameByName("mouth", user)))
        builder.Connect(station.output("body_poses"), mouth.get_input_port_body_poses())
    tracker = None
    if scenario.perception.face_tracker:
        tracker = add_face_tracker(builder, station, scenario.perception.tracker)
        builder.Connect(tracker.p_WMouth, planner.get_input_port_p_WMouth())
        builder.Connect(tracker.sudden_motion, planner.get_input_port_sudden_motion())
        parts["face_tracker"] = tracker
    elif mouth is not None:
        builder.Connect(mouth.get_output_port_p_WF(), planner.get_input_port_p_WMouth())
    goals = (p_objects.get_output_port(0) if candidates else p_obj.get_output_port_p_WF())
    n_goals = max(len(candidates), 1)
    move = planner.mode_names.index("MOVE")
    velocity, sharing = hmi.velocity, sharing_of(scenario.planner.mode(where))
    shared = None
    if sharing:
        shared = add_shared_autonomy(
            builder, sharing, scenario.planner.sharing, velocity=hmi.velocity,
            X_WT=station.output("arm.X_WT"), p_WGoals=goals, n_goals=n_goals, dims=hmi.dims,
            mode=planner.get_output_port_mode(), move=move)
        velocity = shared["velocity"]
        parts.update(shared["systems"])
    for port, source in (("velocity", velocity), ("trigger", hmi.trigger),
                         ("X_WT", station.output("arm.X_WT")),
                         ("contact", station.output("arm.contact")),
                         ("grasp_state", station.output("hand.grasp_state")),
                         ("p_WObject", p_obj.get_output_port_p_WF())):
        builder.Connect(source, planner.GetInputPort(port))
    if hmi.stale is not None:  # a network HMI or a lossy link: the user is told
        builder.Connect(hmi.stale, planner.get_input_port_hmi_stale())
    if "arm.fault" in station.output_names():  # the scenario has a health monitor
        builder.Connect(station.output("arm.fault"), planner.get_input_port_fault())
    command, events = planner.get_output_port_V_WT_commanded(), None
    if scenario.planner.events is not None:
        events = add_event_levels(
            builder, scenario.planner.events, V_WT_commanded=command,
            X_WT=station.output("arm.X_WT"), p_WObjects=goals, n_objects=n_goals,
            mode=planner.get_output_port_mode(), move=move)
        command = events["V_WT"]
        parts.update(events["systems"])
    builder.Connect(command, station.input("arm.V_WT_commanded"))
    builder.Connect(planner.get_output_port_hand_command(), station.input("hand.command"))
    builder.Connect(planner.get_output_port_payload_kg(), station.input("arm.payload_kg"))
    builder.Connect(planner.get_output_port_release_block(), station.input("arm.release_block"))
    task = None
    if "p_WG" in hmi.inputs:
        subgoals = _subgoals(scenario, where)
        try:
            linger = ([hmi.intent.behaviour.for_tag(g.tag).extra_wait_s for g in subgoals]
                      if hmi.intent is not None and hmi.intent.policy == "plm" else None)
            task = builder.AddNamedSystem("participant_task", ParticipantTask(
                subgoals, planner.mode_names, planar=hmi.dims == 2,
                period=params.period, linger_s=linger))
        except ScenarioError as e:
            raise ScenarioError(f"{where}: task.subgoals: {e}") from None
        builder.Connect(planner.get_output_port_mode(), task.get_input_port_mode())
        builder.Connect(planner.get_output_port_targets(), task.get_input_port_targets())
        builder.Connect(station.output("arm.X_WT"), task.get_input_port_X_WT())
        select = np.zeros((3, 7))
        select[:, 4:] = np.eye(3)
        p_WT = builder.AddNamedSystem("p_WT", MatrixGain(select))
        builder.Connect(station.output("arm.X_WT"), p_WT.get_input_port())
        builder.Connect(p_WT.get_output_port(), hmi.inputs["p_WT"])
        builder.Connect(task.get_output_port_p_WG(), hmi.inputs["p_WG"])
        builder.Connect(task.get_output_port_trigger_cue(), hmi.inputs["trigger_cue"])
        if "subgoal" in hmi.inputs:
            builder.Connect(task.get_output_port_subgoal(), hmi.inputs["subgoal"])
        parts["participant_task"] = task
    ports = {"state": station.output("state"), "X_WT": station.output("arm.X_WT"),
             "mode": planner.get_output_port_mode(),
             "suggestion": planner.get_output_port_suggestion(),
             "payload": planner.get_output_port_payload_kg(),
             "grasp_state": station.output("hand.grasp_state"),
             "contact": station.output("arm.contact"), "trigger": hmi.trigger}
    if task is not None:
        ports["subgoal"] = task.get_output_port_subgoal()
        ports["p_WG"] = task.get_output_port_p_WG()
        ports["velocity"] = hmi.velocity
    if shared is not None:
        ports["user_share"] = shared["user_share"]
        ports["posterior"] = shared["posterior"]
        ports["entropy"] = shared["entropy"]
    if events is not None:
        ports["event_level"] = events["event_level"]
    if tracker is not None:
        ports["p_WMouth_tracked"] = tracker.p_WMouth
        ports["tracker_valid"] = tracker.valid
        ports["sudden_motion"] = tracker.sudden_motion
        if mouth is not None:
            ports["p_WMouth_true"] = mouth.get_output_port_p_WF()
    logs = add_logs(builder, ports, scenario.log_period)
    built = finish(builder, station, meshcat=meshcat, logs=logs, parts=parts,
                   start_positions=q_start)
    attach_metrics(built, place=place)
    return built


def _object_mass(scenario, plant, name: str) -> float:
    """The object's mass, kg (the bottle's by its fill)."""
    if name == scenario.bottle.model_instance:
        return BOTTLE_FILL_MASS_KG[scenario.bottle.fill]
    instance = plant.GetModelInstanceByName(name)
    return sum(plant.get_body(b).default_mass() for b in plant.GetBodyIndices(instance))


def _add_positions(builder, station, names, name: str):
    """A Multiplexer of the ``center`` frames' world positions of the model instances
    ``names`` (3 each, in order), named ``name``."""
    plant = station.plant
    mux = builder.AddNamedSystem(name, Multiplexer([3] * len(names)))
    for i, n in enumerate(names):
        frame = builder.AddNamedSystem(f"{n}_position", FramePosition(
            plant, plant.GetFrameByName("center", plant.GetModelInstanceByName(n))))
        builder.Connect(station.output("body_poses"), frame.get_input_port_body_poses())
        builder.Connect(frame.get_output_port_p_WF(), mux.get_input_port(i))
    return mux


def _subgoals(scenario: AssistedTaskScenario, where: str) -> list:
    """The participant's sub-goals with the scenario's assistance."""
    kind = "assisted" if scenario.planner.skilled() else "manual"
    goals = scenario.task.subgoals.get(kind)
    if not goals:
        have = ", ".join(scenario.task.subgoals) or "none"
        raise ScenarioError(f"{where}: task.subgoals.{kind}: the participant has no sub-goals "
                            f"for planner.assistance: {scenario.planner.mode()}"
                            f" (sub-goals for: {have})")
    return goals
