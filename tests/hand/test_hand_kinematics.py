"""HandKinematics: fingertip Jacobians, first-touch postures and rest postures on a cylinder."""

import numpy as np
import pytest

from assistive_drake.hand import FINGERS, HandKinematics
from assistive_drake.robot_plant import make_parser

#: hand5's geometry (tools/generate_models.py): knuckle axis, half phalanx thickness, tcp.
KNUCKLE_Y, KNUCKLE_Z, HALF_THICKNESS, TCP_Z = 0.048, 0.035, 0.008, 0.070
RADIUS = 0.036


@pytest.fixture(scope="module")
def kin():
    return HandKinematics("package://assistive_drake/hand5.sdf")


def test_layout(kin):
    assert kin.num_joints == 15
    assert kin.joint_names[:3] == ["thumb_abduction", "thumb_proximal", "thumb_distal"]
    np.testing.assert_allclose(kin.tcp, [0, 0, TCP_Z])
    np.testing.assert_allclose(kin.effort[:6], [0.5, 2.0, 1.2, 0.5, 1.0, 0.6])
    for finger in FINGERS:
        assert len(kin.finger_q[finger]) == 3


def test_tip_jacobians_match_finite_differences(kin):
    rng = np.random.default_rng(1)
    q = rng.uniform(0.05, 0.8, 15)
    J = kin.tip_jacobians(q)
    p0 = kin.tip_positions(q)
    for finger in FINGERS:
        iq = kin.finger_q[finger]
        for j in range(3):
            dq = np.zeros(15)
            dq[iq[j]] = 1e-7
            p1 = kin.tip_positions(q + dq)[finger]
            np.testing.assert_allclose((p1 - p0[finger]) / 1e-7, J[finger][:, j], atol=1e-6)


def test_compiled_tip_jacobians_equal_drake_s(kin):
    """With numba the Jacobians come from robot_model_jit; Drake's calls give the same."""
    if kin._chain is None:
        pytest.skip("numba not installed")
    drake = HandKinematics("package://assistive_drake/hand5.sdf")
    drake._chain = None
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-0.5, 1.2, 15)
        compiled, reference = kin.tip_jacobians(q), drake.tip_jacobians(q)
        for finger in FINGERS:
            np.testing.assert_allclose(compiled[finger], reference[finger], rtol=0,
                                       atol=1e-12)


def test_first_touch_of_the_proximal_phalanx_matches_the_geometry(kin):
    """The inner face of the proximal phalanx, 8 mm inside the finger's centre line through
    the knuckle K, touches the 7.2 cm cylinder about the tcp C when the centre line's distance
    to C, y_K cos θ − (z_C − z_K) sin θ, equals r + 8 mm: θ = acos((r + 8 mm)/|C − K|) − φ,
    φ = atan2(z_C − z_K, y_K)."""
    dy, dz = KNUCKLE_Y, TCP_Z - KNUCKLE_Z
    R = np.hypot(dy, dz)
    theta = np.arccos((RADIUS + HALF_THICKNESS) / R) - np.arctan2(dz, dy)
    postures = kin.contact_postures(RADIUS)
    for finger in FINGERS:
        p = postures[finger]
        assert p.q[0] == 0.0
        assert p.q[1] == pytest.approx(theta, abs=1e-3)
        assert p.tip_touches and 0 < p.q[2] < 1.0
        assert np.linalg.norm(p.normal) == pytest.approx(1.0)
        side = -1.0 if finger == "thumb" else 1.0
        assert p.normal[0] == 0.0 and np.sign(p.normal[1]) == -side and p.normal[2] < 0


def test_rest_posture_is_clear_of_the_object_and_between_touch_and_target(kin):
    scene = kin.object_scene(RADIUS)
    touch = scene.contact_posture("index").q
    target = np.array([0.0, 0.43, 0.53])
    rest = scene.equilibrium("index", target, [1.0, 0.5, 0.25])
    assert scene.distance("index", rest)[0] >= -1e-6
    assert scene.distance("index", rest)[0] < 1e-3  # pressed against it
    assert np.all(rest[1:] <= target[1:] + 1e-9)
    assert rest[2] > touch[2]  # the distal wraps further than at first touch
    # Without an object in the way the rest posture is the target itself.
    far = kin.object_scene(RADIUS, axis_point=[0.0, 0.0, 0.5])
    np.testing.assert_allclose(far.equilibrium("index", target, [1.0, 0.5, 0.25]), target,
                               atol=1e-5)


def test_unreachable_object_is_an_error(kin):
    with pytest.raises(ValueError, match="cannot reach"):
        kin.object_scene(RADIUS, axis_point=[0.0, 0.0, 0.5]).contact_posture("index")
    with pytest.raises(ValueError, match="radius"):
        kin.object_scene(-1.0)
