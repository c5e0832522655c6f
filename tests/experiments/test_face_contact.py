"""ISO/TS 15066 contact with the face (experiments.face_contact): (a) the hand driven into the
face at the HMI's top speed with the head wall off, (b) the head moved into the held bottle
at 0.5 m/s. Limits: the face's 65 N. The transient of the first touch is what no reflex can
act on: the slow zone around the head keeps it low; the reflexes keep the clamping
(quasi-static) force low."""

import pytest

from assistive_drake.experiments.face_contact import FACE_LIMIT_N, face_contact_trial


def show(trial):
    print(f"\n{trial.case}, reflexes {'on' if trial.reflexes else 'off'}, slow zone "
          f"{'on' if trial.slow_zone else 'off'}: first touch {trial.first_contact_s}, "
          f"transient {trial.peak_force_N:.0f} N, quasi-static "
          f"{trial.quasi_static_force_N:.1f} N (margin {trial.margin_N:+.1f} N), pressure "
          f"proxy {trial.peak_pressure_N_per_cm2:.1f} N/cm², detected {trial.detected_s}")


@pytest.fixture(scope="module")
def hand_into_face():
    trials = {key: face_contact_trial("hand_into_face", *key)
              for key in ((True, True), (False, True), (True, False))}
    for trial in trials.values():
        show(trial)
    return trials


@pytest.mark.slow
def test_the_hand_into_the_face_stays_below_the_face_limit(hand_into_face):
    trial = hand_into_face[True, True]  # reflexes on, slow zone on: the scenario file
    assert trial.first_contact_s is not None  # the hand does reach the face
    assert trial.detected_s is not None and trial.detected_s - trial.first_contact_s <= 0.005
    assert trial.peak_force_N < FACE_LIMIT_N
    assert trial.quasi_static_force_N < FACE_LIMIT_N


@pytest.mark.slow
def test_the_reflexes_keep_the_clamping_force_low(hand_into_face):
    on, off = hand_into_face[True, True], hand_into_face[False, True]
    assert off.detected_s is None
    assert off.quasi_static_force_N > 3.0 * on.quasi_static_force_N


@pytest.mark.slow
def test_without_the_slow_zone_the_touch_at_full_speed_is_over_the_limit(hand_into_face):
    """What the slow zone is for: at 0.25 m/s the first touch's transient (v √(μ k)) is
    over the face's limit however fast the reflex (it acts 1 ms later)."""
    fast, slow = hand_into_face[True, False], hand_into_face[True, True]
    assert fast.peak_force_N > FACE_LIMIT_N
    assert fast.peak_force_N > 2.0 * slow.peak_force_N
    assert fast.quasi_static_force_N < FACE_LIMIT_N


@pytest.mark.slow
def test_the_head_into_the_held_bottle_with_reflexes_stays_below_the_face_limit():
    trial = face_contact_trial("head_into_bottle", True)
    show(trial)
    assert trial.first_contact_s is not None and trial.first_contact_s >= 13.0
    assert trial.quasi_static_force_N < FACE_LIMIT_N


def test_an_unknown_case_is_refused():
    with pytest.raises(ValueError, match="expected one of hand_into_face, head_into_bottle"):
        face_contact_trial("elbow_into_ear", True)
