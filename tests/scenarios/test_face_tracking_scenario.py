"""The face_tracking scenario: the tracked mouth is within 1 cm, the sudden forward motion is
flagged within 100 ms without false alarms, the hand backs off and keeps its distance; the
ground-truth switch; the layout's checks."""

import dataclasses

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.head_script import HeadWaypoint, scripted_sudden_onset
from assistive_drake.scenarios.face_tracking import check
from assistive_drake.validation import ScenarioError

#: A 3 s version: still, a slow sway, the sudden forward motion at 1.8 s, hold.
SHORT = [HeadWaypoint(0.0, [0, 0, 0]), HeadWaypoint(0.6, [0, 0, 0]),
         HeadWaypoint(1.2, [0.02, 0.03, 0.01]), HeadWaypoint(1.8, [0.0, 0.0, 0.0]),
         HeadWaypoint(2.0, [0.08, 0.0, 0.0])]


def with_head(scenario, waypoints, **task):
    return dataclasses.replace(
        scenario, script=dataclasses.replace(scenario.script, head_motion=waypoints),
        task=dataclasses.replace(scenario.task, **task))


@pytest.fixture(scope="module")
def run():
    built = build_diagram(with_head(load_scenario("face_tracking"), SHORT))
    return built, simulate(built, 3.0, progress=False, record=False)


@pytest.mark.slow
def test_tracks_flags_and_backs_off(run):
    built, result = run
    m = result.metrics
    print(f"\nface_tracking (3 s): {m}")
    assert m["tracking_valid_fraction"] == 1.0
    assert m["tracking_error_max_m"] <= 0.01
    assert m["false_alarms"] == 0
    assert m["sudden_motion_onset_s"] == pytest.approx(1.8, abs=0.03)
    assert 0.0 < m["sudden_motion_delay_s"] <= 0.1
    assert m["backoff_m"] > 0.05
    assert m["min_hand_mouth_distance_m"] > 0.08
    # The run covered the whole horizon at the tracker's frame rate (90 frames in 3 s).
    assert m["sim_time_s"] == pytest.approx(3.0)
    frames = built.part("frame_logs").read(result.simulator.get_context())
    assert len(frames.times) == pytest.approx(3.0 / built.part("face_tracker").period, abs=2)


@pytest.mark.slow
def test_station_and_parts(run):
    """The rig is two station cameras; the tracker, servo and script are parts outside."""
    built, _ = run
    station = built.station
    assert {"left_camera.rgb_image", "right_camera.rgb_image", "arm.X_WT"} <= set(
        station.output_names())
    assert {"arm.V_WT_commanded", "seated_user.desired_state"} <= set(station.input_names())
    assert built.part("face_tracker").camera_names == ("left_camera", "right_camera")
    names = {s.get_name() for s in built.diagram.GetSystems()}
    assert {"station", "face_tracker", "face_offset_servo", "head_motion"} <= names
    assert not station.diagram.HasSubsystemNamed("face_tracker")


def test_scripted_onset_and_checks():
    s = with_head(load_scenario("face_tracking"), SHORT)
    assert scripted_sudden_onset(s.script.head_motion, [-1, 0, 0], 0.15) == 1.8
    bad = with_head(s, [HeadWaypoint(1.0, [0, 0, 0]), HeadWaypoint(0.5, [0, 0, 0])])
    with pytest.raises(ScenarioError, match="script.head_motion.1..t: expected increasing"):
        check(bad, "face.yaml")
    with pytest.raises(ScenarioError, match="task.mouth_source"):
        check(with_head(s, SHORT, mouth_source="oracle"), "face.yaml")
    s = load_scenario("face_tracking")
    rig = dataclasses.replace(s.perception, cameras=["left_camera", "top_camera"])
    with pytest.raises(ScenarioError, match="perception.cameras: no camera 'top_camera'"):
        check(dataclasses.replace(s, perception=rig), "face.yaml")


@pytest.mark.slow
def test_ground_truth_mouth_switch():
    s = with_head(load_scenario("face_tracking"),
                  [HeadWaypoint(0.0, [0, 0, 0]), HeadWaypoint(0.2, [0, 0, 0]),
                   HeadWaypoint(0.8, [0.0, 0.03, 0.0])], mouth_source="ground_truth")
    built = build_diagram(s)
    assert any("ground_truth" in note for note in built.notes)
    m = simulate(built, 1.5, progress=False, record=False).metrics
    assert m["mouth_source"] == "ground_truth"
    assert m["hand_offset_error_rms_m"] < 0.01
    assert m["tracking_error_max_m"] <= 0.01  # the tracker still runs
