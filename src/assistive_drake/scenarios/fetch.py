"""The fetch diagram: a mobile manipulator brings its hand to a bottle when the user raises a
hand (Mobi paper §2.1, §2.3).

Scene: ``models/fetch.dmd.yaml`` — the planar mobile base (``mobile_base_planar``) with arm7
and hand5 at the origin facing +x, 2 m from the table; the bottle with our ArUco fiducial on a
flag; the articulated user across the table. Signal flow::

    user's links ─▶ SimulatedPoseEstimator ─keypoints─▶ GestureTrigger ─trigger─┐
    base camera (RgbdSensor on the chassis) ─▶ VirtualVisualServoPose ─X_CO, X_WO─┤
                                                                                  ▼
    DiffDriveBase ◀─(v, ω)─ FetchSequencer ◀─ BaseVisualServo (Algorithm 2) ◀─ goal m*
        │ desired state of the base's slides         ◀─ ArmVisualServo (Algorithm 3) ◀─ h*
        ▼                                   V_WT ─▶ control kernel (impedance) ─▶ arm
    plant                                   hand_command ─▶ hand driver + finger cascade

The control kernel's world is the base's frame: the arm's controller plant is mounted where
the arm is at t = 0 (the base at the origin), and the base only moves in the plane, so gravity
is the same; the arm servo therefore works in base coordinates (the hand goal comes from the
camera on the same base). The arm holds its pose relative to the base while the base drives.
"""

import dataclasses
import math
import typing

import numpy as np
from matplotlib.figure import Figure
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..build import BuiltDiagram, ControlKernelParams, add_control_kernel, add_meshcat
from ..perception import (ArmServoParams, ArmVisualServo, BaseServoParams, BaseVisualServo,
                          CameraParams, DiffDriveBase, DiffDriveParams, FramePosition,
                          GestureParams, GestureTrigger, PoseEstimatorParams,
                          SimulatedPoseEstimator, VirtualVisualServoPose, VvsParams,
                          add_rgb_camera)
from ..perception.fetch_sequencer import FetchMode, FetchParams, FetchSequencer
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_number
from .grasp import GraspSystems, add_hand_controller

__all__ = ["FetchScenario", "GestureWaypoint", "SCHEMA", "build", "check"]


@dataclasses.dataclass
class GestureWaypoint:
    t: float = 0.0
    """s (the user's arm moves linearly between waypoints)."""
    q: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    """Right shoulder and elbow, rad (shoulder 2.0: the hand above the shoulder)."""


@dataclasses.dataclass
class FetchScenario(Scenario):
    kernel: ControlKernelParams = dataclasses.field(default_factory=ControlKernelParams)
    hand: GraspSystems = dataclasses.field(default_factory=GraspSystems)
    base: DiffDriveParams = dataclasses.field(default_factory=DiffDriveParams)
    base_servo: BaseServoParams = dataclasses.field(default_factory=BaseServoParams)
    arm_servo: ArmServoParams = dataclasses.field(default_factory=ArmServoParams)
    camera: CameraParams = dataclasses.field(default_factory=CameraParams)
    """The base's camera, in the chassis frame (x forward, z up)."""
    vvs: VvsParams = dataclasses.field(default_factory=VvsParams)
    pose_estimator: PoseEstimatorParams = dataclasses.field(
        default_factory=PoseEstimatorParams)
    gesture: GestureParams = dataclasses.field(default_factory=GestureParams)
    fetch: FetchParams = dataclasses.field(default_factory=FetchParams)
    base_model: str = "mobile_base"
    user_model: str = "seated_user"
    fiducial_model: str = "fiducial"
    user_motion: typing.List[GestureWaypoint] = dataclasses.field(default_factory=list)
    """The user's scripted right arm."""
    log_period: float = 0.01


SCHEMA = FetchScenario


def check(scenario: FetchScenario, where: str) -> None:
    for key in ("kernel", "base", "base_servo", "arm_servo", "camera", "vvs",
                "pose_estimator", "gesture", "fetch"):
        getattr(scenario, key).check(where, key)
    scenario.hand.check_values(where, "hand")
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)
    if not scenario.user_motion:
        raise ScenarioError(f"{where}: user_motion: expected at least one waypoint")
    previous = -np.inf
    for i, w in enumerate(scenario.user_motion):
        check_number(where, f"user_motion[{i}].t", w.t, low=0.0)
        if not w.t > previous:
            raise ScenarioError(f"{where}: user_motion[{i}].t: expected increasing times")
        previous = w.t
        if len(w.q) != 2:
            raise ScenarioError(f"{where}: user_motion[{i}].q: expected 2 numbers "
                                f"(shoulder, elbow), got {len(w.q)}")
        for k, x in enumerate(w.q):
            check_number(where, f"user_motion[{i}].q[{k}]", x, low=-0.5, high=3.0)


def _instance(plant, name: str, key: str, where: str):
    if not plant.HasModelInstanceNamed(name):
        raise ScenarioError(f"{where}: {key}: no model instance named '{name}' in the "
                            f"directives")
    return plant.GetModelInstanceByName(name)


def user_trajectory(waypoints: list[GestureWaypoint], n_joints: int) -> PiecewisePolynomial:
    """Desired positions of the user's joints (head slides at 0, then shoulder, elbow)."""
    times = [w.t for w in waypoints]
    q = np.zeros((n_joints, len(waypoints)))
    for k, w in enumerate(waypoints):
        q[3:5, k] = w.q
    if len(times) == 1:
        times, q = [times[0], times[0] + 1.0], np.repeat(q, 2, axis=1)
    return PiecewisePolynomial.FirstOrderHold(times, q)


def _log(builder, port, period, name):
    log = LogVectorOutput(port, builder, period)
    log.set_name(f"{name}_log")
    return log


def _pose(x) -> RigidTransform:
    return RigidTransform(Quaternion(x[:4] / np.linalg.norm(x[:4])), x[4:7])


def _at(log, context, t):
    """The logged sample nearest to time t."""
    data = log.FindLog(context)
    k = int(np.argmin(np.abs(data.sample_times() - t)))
    return data.data()[:, k]


def true_goals(built: BuiltDiagram, x_bottle: np.ndarray):
    """(base goal m*, grasp pose X_WT*) from the bottle's true pose (the perception-free
    version of what the sequencer computes)."""
    s = built.scenario
    X_WO = _pose(x_bottle)
    th = s.fetch.approach_heading
    dx, dy = s.fetch.standoff
    p = X_WO.translation()
    goal = np.array([p[0] - (math.cos(th) * dx - math.sin(th) * dy),
                     p[1] - (math.sin(th) * dx + math.cos(th) * dy), th])
    at_goal = RigidTransform(RotationMatrix.MakeZRotation(th), p)  # axes of the docked base
    return goal, at_goal.multiply(built.sequencer.grasp_pose_in_object())


def _metrics(built: BuiltDiagram):
    logs = built.logs

    def metrics(initial: Context, final: Context) -> dict:
        seq = built.sequencer
        times = seq.times(seq.GetMyContextFromRoot(final))
        mode = FetchMode(int(seq.get_output_port_mode().Eval(seq.GetMyContextFromRoot(final))[0]))
        out = {"final_mode": mode.name, "success": mode == FetchMode.DONE,
               "trigger_time_s": times["trigger"]}
        if times["base_done"] is not None:
            t = times["base_done"]
            goal, _ = true_goals(built, _at(logs["bottle"], final, t))
            base = _at(logs["base"], final, t)
            R = _pose(base).rotation().matrix()
            heading = math.atan2(R[1, 0], R[0, 0])
            out["base_final_error_m"] = float(np.linalg.norm(base[4:6] - goal[:2]))
            out["base_final_error_rad"] = float(abs((heading - goal[2] + math.pi)
                                                    % (2 * math.pi) - math.pi))
            out["base_time_s"] = t - times["trigger"]
        if times["arm_done"] is not None:
            t = times["arm_done"]
            _, X_WT_goal = true_goals(built, _at(logs["bottle"], final, t))
            X_WT = _pose(_at(logs["tcp"], final, t))
            out["arm_final_error_m"] = float(np.linalg.norm(X_WT.translation()
                                                            - X_WT_goal.translation()))
            out["arm_final_error_rad"] = float(X_WT.rotation().inverse().multiply(
                X_WT_goal.rotation()).ToAngleAxis().angle())
            out["arm_time_s"] = t - times["base_done"]
        if times["done"] is not None and times["trigger"] is not None:
            out["task_time_s"] = times["done"] - times["trigger"]
            out["completed_at_s"] = times["done"]
        out["grasp_state"] = int(round(_at(logs["grasp_state"], final,
                                           final.get_time())[0]))
        vvs = logs["vvs_valid"].FindLog(final).data()[0]
        out["vvs_valid_fraction"] = float(np.mean(vvs)) if vvs.size else 0.0
        out["transitions"] = [f"{t:.2f} s {m} ({c})" for t, m, c in seq.transitions]
        return out

    return metrics


def _figure(built: BuiltDiagram):
    from ..analysis.perception_plots import plot_fetch
    logs = built.logs

    def figure(context: Context) -> Figure:
        base_log = logs["base"].FindLog(context)
        t = base_log.sample_times()
        base = base_log.data()
        yaw = np.arctan2(2 * (base[0] * base[3] + base[1] * base[2]),
                         1 - 2 * (base[2] ** 2 + base[3] ** 2))
        error = logs["arm_error"].FindLog(context).data().copy()
        mode = logs["mode"].FindLog(context).data()[0]
        n = min(len(t), error.shape[1], len(mode))
        error[:, :n][:, mode[:n] < FetchMode.ARM_PREGRASP] = np.nan  # no hand goal yet
        goal, _ = true_goals(built, logs["bottle"].FindLog(context).data()[:, -1])
        return plot_fetch(t[:n], np.vstack([base[4:6, :n], yaw[:n]]), goal,
                          np.linalg.norm(error[:3, :n], axis=0),
                          np.linalg.norm(error[3:, :n], axis=0), mode[:n],
                          [m.name.lower() for m in FetchMode])
    return figure


def build(scenario: FetchScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Plant + base drive + camera + VVS + gesture + servos + sequencer + kernel + hand."""
    where = scenario.source or scenario.name
    if not scenario.arm_model or not scenario.bottle.model_instance:
        raise ScenarioError(f"{where}: the fetch needs an arm and a bottle")
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    plant = station.plant
    base_instance = _instance(plant, scenario.base_model, "base_model", where)
    user = _instance(plant, scenario.user_model, "user_model", where)
    fiducial = _instance(plant, scenario.fiducial_model, "fiducial_model", where)
    if station.bottle is None or station.hand is None:
        raise ScenarioError(f"{where}: the fetch needs the bottle and the hand in the scene")
    context = plant.CreateDefaultContext()
    chassis = plant.GetBodyByName("chassis", base_instance)
    if not chassis.EvalPoseInWorld(context).IsExactlyIdentity():
        raise ScenarioError(f"{where}: directives: the base must start at the world origin "
                            f"(the control kernel's world is the base's frame)")

    kernel = add_control_kernel(builder, station, scenario.kernel)
    hand = add_hand_controller(builder, station, scenario.hand, scenario.simulation.seed)

    drive = builder.AddNamedSystem("diff_drive_base", DiffDriveBase(scenario.base))
    builder.Connect(drive.get_output_port_desired_state(),
                    plant.get_desired_state_input_port(base_instance))
    gesture_motion = builder.AddNamedSystem("user_motion", TrajectorySource(
        user_trajectory(scenario.user_motion, plant.num_positions(user)),
        output_derivative_order=1, zero_derivatives_beyond_limits=True))
    builder.Connect(gesture_motion.get_output_port(), plant.get_desired_state_input_port(user))

    camera = scenario.camera.camera()  # X_PC: in the chassis frame
    sensor = add_rgb_camera(builder, station.scene_graph, camera, "base_camera",
                            parent=plant.GetBodyFrameIdOrThrow(chassis.index()))
    X_OM = plant.GetFrameByName("marker", fiducial).CalcPose(
        context, plant.GetBodyByName("bottle_link", station.bottle).body_frame())
    vvs = builder.AddNamedSystem("virtual_visual_servo_pose", VirtualVisualServoPose(
        camera, scenario.vvs, X_OM=X_OM))
    base_truth = builder.AddNamedSystem("base_pose_truth",
                                        FramePosition(plant, chassis.body_frame()))
    builder.Connect(plant.get_body_poses_output_port(), base_truth.get_input_port_body_poses())
    builder.Connect(sensor.color_image_output_port(), vvs.get_input_port_color_image())
    builder.Connect(base_truth.get_output_port_X_WF(), vvs.get_input_port_X_WB())

    estimator = builder.AddNamedSystem("pose_estimator", SimulatedPoseEstimator(
        plant, user, camera, scenario.pose_estimator, scenario.simulation.seed,
        camera_body=chassis))
    builder.Connect(plant.get_body_poses_output_port(), estimator.get_input_port_body_poses())
    gesture = builder.AddNamedSystem("gesture_trigger", GestureTrigger(scenario.gesture))
    builder.Connect(estimator.get_output_port_keypoints(), gesture.get_input_port_keypoints())

    base_servo = builder.AddNamedSystem("base_visual_servo",
                                        BaseVisualServo(scenario.base_servo))
    arm_servo = builder.AddNamedSystem("arm_visual_servo", ArmVisualServo(scenario.arm_servo))
    sequencer = builder.AddNamedSystem("fetch_sequencer", FetchSequencer(
        camera.X_PC, scenario.fetch, p_OM=X_OM.translation()))
    connections = [
        (gesture.get_output_port_trigger(), sequencer.get_input_port_trigger()),
        (vvs.get_output_port_X_CO(), sequencer.get_input_port_X_CO()),
        (vvs.get_output_port_X_WO(), sequencer.get_input_port_X_WO()),
        (vvs.get_output_port_valid(), sequencer.get_input_port_vvs_valid()),
        (drive.get_output_port_base_pose(), sequencer.get_input_port_base_pose()),
        (drive.get_output_port_base_pose(), base_servo.get_input_port_base_pose()),
        (sequencer.get_output_port_base_pose_desired(),
         base_servo.get_input_port_base_pose_desired()),
        (base_servo.get_output_port_v_command(), sequencer.get_input_port_base_v_command()),
        (base_servo.get_output_port_done(), sequencer.get_input_port_base_done()),
        (sequencer.get_output_port_v_command(), drive.get_input_port_v_command()),
        (kernel.tcp.get_output_port_X_WT(), arm_servo.get_input_port_X_WT()),
        (sequencer.get_output_port_X_WT_goal(), arm_servo.get_input_port_X_WT_goal()),
        (arm_servo.get_output_port_V_WT_commanded(),
         sequencer.get_input_port_arm_V_WT_commanded()),
        (arm_servo.get_output_port_done(), sequencer.get_input_port_arm_done()),
        (sequencer.get_output_port_V_WT_commanded(), kernel.V_WT_commanded),
        (sequencer.get_output_port_hand_command(),
         hand["hand_driver"].get_input_port_hand_command()),
        (hand["grasp_check"].get_output_port_grasp_state(),
         sequencer.get_input_port_grasp_state()),
    ]
    for a, b in connections:
        builder.Connect(a, b)

    bottle_truth = builder.AddNamedSystem("bottle_pose_truth", FramePosition(
        plant, plant.GetBodyByName("bottle_link", station.bottle).body_frame()))
    tcp_truth = builder.AddNamedSystem("tcp_pose_truth", FramePosition(
        plant, plant.GetFrameByName("tcp", station.hand)))
    for system in (bottle_truth, tcp_truth):
        builder.Connect(plant.get_body_poses_output_port(), system.get_input_port_body_poses())
    period = scenario.log_period
    logs = {
        "base": _log(builder, base_truth.get_output_port_X_WF(), period, "base"),
        "bottle": _log(builder, bottle_truth.get_output_port_X_WF(), period, "bottle"),
        "tcp": _log(builder, tcp_truth.get_output_port_X_WF(), period, "tcp"),
        "mode": _log(builder, sequencer.get_output_port_mode(), period, "mode"),
        "arm_error": _log(builder, arm_servo.get_output_port_error(), period, "arm_error"),
        "grasp_state": _log(builder, hand["grasp_check"].get_output_port_grasp_state(),
                            period, "grasp_state"),
        "vvs_valid": _log(builder, vvs.get_output_port_valid(), scenario.vvs.period,
                          "vvs_valid"),
    }
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "fetch")
    built = BuiltDiagram(diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
                         visualizer=visualizer)
    built.kernel, built.sequencer, built.vvs, built.gesture = kernel, sequencer, vvs, gesture
    built.drive, built.camera, built.logs = drive, sensor, logs
    built.metrics = _metrics(built)
    built.figure = _figure(built)
    return built
