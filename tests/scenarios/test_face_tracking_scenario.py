"""The face_tracking scenario: the tracked mouth is within 1 cm, the sudden forward motion is
flagged within 100 ms without false alarms, the hand backs off; the ground-truth switch."""

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.scenarios.face_tracking import HeadWaypoint, scripted_sudden_onset
from assistive_drake.validation import ScenarioError


def short(scenario):
    """A 3 s version: still, a slow sway, the sudden forward motion at 1.8 s, hold."""
    scenario.head_motion = [HeadWaypoint(0.0, [0, 0, 0]), HeadWaypoint(0.6, [0, 0, 0]),
                            HeadWaypoint(1.2, [0.02, 0.03, 0.01]),
                            HeadWaypoint(1.8, [0.0, 0.0, 0.0]),
                            HeadWaypoint(2.0, [0.08, 0.0, 0.0])]
    return scenario


@pytest.fixture(scope="module")
def run():
    s = short(load_scenario("face_tracking"))
    return simulate(build_diagram(s), 3.0, progress=False, record=False).metrics


@pytest.mark.slow
def test_tracks_flags_and_backs_off(run):
    m = run
    assert m["tracking_valid_fraction"] == 1.0
    assert m["tracking_error_max_m"] <= 0.01
    assert m["false_alarms"] == 0
    assert m["sudden_motion_onset_s"] == pytest.approx(1.8, abs=0.03)
    assert 0.0 < m["sudden_motion_delay_s"] <= 0.1
    assert m["backoff_m"] > 0.05
    assert m["min_hand_mouth_distance_m"] > 0.08
    assert m["realtime_factor"] > 0
    print(f"\nface_tracking (3 s): {m}")


def test_scripted_onset_and_checks():
    s = short(load_scenario("face_tracking"))
    assert scripted_sudden_onset(s.head_motion, [-1, 0, 0], 0.15) == 1.8
    s.head_motion = [HeadWaypoint(1.0, [0, 0, 0]), HeadWaypoint(0.5, [0, 0, 0])]
    from assistive_drake.scenarios.face_tracking import check
    with pytest.raises(ScenarioError, match="increasing times"):
        check(s, "face.yaml")
    s = load_scenario("face_tracking")
    s.mouth_source = "oracle"
    with pytest.raises(ScenarioError, match="mouth_source"):
        check(s, "face.yaml")


@pytest.mark.slow
def test_ground_truth_mouth_switch():
    s = load_scenario("face_tracking")
    s.mouth_source = "ground_truth"
    s.head_motion = [HeadWaypoint(0.0, [0, 0, 0]), HeadWaypoint(0.2, [0, 0, 0]),
                     HeadWaypoint(0.8, [0.0, 0.03, 0.0])]
    built = build_diagram(s)
    assert any("ground_truth" in note for note in built.notes)
    m = simulate(built, 1.5, progress=False, record=False).metrics
    assert m["mouth_source"] == "ground_truth"
    assert m["hand_offset_error_rms_m"] < 0.01
    assert m["tracking_error_max_m"] <= 0.01  # the tracker still runs
