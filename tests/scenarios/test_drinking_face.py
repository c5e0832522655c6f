"""The drinking task with the face tracker (``drinking_face``): the mouth target from the
rendered stereo cameras, and the planner's back-off when the head moves suddenly toward the
arm while the bottle tilts at the mouth."""

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.head_script import scripted_sudden_onset


@pytest.fixture(scope="module")
def trial():
    """Ideal HMI; the head moves 8 cm toward the arm at 13.0 s, mid-tilt (the scenario file)."""
    scenario = load_scenario("drinking_face")
    built = build_diagram(scenario)
    result = simulate(built, 14.0, progress=False, record=False)
    return scenario, built, result


def test_the_file_is_the_drinking_task_with_the_tracker_and_the_articulated_user():
    s, base = load_scenario("drinking_face"), load_scenario("drinking")
    assert s.diagram == base.diagram and s.perception.face_tracker
    assert s.drivers.arm == base.drivers.arm and s.drivers.hand == base.drivers.hand
    assert s.planner == base.planner and s.task == base.task
    assert s.hmi.ideal is not None and s.hmi.participant is None
    assert set(s.drivers.cameras) == {"left_camera", "right_camera"}


@pytest.mark.slow
def test_tracked_mouth_is_within_1_cm_of_the_true_mouth(trial):
    s, built, result = trial
    m = result.metrics
    assert m["tracker_valid_fraction"] == 1.0
    # The target the drink was triggered with, and the estimate whenever the head is still.
    assert m["mouth_tracking_error_at_drink_m"] <= 0.01
    log = built.logs.read(result.simulator.get_context())
    error = np.linalg.norm(log.trace("p_WMouth_tracked") - log.trace("p_WMouth_true"), axis=0)
    motion = s.perception.head.head_motion
    moving = (log.times >= motion[1].t) & (log.times <= motion[-1].t + 0.3)
    assert error[~moving].max() <= 0.01
    print(f"\nmouth error: still max {1000 * error[~moving].max():.1f} mm, at the drink "
          f"{1000 * m['mouth_tracking_error_at_drink_m']:.1f} mm, while the head moves max "
          f"{1000 * error[moving].max():.1f} mm")


@pytest.mark.slow
def test_a_sudden_head_motion_stops_the_tilt_within_100_ms(trial):
    s, built, result = trial
    m = result.metrics
    tracker = s.perception.tracker.tracker
    onset = scripted_sudden_onset(s.perception.head.head_motion, tracker.toward_arm,
                                  tracker.sudden_speed)
    path = [(t, target, cause) for t, _, target, cause in m["transitions"]]
    tilt = next(t for t, target, _ in path if target == "drink_tilt")
    assert tilt < onset, "the sudden motion must come while the bottle tilts"
    back = [(t, cause) for t, target, cause in path if target == "back_off"]
    assert back and back[0][1] == "sensor: sudden_motion"
    stopped = back[0][0]
    assert 0.0 < stopped - onset <= 0.1
    assert m["back_offs"] == 1 and m["sudden_motions"] == 1
    # The bottle's tilt (the TCP's angle from its orientation at the grasp) grows no more.
    log = built.logs.read(result.simulator.get_context())
    q = log.trace("X_WT")[:4]
    q0 = q[:, np.searchsorted(log.times, tilt)]
    angle = np.array([np.degrees(2 * np.arccos(min(1.0, abs(float(q0 @ q[:, i])))))
                      for i in range(q.shape[1])])
    at_stop = angle[np.searchsorted(log.times, stopped)]
    after = angle[log.times > stopped]
    assert at_stop > 5.0                      # it was tilting
    assert after.max() <= at_stop + 1.0       # the impedance's lag: under a degree more
    assert angle[-1] < at_stop                # backing off turns it upright
    print(f"\nsudden motion at {onset:.3f} s, back-off at {stopped:.3f} s "
          f"({1000 * (stopped - onset):.0f} ms); tilt {at_stop:.1f}° then at most "
          f"{after.max():.1f}°, {angle[-1]:.1f}° at {log.times[-1]:.2f} s")
