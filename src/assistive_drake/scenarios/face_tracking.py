"""The face_tracking diagram: ISAC's stereo face tracker drives the arm's hand in front of the
user's mouth, and the arm backs off when the head moves suddenly toward it.

The user's head follows a scripted trajectory (PD slides of ``seated_user_articulated``); two
rendered cameras feed the :class:`~assistive_drake.perception.StereoFaceTracker`; its mouth
estimate (or, with ``mouth_source: ground_truth``, the model's ``mouth`` frame) and its
sudden-motion flag drive a :class:`~assistive_drake.perception.FaceOffsetServo`, whose
velocity command goes to the arm's control kernel (impedance, walls, reflexes).
"""

import dataclasses
import typing

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..build import BuiltDiagram, ControlKernelParams, add_control_kernel, add_hand_hold, \
    add_meshcat
from ..perception import (FaceOffsetServo, FaceOffsetServoParams, FramePosition,
                          StereoFaceTracker, StereoFaceTrackerParams, StereoRigParams,
                          add_rgb_camera)
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_choice, check_number

__all__ = ["FaceTrackingScenario", "HeadWaypoint", "SCHEMA", "build", "check"]


@dataclasses.dataclass
class HeadWaypoint:
    t: float = 0.0
    """Time of the waypoint, s (the head moves linearly between waypoints)."""
    q: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Head slides (x, y, z) of the seat frame, m: +x moves the head toward the arm."""


@dataclasses.dataclass
class FaceTrackingScenario(Scenario):
    kernel: ControlKernelParams = dataclasses.field(default_factory=ControlKernelParams)
    rig: StereoRigParams = dataclasses.field(default_factory=StereoRigParams)
    tracker: StereoFaceTrackerParams = dataclasses.field(
        default_factory=StereoFaceTrackerParams)
    servo: FaceOffsetServoParams = dataclasses.field(default_factory=FaceOffsetServoParams)
    mouth_source: str = "tracked"
    """``tracked`` (the tracker's estimate) or ``ground_truth`` (the model's mouth frame)."""
    user_model: str = "seated_user"
    """Model instance of the articulated user (``seated_user_articulated.sdf``)."""
    head_motion: typing.List[HeadWaypoint] = dataclasses.field(default_factory=list)
    """The scripted head trajectory; held after the last waypoint."""
    log_period: float = 0.01


SCHEMA = FaceTrackingScenario


def check(scenario: FaceTrackingScenario, where: str) -> None:
    scenario.kernel.check(where, "kernel")
    scenario.rig.check(where, "rig")
    scenario.tracker.check(where, "tracker")
    scenario.servo.check(where, "servo")
    check_choice(where, "mouth_source", scenario.mouth_source, ("tracked", "ground_truth"))
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)
    if not scenario.head_motion:
        raise ScenarioError(f"{where}: head_motion: expected at least one waypoint")
    previous = -np.inf
    for i, w in enumerate(scenario.head_motion):
        check_number(where, f"head_motion[{i}].t", w.t, low=0.0)
        if not w.t > previous:
            raise ScenarioError(f"{where}: head_motion[{i}].t: expected increasing times, "
                                f"got {w.t} after {previous}")
        previous = w.t
        if len(w.q) != 3:
            raise ScenarioError(f"{where}: head_motion[{i}].q: expected 3 numbers, "
                                f"got {len(w.q)}")
        for k, x in enumerate(w.q):
            check_number(where, f"head_motion[{i}].q[{k}]", x, low=-0.25, high=0.25)


def head_trajectory(waypoints: list[HeadWaypoint], n_joints: int) -> PiecewisePolynomial:
    """Piecewise-linear desired positions of the user's joints (head slides first, the arm's
    joints held at 0)."""
    times = [w.t for w in waypoints]
    q = np.zeros((n_joints, len(waypoints)))
    for k, w in enumerate(waypoints):
        q[:3, k] = w.q
    if len(times) == 1:
        times, q = [times[0], times[0] + 1.0], np.repeat(q, 2, axis=1)
    return PiecewisePolynomial.FirstOrderHold(times, q)


def scripted_sudden_onset(waypoints: list[HeadWaypoint], toward_arm, threshold: float,
                          R_WS=np.diag([-1.0, -1.0, 1.0])):
    """Start time of the first scripted segment faster than ``threshold`` toward the arm
    (``R_WS``: the seat's orientation in the world; the workcell's faces −x)."""
    d = np.asarray(toward_arm, dtype=float)
    d /= np.linalg.norm(d)
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        velocity = R_WS @ (np.subtract(b.q, a.q) / (b.t - a.t))
        if velocity @ d > threshold:
            return a.t
    return None


def _logs(builder, ports: dict, period: float, tracker_period: float):
    logs = {}
    for name, (port, rate) in ports.items():
        log = LogVectorOutput(port, builder, tracker_period if rate == "frame" else period)
        log.set_name(f"{name}_log")
        logs[name] = log
    return logs


def _read(logs: dict, context: Context, name: str):
    log = logs[name].FindLog(context)
    return log.sample_times(), log.data()


def _metrics(built: BuiltDiagram, logs: dict):
    s = built.scenario

    def metrics(initial: Context, final: Context) -> dict:
        t_f, tracked = _read(logs, final, "tracked_mouth")
        _, truth_f = _read(logs, final, "true_mouth_frame")
        _, valid = _read(logs, final, "valid")
        _, flag = _read(logs, final, "flag")
        n = min(len(t_f), truth_f.shape[1], valid.shape[1], flag.shape[1])
        t_f, tracked, truth_f, valid, flag = (t_f[:n], tracked[:, :n], truth_f[:, :n],
                                              valid[0, :n], flag[0, :n])
        # A frame logged at t_k shows the tracker's state before its update at t_k, i.e. its
        # estimate from the frame of t_(k−1): compare that estimate with the truth at t_(k−1)
        # (the tracking error), and with the truth at t_k (error including one frame of
        # latency, what the servo acts on).
        error = np.linalg.norm(tracked[:, 1:] - truth_f[:, :-1], axis=0)
        lagged = np.linalg.norm(tracked - truth_f, axis=0)
        ok = valid[1:] > 0.5
        t, tcp = _read(logs, final, "X_WT")
        _, mouth = _read(logs, final, "true_mouth")
        _, head = _read(logs, final, "head_state")
        m = min(len(t), mouth.shape[1], head.shape[1])
        t, p_T, mouth, head_v = t[:m], tcp[4:7, :m], mouth[:, :m], head[5:8, :m]
        toward = np.asarray(s.tracker.toward_arm, dtype=float)
        toward /= np.linalg.norm(toward)
        speed = toward @ (built.R_WS @ head_v)  # the slides are along the seat's axes
        onset_i = np.flatnonzero(speed > s.tracker.sudden_speed)
        onset = float(t[onset_i[0]]) if onset_i.size else None
        flagged = np.flatnonzero(flag > 0.5)  # (raised by the update one frame earlier)
        detected = float(t_f[max(flagged[0] - 1, 0)]) if flagged.size else None
        rising = np.flatnonzero(np.diff(np.r_[0.0, flag]) > 0.5)
        raised = t_f[np.maximum(rising - 1, 0)]
        false_alarms = int(np.sum(raised < onset)) if onset is not None else len(rising)
        distance = np.linalg.norm(p_T - mouth, axis=0)
        offset = np.asarray(s.servo.offset)
        following = np.ones(m, bool)
        following[t < 1.0] = False  # start-up
        if onset is not None:
            following[(t >= onset) & (t < onset + s.tracker.hold_time + 2.0)] = False
        follow_error = np.linalg.norm(p_T - (mouth + offset[:, None]), axis=0)
        out = {
            "mouth_source": s.mouth_source,
            "tracking_error_max_m": float(error[ok].max()) if ok.any() else None,
            "tracking_error_rms_m": float(np.sqrt(np.mean(error[ok] ** 2))) if ok.any()
            else None,
            "tracking_error_with_latency_max_m": float(lagged[1:][ok].max()) if ok.any()
            else None,
            "tracking_valid_fraction": float(ok.mean()) if ok.size else 0.0,
            "sudden_motion_onset_s": onset,
            "sudden_motion_detected_s": detected,
            "sudden_motion_delay_s": (detected - onset if detected is not None
                                      and onset is not None else None),
            "false_alarms": false_alarms,
            "min_hand_mouth_distance_m": float(distance.min()),
            "hand_offset_error_rms_m": float(np.sqrt(np.mean(follow_error[following] ** 2)))
            if following.any() else None,
        }
        if detected is not None:
            after = (t >= detected) & (t <= detected + s.tracker.hold_time + 0.2)
            at = np.searchsorted(t, detected)
            out["backoff_m"] = float(distance[after].max() - distance[min(at, m - 1)])
        return out

    return metrics


def _figure(built: BuiltDiagram, logs: dict):
    from ..analysis.perception_plots import plot_face_tracking

    def figure(context: Context) -> Figure:
        t_f, tracked = _read(logs, context, "tracked_mouth")
        _, truth_f = _read(logs, context, "true_mouth_frame")
        _, flag = _read(logs, context, "flag")
        t, tcp = _read(logs, context, "X_WT")
        _, mouth = _read(logs, context, "true_mouth")
        n = min(len(t_f), truth_f.shape[1], flag.shape[1])
        m = min(len(t), mouth.shape[1])
        return plot_face_tracking(t_f[:n], tracked[:, :n], truth_f[:, :n], flag[0, :n],
                                  t[:m], tcp[4:7, :m], mouth[:, :m])
    return figure


def build(scenario: FaceTrackingScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Plant + stereo rig + tracker + face-offset servo + control kernel + hand hold + logs."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    plant = station.plant
    where = scenario.source or scenario.name
    if not plant.HasModelInstanceNamed(scenario.user_model):
        raise ScenarioError(f"{where}: user_model: no model instance named "
                            f"'{scenario.user_model}' in the directives")
    user = plant.GetModelInstanceByName(scenario.user_model)
    if not plant.HasFrameNamed("mouth", user) or plant.num_actuated_dofs(user) < 3:
        raise ScenarioError(f"{where}: user_model: '{scenario.user_model}' must be the "
                            f"articulated user (seated_user_articulated.sdf)")
    kernel = add_control_kernel(builder, station, scenario.kernel)
    add_hand_hold(builder, station)

    n_user = plant.num_positions(user)
    head = builder.AddNamedSystem("head_motion", TrajectorySource(
        head_trajectory(scenario.head_motion, n_user), output_derivative_order=1,
        zero_derivatives_beyond_limits=True))
    builder.Connect(head.get_output_port(), plant.get_desired_state_input_port(user))

    context = plant.CreateDefaultContext()
    mouth_frame = plant.GetFrameByName("mouth", user)
    forehead_frame = plant.GetFrameByName("forehead", user)
    left, right = scenario.rig.cameras()
    left_sensor = add_rgb_camera(builder, station.scene_graph, left, "left_camera")
    right_sensor = add_rgb_camera(builder, station.scene_graph, right, "right_camera")
    tracker = builder.AddNamedSystem("face_tracker", StereoFaceTracker(
        left, right, scenario.tracker,
        initial_forehead=forehead_frame.CalcPoseInWorld(context).translation(),
        initial_mouth=mouth_frame.CalcPoseInWorld(context).translation()))
    builder.Connect(left_sensor.color_image_output_port(), tracker.get_input_port_left_image())
    builder.Connect(right_sensor.color_image_output_port(),
                    tracker.get_input_port_right_image())
    true_mouth = builder.AddNamedSystem("true_mouth", FramePosition(plant, mouth_frame))
    builder.Connect(plant.get_body_poses_output_port(), true_mouth.get_input_port_body_poses())

    servo = builder.AddNamedSystem("face_offset_servo", FaceOffsetServo(scenario.servo))
    mouth_port = (tracker.get_output_port_p_WMouth() if scenario.mouth_source == "tracked"
                  else true_mouth.get_output_port_p_WF())
    builder.Connect(mouth_port, servo.get_input_port_p_WMouth())
    builder.Connect(tracker.get_output_port_sudden_motion(),
                    servo.get_input_port_sudden_motion())
    builder.Connect(kernel.tcp.get_output_port_X_WT(), servo.get_input_port_X_WT())
    builder.Connect(servo.get_output_port_V_WT_commanded(), kernel.V_WT_commanded)

    logs = _logs(builder, {
        "tracked_mouth": (tracker.get_output_port_p_WMouth(), "frame"),
        "true_mouth_frame": (true_mouth.get_output_port_p_WF(), "frame"),
        "valid": (tracker.get_output_port_valid(), "frame"),
        "flag": (tracker.get_output_port_sudden_motion(), "frame"),
        "X_WT": (kernel.tcp.get_output_port_X_WT(), "fast"),
        "true_mouth": (true_mouth.get_output_port_p_WF(), "fast"),
        "head_state": (plant.get_state_output_port(user), "fast"),
    }, scenario.log_period, scenario.tracker.period)
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "face_tracking")
    built = BuiltDiagram(diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
                         visualizer=visualizer)
    built.kernel, built.tracker, built.servo, built.logs = kernel, tracker, servo, logs
    built.cameras = (left_sensor, right_sensor)
    built.R_WS = plant.GetBodyByName("user_body", user).EvalPoseInWorld(
        context).rotation().matrix()
    built.metrics = _metrics(built, logs)
    built.figure = _figure(built, logs)
    if scenario.mouth_source == "ground_truth":
        built.notes.append("mouth_source: ground_truth — the servo follows the model's mouth "
                           "frame; the tracker still raises the sudden-motion flag")
    return built
