"""The fetch diagram: a mobile manipulator brings its hand to a bottle when the user raises a
hand (Mobi paper §2.1, §2.3).

Scene: ``models/fetch.dmd.yaml`` — the planar mobile base (``mobile_base_planar``) with arm7
and hand5 at the origin facing +x, 2 m from the table; the bottle with our ArUco fiducial on a
flag; the articulated user across the table. The station drives the arm (control kernel), the
hand (finger cascade + grasp check), the base (differential drive) and renders the base's
camera; around it::

    user's links ─▶ SimulatedPoseEstimator ─keypoints─▶ GestureTrigger ─trigger─┐
    base_camera.rgb_image, base.X_WB ─▶ VirtualVisualServoPose ─X_CO, X_WO──────┤
                                                                                  ▼
    base.command ◀─(v, ω)─ FetchSequencer ◀─ BaseVisualServo (Algorithm 2) ◀─ goal m*
    arm.V_WT_commanded ◀─ V_WT ─┘ │ ▲       ◀─ ArmVisualServo (Algorithm 3) ◀─ h*, arm.X_WT
    hand.command ◀─ hand_command ─┘ └─ hand.grasp_state

The control kernel's world is the base's frame: the arm's controller plant is mounted where
the arm is at t = 0 (the base at the origin), and the base only moves in the plane, so gravity
is the same; the arm servo therefore works in base coordinates (the hand goal comes from the
camera on the same base). The arm holds its pose relative to the base while the base drives;
the kernel's model includes the base's motion (the station's ``base_motion_torque``), so it
runs with the detector's default contact thresholds.
The sequencer's stages are a skill library (``planner.skills``, default the shipped
``fetch``); the goals they servo to come from ``planner.sequencer``'s geometry.
"""

import dataclasses
import math
import typing

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..analysis.perception_plots import plot_fetch
from ..hmi import GestureParams, GestureTrigger
from ..parts import BuiltDiagram, add_logs, finish
from ..perception import (ArmServoParams, ArmVisualServo, BaseServoParams, BaseVisualServo,
                          FramePosition, PoseEstimatorParams, SimulatedPoseEstimator,
                          VirtualVisualServoPose, VvsParams)
from ..planner import WAIT, FetchParams, FetchSequencer, load_library
from ..pose import pose_from_vector
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_number, check_numbers

__all__ = ["FetchHmi", "FetchPerception", "FetchPlanner", "FetchScenario", "GestureWaypoint",
           "SCHEMA", "UserScript", "build", "check"]


@dataclasses.dataclass(frozen=True)
class GestureWaypoint:
    t: float = 0.0
    """s (the user's arm moves linearly between waypoints)."""
    q: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    """Right shoulder and elbow, rad (shoulder 2.0: the hand above the shoulder)."""


@dataclasses.dataclass(frozen=True)
class FetchPerception:
    """``perception:`` the object's pose from the base's camera, the user's keypoints."""
    camera: str = "base_camera"
    """The station's camera (``drivers.cameras``) on the base body."""
    fiducial_model: str = "fiducial"
    vvs: VvsParams = dataclasses.field(default_factory=VvsParams)
    pose_estimator: PoseEstimatorParams = dataclasses.field(
        default_factory=PoseEstimatorParams)
    """It sees the user of ``script.model_instance``."""


@dataclasses.dataclass(frozen=True)
class FetchHmi:
    """``hmi:`` the user calls for the robot with a gesture."""
    gesture: GestureParams = dataclasses.field(default_factory=GestureParams)


@dataclasses.dataclass(frozen=True)
class FetchPlanner:
    """``planner:`` the sequencer, its stages and the two visual servo laws it switches
    between."""
    skills: str = "fetch"
    """The sequencer's stages: a shipped skill library (``fetch``) or a ``.skills.yaml``
    path."""
    sequencer: FetchParams = dataclasses.field(default_factory=FetchParams)
    base_servo: BaseServoParams = dataclasses.field(default_factory=BaseServoParams)
    arm_servo: ArmServoParams = dataclasses.field(default_factory=ArmServoParams)


@dataclasses.dataclass(frozen=True)
class UserScript:
    """``script:`` the user's scripted right arm."""
    model_instance: str = "seated_user"
    user_motion: typing.List[GestureWaypoint] = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class FetchScenario(Scenario):
    perception: FetchPerception = dataclasses.field(default_factory=FetchPerception)
    hmi: FetchHmi = dataclasses.field(default_factory=FetchHmi)
    planner: FetchPlanner = dataclasses.field(default_factory=FetchPlanner)
    script: UserScript = dataclasses.field(default_factory=UserScript)
    log_period: float = 0.01


SCHEMA = FetchScenario


def check(scenario: FetchScenario, where: str) -> None:
    d, p = scenario.drivers, scenario.perception
    for role, kind in (("arm", "kernel"), ("hand", "cascade"), ("base", "diff_drive")):
        if getattr(getattr(d, role), kind, None) is None:
            raise ScenarioError(f"{where}: drivers.{role}.{kind}: the fetch needs it")
    body = f"{d.base.model_instance}::{d.base.body}"
    if p.camera not in d.cameras or d.cameras[p.camera].parent != body:
        raise ScenarioError(f"{where}: perception.camera: expected one of drivers.cameras "
                            f"mounted on the base body {body!r}, got {p.camera!r}")
    for key in ("perception.vvs", "perception.pose_estimator", "hmi.gesture",
                "planner.sequencer", "planner.base_servo", "planner.arm_servo"):
        section, name = key.split(".")
        getattr(getattr(scenario, section), name).check(where, key)
    FetchSequencer.check_library(load_library(scenario.planner.skills, where))
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)
    times = [w.t for w in scenario.script.user_motion]
    if not times or any(b <= a for a, b in zip(times, times[1:])):
        raise ScenarioError(f"{where}: script.user_motion: expected waypoints at increasing "
                            f"times, got {times}")
    for i, w in enumerate(scenario.script.user_motion):
        key = f"script.user_motion[{i}]"
        check_number(where, f"{key}.t", w.t, low=0.0)
        check_numbers(where, f"{key}.q", w.q, 2, what=" (shoulder, elbow)", low=-0.5, high=3.0)


def user_trajectory(waypoints: list[GestureWaypoint], n_joints: int) -> PiecewisePolynomial:
    """Desired positions of the user's joints (head slides at 0, then shoulder, elbow)."""
    times = [w.t for w in waypoints]
    q = np.zeros((n_joints, len(waypoints)))
    for k, w in enumerate(waypoints):
        q[3:5, k] = w.q
    if len(times) == 1:
        times, q = [times[0], times[0] + 1.0], np.repeat(q, 2, axis=1)
    return PiecewisePolynomial.FirstOrderHold(times, q)


def _instance(plant, name: str, key: str, where: str):
    if not plant.HasModelInstanceNamed(name):
        raise ScenarioError(f"{where}: {key}: no model instance named {name!r} in the "
                            f"directives")
    return plant.GetModelInstanceByName(name)


def true_goals(built: BuiltDiagram, x_bottle: np.ndarray):
    """(base goal m*, grasp pose X_WT*) from the bottle's true pose (the perception-free
    version of what the sequencer computes)."""
    seq = built.part("fetch_sequencer")
    return seq.base_goal(x_bottle[4:7]), seq.docked_grasp_pose(x_bottle[4:7])


def _base_modes(seq: FetchSequencer) -> list[int]:
    """The modes whose skill drives the base."""
    return [seq.modes.of_skill(i) for i, s in enumerate(seq.library.skills) if s.servo == "base"]


def _metrics(built: BuiltDiagram):
    seq = built.part("fetch_sequencer")
    threshold = np.asarray(built.scenario.drivers.arm.kernel.detector.contact_threshold)
    driving = _base_modes(seq)

    def metrics(initial: Context, final: Context) -> dict:
        log = built.logs.read(final)
        context = seq.GetMyContextFromRoot(final)
        times = seq.times(context)
        out = {"final_mode": seq.mode(context), "success": seq.outcome(context) == "success",
               "trigger_time_s": times["trigger"]}
        if times["base_done"] is not None:
            t = times["base_done"]
            sample = log.at(t)
            goal, _ = true_goals(built, sample["bottle"])
            R = pose_from_vector(sample["base"]).rotation().matrix()
            heading = math.atan2(R[1, 0], R[0, 0])
            out["base_final_error_m"] = float(np.linalg.norm(sample["base"][4:6] - goal[:2]))
            out["base_final_error_rad"] = float(abs((heading - goal[2] + math.pi)
                                                    % (2 * math.pi) - math.pi))
            out["base_time_s"] = t - times["trigger"]
        if times["arm_done"] is not None:
            t = times["arm_done"]
            sample = log.at(t)
            _, X_WT_goal = true_goals(built, sample["bottle"])
            X_WT = pose_from_vector(sample["tcp"])
            out["arm_final_error_m"] = float(np.linalg.norm(X_WT.translation()
                                                            - X_WT_goal.translation()))
            out["arm_final_error_rad"] = float(X_WT.rotation().inverse().multiply(
                X_WT_goal.rotation()).ToAngleAxis().angle())
            out["arm_time_s"] = t - times["base_done"]
        if times["done"] is not None and times["trigger"] is not None:
            out["task_time_s"] = times["done"] - times["trigger"]
            out["completed_at_s"] = times["done"]
        out["grasp_state"] = int(round(log.at(final.get_time())["grasp_state"][0]))
        # The kernel's observer while the base turns and brakes under the arm: its model
        # includes the base's motion, so nothing reads as a contact.
        ratio = np.max(np.abs(log.trace("external_torque")) / threshold[:, None], axis=0)
        moving = np.isin(log.trace("mode")[0], driving)
        out["arm_contact_detected"] = bool(np.any(log.trace("collision")[0] >= 1))
        out["peak_external_torque_ratio"] = float(ratio.max()) if ratio.size else 0.0
        out["peak_external_torque_ratio_base_moving"] = (
            float(ratio[moving].max()) if moving.any() else 0.0)
        vvs = built.part("vvs_logs").read(final).trace("vvs_valid")[0]
        out["vvs_valid_fraction"] = float(np.mean(vvs)) if vvs.size else 0.0
        out["transitions"] = [f"{r.t:.2f} s {r.target} ({r.cause})"
                              for r in seq.transitions(context)]
        return out

    return metrics


def _figure(built: BuiltDiagram):
    seq = built.part("fetch_sequencer")
    # Waiting or driving the base: no hand goal yet.
    no_hand_goal = [seq.modes.free(WAIT)] + _base_modes(seq)

    def figure(context: Context) -> Figure:
        log = built.logs.read(context)
        base, error, mode = log.trace("base"), log.trace("arm_error"), log.trace("mode")[0]
        yaw = np.arctan2(2 * (base[0] * base[3] + base[1] * base[2]),
                         1 - 2 * (base[2] ** 2 + base[3] ** 2))
        error[:, np.isin(mode, no_hand_goal)] = np.nan
        goal, _ = true_goals(built, log.trace("bottle")[:, -1])
        return plot_fetch(log.times, np.vstack([base[4:6], yaw]), goal,
                          np.linalg.norm(error[:3], axis=0), np.linalg.norm(error[3:], axis=0),
                          mode, [name.lower() for name in seq.mode_names])
    return figure


def build(scenario: FetchScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Station (arm: kernel, hand: cascade, base: diff drive, base camera) + user script +
    pose estimator + gesture + VVS + servos + sequencer + logs."""
    where = scenario.source or scenario.name
    perception, planner = scenario.perception, scenario.planner
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    _instance(station.plant, scenario.script.model_instance, "script.model_instance", where)
    plant = station.plant
    if station.bottle is None:
        raise ScenarioError(f"{where}: bottle.model_instance: the fetch needs the bottle")
    user = plant.GetModelInstanceByName(scenario.script.model_instance)
    fiducial = _instance(plant, perception.fiducial_model, "perception.fiducial_model", where)
    context = plant.CreateDefaultContext()
    chassis = plant.GetBodyByName(scenario.drivers.base.body, station.roles["base"])
    if not chassis.EvalPoseInWorld(context).IsExactlyIdentity():
        raise ScenarioError(f"{where}: directives: the base must start at the world origin "
                            f"(the control kernel's world is the base's frame)")
    motion = builder.AddNamedSystem("user_motion", TrajectorySource(
        user_trajectory(scenario.script.user_motion, plant.num_positions(user)),
        output_derivative_order=1, zero_derivatives_beyond_limits=True))
    builder.Connect(motion.get_output_port(),
                    station.input(f"{scenario.script.model_instance}.desired_state"))

    camera = scenario.drivers.cameras[perception.camera].camera()  # X_PC: in the chassis
    bottle_frame = plant.GetBodyByName("bottle_link", station.bottle).body_frame()
    X_OM = plant.GetFrameByName("marker", fiducial).CalcPose(context, bottle_frame)
    vvs = builder.AddNamedSystem("virtual_visual_servo_pose", VirtualVisualServoPose(
        camera, perception.vvs, X_OM=X_OM))
    builder.Connect(station.output(f"{perception.camera}.rgb_image"),
                    vvs.get_input_port_color_image())
    builder.Connect(station.output("base.X_WB"), vvs.get_input_port_X_WB())
    estimator = builder.AddNamedSystem("pose_estimator", SimulatedPoseEstimator(
        plant, user, camera, perception.pose_estimator, scenario.simulation.seed,
        camera_body=chassis))
    builder.Connect(station.output("body_poses"), estimator.get_input_port_body_poses())
    gesture = builder.AddNamedSystem("gesture_trigger", GestureTrigger(scenario.hmi.gesture))
    builder.Connect(estimator.get_output_port_keypoints(), gesture.get_input_port_keypoints())

    base_servo = builder.AddNamedSystem("base_visual_servo",
                                        BaseVisualServo(planner.base_servo))
    arm_servo = builder.AddNamedSystem("arm_visual_servo", ArmVisualServo(planner.arm_servo))
    sequencer = builder.AddNamedSystem("fetch_sequencer", FetchSequencer(
        camera.X_PC, planner.sequencer, p_OM=X_OM.translation(),
        library=load_library(planner.skills, where)))
    for name, port in dict(  # the sequencer's inputs
            trigger=gesture.get_output_port_trigger(), X_CO=vvs.get_output_port_X_CO(),
            X_WO=vvs.get_output_port_X_WO(), vvs_valid=vvs.get_output_port_valid(),
            base_pose=station.output("base.pose"),
            base_v_command=base_servo.get_output_port_v_command(),
            base_done=base_servo.get_output_port_done(),
            arm_V_WT_commanded=arm_servo.get_output_port_V_WT_commanded(),
            arm_done=arm_servo.get_output_port_done(),
            grasp_state=station.output("hand.grasp_state")).items():
        builder.Connect(port, sequencer.GetInputPort(name))
    for a, b in [
        (station.output("base.pose"), base_servo.get_input_port_base_pose()),
        (sequencer.get_output_port_base_pose_desired(),
         base_servo.get_input_port_base_pose_desired()),
        (station.output("arm.X_WT"), arm_servo.get_input_port_X_WT()),
        (sequencer.get_output_port_X_WT_goal(), arm_servo.get_input_port_X_WT_goal()),
        (sequencer.get_output_port_v_command(), station.input("base.command")),
        (sequencer.get_output_port_V_WT_commanded(), station.input("arm.V_WT_commanded")),
        (sequencer.get_output_port_hand_command(), station.input("hand.command"))]:
        builder.Connect(a, b)

    bottle_truth = builder.AddNamedSystem("bottle_pose_truth",
                                          FramePosition(plant, bottle_frame))
    tcp_truth = builder.AddNamedSystem("tcp_pose_truth", FramePosition(
        plant, plant.GetFrameByName("tcp", station.hand)))
    for system in (bottle_truth, tcp_truth):
        builder.Connect(station.output("body_poses"), system.get_input_port_body_poses())
    logs = add_logs(builder, {
        "base": station.output("base.X_WB"), "bottle": bottle_truth.get_output_port_X_WF(),
        "tcp": tcp_truth.get_output_port_X_WF(), "mode": sequencer.get_output_port_mode(),
        "arm_error": arm_servo.get_output_port_error(),
        "grasp_state": station.output("hand.grasp_state"),
        "external_torque": station.output("arm.external_torque"),
        "collision": station.output("arm.collision")}, scenario.log_period)
    vvs_logs = add_logs(builder, {"vvs_valid": vvs.get_output_port_valid()},
                        perception.vvs.period)
    built = finish(builder, station, meshcat=meshcat, logs=logs, parts={
        "fetch_sequencer": sequencer, "virtual_visual_servo_pose": vvs,
        "gesture_trigger": gesture, "pose_estimator": estimator,
        "base_visual_servo": base_servo, "arm_visual_servo": arm_servo,
        "user_motion": motion, "vvs_logs": vvs_logs})
    built.metrics = _metrics(built)
    built.figure = _figure(built)
    return built
