"""ISO/TS 15066 contact with the face (safety.face_contact): (a) the hand driven into the
face at the HMI's top speed with the head wall off, (b) the head moved into the held bottle
at 0.5 m/s. The limits are quasi-static (the face 65 N); the 1 ms transient of the first
touch, which no reflex can act on, is printed and reported, not asserted."""

import pytest

from assistive_drake.safety.face_contact import FACE_LIMIT_N, face_contact_trial


def show(trial):
    print(f"\n{trial.case}, reflexes {'on' if trial.reflexes else 'off'}: first touch "
          f"{trial.first_contact_s}, transient {trial.peak_force_N:.0f} N, quasi-static "
          f"{trial.quasi_static_force_N:.1f} N (margin {trial.margin_N:+.1f} N), pressure "
          f"proxy {trial.peak_pressure_N_per_cm2:.1f} N/cm², detected {trial.detected_s}")


@pytest.fixture(scope="module")
def hand_into_face():
    return {reflexes: face_contact_trial("hand_into_face", reflexes)
            for reflexes in (True, False)}


@pytest.mark.slow
def test_the_hand_into_the_face_with_reflexes_stays_below_the_face_limit(hand_into_face):
    on, off = hand_into_face[True], hand_into_face[False]
    show(on), show(off)
    assert on.first_contact_s is not None  # the hand does reach the face
    assert on.detected_s is not None and on.detected_s - on.first_contact_s <= 0.005
    assert on.quasi_static_force_N < FACE_LIMIT_N
    # The reflex is what keeps it low: without it the arm keeps pressing.
    assert off.detected_s is None
    assert off.quasi_static_force_N > 2.0 * on.quasi_static_force_N


@pytest.mark.slow
def test_the_head_into_the_held_bottle_with_reflexes_stays_below_the_face_limit():
    trial = face_contact_trial("head_into_bottle", True)
    show(trial)
    assert trial.first_contact_s is not None and trial.first_contact_s >= 13.0
    assert trial.quasi_static_force_N < FACE_LIMIT_N


def test_an_unknown_case_is_refused():
    with pytest.raises(ValueError, match="expected one of hand_into_face, head_into_bottle"):
        face_contact_trial("elbow_into_ear", True)
