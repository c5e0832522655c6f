"""The face_tracking diagram: ISAC's stereo face tracker drives the arm's hand in front of the
user's mouth, and the arm backs off when the head moves suddenly toward it.

Station: arm (control kernel), hand (hold), two world-fixed cameras (``drivers.cameras``).
Parts: the user's head follows a scripted trajectory (``script``: PD slides of
``seated_user_articulated``, through the station's ``<user>.desired_state``); the
:func:`~assistive_drake.parts.add_face_tracker` part on the two cameras; its mouth estimate
(or, with ``task.mouth_source: ground_truth``, the model's ``mouth`` frame) and its
sudden-motion flag drive a :class:`~assistive_drake.control.face_offset_servo.FaceOffsetServo`,
whose velocity command goes to ``arm.V_WT_commanded``.
"""

import dataclasses

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder

from ..analysis.perception_plots import plot_face_tracking
from ..control.face_offset_servo import FaceOffsetServo, FaceOffsetServoParams
from ..head_script import HeadScript, add_head_script
from ..parts import BuiltDiagram, add_face_tracker, add_logs, finish
from ..perception import FaceTrackerConfig, FramePosition
from ..scenario import Scenario
from ..station import add_station
from ..validation import ScenarioError, check_choice, check_number

__all__ = ["FaceTrackingScenario", "FaceTrackingTask", "SCHEMA", "build", "check"]


@dataclasses.dataclass(frozen=True)
class FaceTrackingTask:
    """``task:`` what the arm does with the tracked face."""
    mouth_source: str = "tracked"
    """``tracked`` (the tracker's estimate) or ``ground_truth`` (the model's mouth frame)."""
    servo: FaceOffsetServoParams = dataclasses.field(default_factory=FaceOffsetServoParams)


@dataclasses.dataclass(frozen=True)
class FaceTrackingScenario(Scenario):
    perception: FaceTrackerConfig = dataclasses.field(default_factory=FaceTrackerConfig)
    task: FaceTrackingTask = dataclasses.field(default_factory=FaceTrackingTask)
    script: HeadScript = dataclasses.field(default_factory=HeadScript)
    log_period: float = 0.01


SCHEMA = FaceTrackingScenario


def check(scenario: FaceTrackingScenario, where: str) -> None:
    arm = scenario.drivers.arm
    if arm is None or arm.kernel is None:
        raise ScenarioError(f"{where}: drivers.arm.kernel: the face_tracking diagram drives "
                            f"the arm with the control kernel")
    scenario.perception.check(where, "perception")
    for name in scenario.perception.cameras:
        if name not in scenario.drivers.cameras:
            raise ScenarioError(f"{where}: perception.cameras: no camera {name!r} in "
                                f"drivers.cameras")
    scenario.task.servo.check(where, "task.servo")
    check_choice(where, "task.mouth_source", scenario.task.mouth_source,
                 ("tracked", "ground_truth"))
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True)
    scenario.script.check(where, "script")


def _metrics(built: BuiltDiagram, R_WS: np.ndarray):
    s = built.scenario
    tracker_params = s.perception.tracker

    def metrics(initial: Context, final: Context) -> dict:
        frames = built.part("frame_logs").read(final)
        t_f, tracked, truth_f = frames.times, frames.trace("tracked_mouth"), \
            frames.trace("true_mouth_frame")
        valid, flag = frames.trace("valid")[0], frames.trace("flag")[0]
        # A frame logged at t_k shows the tracker's state before its update at t_k, i.e. its
        # estimate from the frame of t_(k−1): compare that estimate with the truth at t_(k−1)
        # (the tracking error), and with the truth at t_k (error including one frame of
        # latency, what the servo acts on).
        error = np.linalg.norm(tracked[:, 1:] - truth_f[:, :-1], axis=0)
        lagged = np.linalg.norm(tracked - truth_f, axis=0)
        ok = valid[1:] > 0.5
        log = built.logs.read(final)
        t, p_T, mouth = log.times, log.trace("X_WT")[4:7], log.trace("true_mouth")
        m = len(t)
        toward = np.asarray(tracker_params.toward_arm, dtype=float)
        toward /= np.linalg.norm(toward)
        speed = toward @ (R_WS @ log.trace("head_state")[5:8])  # slides: the seat's axes
        onset_i = np.flatnonzero(speed > tracker_params.sudden_speed)
        onset = float(t[onset_i[0]]) if onset_i.size else None
        flagged = np.flatnonzero(flag > 0.5)  # (raised by the update one frame earlier)
        detected = float(t_f[max(flagged[0] - 1, 0)]) if flagged.size else None
        rising = np.flatnonzero(np.diff(np.r_[0.0, flag]) > 0.5)
        raised = t_f[np.maximum(rising - 1, 0)]
        false_alarms = int(np.sum(raised < onset)) if onset is not None else len(rising)
        distance = np.linalg.norm(p_T - mouth, axis=0)
        offset = np.asarray(s.task.servo.offset)
        following = t >= 1.0  # after the start-up
        if onset is not None:
            following &= ~((t >= onset) & (t < onset + tracker_params.hold_time + 2.0))
        follow_error = np.linalg.norm(p_T - (mouth + offset[:, None]), axis=0)

        def stat(f, values, mask):
            return float(f(values[mask])) if mask.any() else None
        out = {
            "mouth_source": s.task.mouth_source,
            "tracking_error_max_m": stat(np.max, error, ok),
            "tracking_error_rms_m": stat(lambda e: np.sqrt(np.mean(e ** 2)), error, ok),
            "tracking_error_with_latency_max_m": stat(np.max, lagged[1:], ok),
            "tracking_valid_fraction": float(ok.mean()) if ok.size else 0.0,
            "sudden_motion_onset_s": onset,
            "sudden_motion_detected_s": detected,
            "sudden_motion_delay_s": (detected - onset if detected is not None
                                      and onset is not None else None),
            "false_alarms": false_alarms,
            "min_hand_mouth_distance_m": float(distance.min()),
            "hand_offset_error_rms_m": stat(lambda e: np.sqrt(np.mean(e ** 2)), follow_error,
                                            following),
        }
        if detected is not None:
            after = (t >= detected) & (t <= detected + tracker_params.hold_time + 0.2)
            at = np.searchsorted(t, detected)
            out["backoff_m"] = float(distance[after].max() - distance[min(at, m - 1)])
        return out

    return metrics


def _figure(built: BuiltDiagram):

    def figure(context: Context) -> Figure:
        frames, log = built.part("frame_logs").read(context), built.logs.read(context)
        return plot_face_tracking(frames.times, frames.trace("tracked_mouth"),
                                  frames.trace("true_mouth_frame"), frames.trace("flag")[0],
                                  log.times, log.trace("X_WT")[4:7], log.trace("true_mouth"))
    return figure


def build(scenario: FaceTrackingScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Station (arm: kernel, hand: hold, cameras) + head script + face tracker + offset
    servo + logs (at the frame rate and at ``log_period``)."""
    name = scenario.script.model_instance
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    head = add_head_script(builder, station, scenario.script)
    plant = station.plant
    user = plant.GetModelInstanceByName(name)

    face = add_face_tracker(builder, station, scenario.perception)
    true_mouth = builder.AddNamedSystem("true_mouth", FramePosition(
        plant, plant.GetFrameByName("mouth", user)))
    builder.Connect(station.output("body_poses"), true_mouth.get_input_port_body_poses())
    servo = builder.AddNamedSystem("face_offset_servo", FaceOffsetServo(scenario.task.servo))
    tracked = scenario.task.mouth_source == "tracked"
    builder.Connect(face.p_WMouth if tracked else true_mouth.get_output_port_p_WF(),
                    servo.get_input_port_p_WMouth())
    builder.Connect(face.sudden_motion, servo.get_input_port_sudden_motion())
    builder.Connect(station.output("arm.X_WT"), servo.get_input_port_X_WT())
    builder.Connect(servo.get_output_port_V_WT_commanded(),
                    station.input("arm.V_WT_commanded"))

    frame_logs = add_logs(builder, {
        "tracked_mouth": face.p_WMouth, "true_mouth_frame": true_mouth.get_output_port_p_WF(),
        "valid": face.valid, "flag": face.sudden_motion}, face.period)
    logs = add_logs(builder, {"X_WT": station.output("arm.X_WT"),
                              "true_mouth": true_mouth.get_output_port_p_WF(),
                              "head_state": station.output(f"{name}.state")},
                    scenario.log_period)
    notes = []
    if not tracked:
        notes.append("mouth_source: ground_truth — the servo follows the model's mouth frame; "
                     "the tracker still raises the sudden-motion flag")
    built = finish(builder, station, meshcat=meshcat, logs=logs, notes=notes, parts={
        "face_tracker": face, "face_offset_servo": servo, "true_mouth": true_mouth,
        "head_motion": head, "frame_logs": frame_logs})
    R_WS = plant.GetBodyByName("user_body", user).EvalPoseInWorld(
        plant.CreateDefaultContext()).rotation().matrix()
    built.metrics = _metrics(built, R_WS)
    built.figure = _figure(built)
    return built
