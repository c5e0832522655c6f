"""hand5: joints, actuators, hand frame convention, 8 cm aperture, mass."""

import itertools

import numpy as np
import pytest
from pydrake.multibody.tree import RevoluteJoint

from ._util import load, weld_to_world

FINGERS = ["thumb", "index", "middle", "ring", "little"]
JOINTS = ["abduction", "proximal", "distal"]
FINGER_X = {"thumb": 0.0, "index": 0.027, "middle": 0.009, "ring": -0.009, "little": -0.027}
EFFORT = {"abduction": 0.5, "proximal": 1.0, "distal": 0.6}
THUMB_EFFORT = {"abduction": 0.5, "proximal": 2.0, "distal": 1.2}


@pytest.fixture(scope="module")
def hand():
    return load("hand5.sdf", weld_to_world("mount"))


def joint(hand, finger, name):
    return hand.plant.GetJointByName(f"{finger}_{name}", hand.model)


def set_q(hand, q):
    """q: {finger: (abduction, proximal, distal)}; missing fingers are left as they are."""
    for finger, angles in q.items():
        for name, value in zip(JOINTS, angles):
            joint(hand, finger, name).set_angle(hand.plant_context, value)


def tip(hand, finger):
    """Position of ``<finger>_tip`` in the palm_link frame."""
    plant = hand.plant
    return plant.CalcRelativeTransform(
        hand.plant_context, plant.GetFrameByName("mount", hand.model),
        plant.GetFrameByName(f"{finger}_tip", hand.model)).translation()


def aperture(hand, q):
    """Distance from thumb_tip to the centroid of the four finger tips."""
    set_q(hand, q)
    centroid = np.mean([tip(hand, f) for f in FINGERS[1:]], axis=0)
    return np.linalg.norm(centroid - tip(hand, "thumb")), centroid - tip(hand, "thumb")


def open_hand(abductions=None):
    abductions = abductions if abductions is not None else np.zeros(5)
    return {f: (a, 0.0, 0.0) for f, a in zip(FINGERS, abductions)}


def test_joints_and_actuators(hand):
    plant = hand.plant
    assert plant.num_joints() == 16  # 15 finger joints and the weld to the world
    assert plant.num_actuators() == 15
    assert plant.num_positions() == 15
    for finger, name in itertools.product(FINGERS, JOINTS):
        j = joint(hand, finger, name)
        assert isinstance(j, RevoluteJoint)
        lower, upper = (-0.26, 0.26) if name == "abduction" else (0.0, 1.57)
        assert j.position_lower_limits()[0] == pytest.approx(lower)
        assert j.position_upper_limits()[0] == pytest.approx(upper)
        assert j.velocity_upper_limits()[0] == pytest.approx(3.0)
        assert j.default_damping() == pytest.approx(0.01)
        effort = (THUMB_EFFORT if finger == "thumb" else EFFORT)[name]
        actuator = plant.GetJointActuatorByName(f"{finger}_{name}", hand.model)
        assert actuator.effort_limit() == pytest.approx(effort)
    assert {plant.get_joint_actuator(i).joint().name()
            for i in plant.GetJointActuatorIndices(hand.model)} == {
        f"{f}_{n}" for f, n in itertools.product(FINGERS, JOINTS)}


def test_links(hand):
    plant = hand.plant
    names = {plant.get_body(i).name() for i in plant.GetBodyIndices(hand.model)}
    assert names == {"palm_link"} | {f"{f}_{s}" for f in FINGERS
                                     for s in ("base", "proximal_link", "distal_link")}


def test_frames(hand):
    plant = hand.plant
    mount = plant.GetFrameByName("mount", hand.model)
    palm = plant.GetFrameByName("palm", hand.model)
    tcp = plant.GetFrameByName("tcp", hand.model)
    for frame in (mount, palm, tcp):
        assert frame.body().name() == "palm_link"
    assert mount.GetFixedPoseInBodyFrame().IsExactlyIdentity()
    X_palm = palm.GetFixedPoseInBodyFrame()
    np.testing.assert_allclose(X_palm.translation(), [0, 0, 0.03], atol=1e-12)
    np.testing.assert_allclose(X_palm.rotation().matrix(), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(tcp.GetFixedPoseInBodyFrame().translation(), [0, 0, 0.07],
                               atol=1e-12)


def test_open_hand_layout(hand):
    set_q(hand, open_hand())
    tcp = hand.plant.GetFrameByName("tcp", hand.model).GetFixedPoseInBodyFrame().translation()
    thumb = tip(hand, "thumb")
    np.testing.assert_allclose(thumb[:2], [0.0, -0.040], atol=1e-9)
    for finger in FINGERS[1:]:
        np.testing.assert_allclose(tip(hand, finger)[:2], [FINGER_X[finger], 0.040], atol=1e-9)
        assert tip(hand, finger)[2] == pytest.approx(thumb[2])  # same height when open
    # Fingers extend along +z from the palm surface; tcp lies between the pad planes.
    assert thumb[2] > 0.03 + 0.07
    assert thumb[1] < tcp[1] < tip(hand, "index")[1]
    assert 0.03 < tcp[2] < thumb[2]


def test_positive_flexion_closes_toward_the_centre_plane(hand):
    for finger in FINGERS:
        for name in ("proximal", "distal"):
            set_q(hand, open_hand())
            y_open = tip(hand, finger)[1]
            joint(hand, finger, name).set_angle(hand.plant_context, 0.5)
            y_closed = tip(hand, finger)[1]
            assert abs(y_closed) < abs(y_open) - 0.005, f"{finger}_{name}"


def test_maximum_aperture_is_8_cm(hand):
    rng = np.random.default_rng(11)
    widest, gap = aperture(hand, open_hand())
    assert widest == pytest.approx(0.080, abs=0.005)
    np.testing.assert_allclose(gap, [0.0, 0.080, 0.0], atol=1e-9)
    # The opening along the closing direction (palm y) of random samples of all the joint
    # ranges never exceeds the open hand's. The tip-to-centroid distance itself is not a
    # bound: abduction swings the tips sideways (x-z plane), lengthening it without opening
    # the hand (up to 0.090 m with the thumb and the four fingers spread to opposite limits),
    # and the fingers, which do not collide with each other, can curl past one another.
    widest_gap = 0.0
    for _ in range(300):
        flexion_at_zero = rng.random() < 0.5
        q = {f: (rng.uniform(-0.26, 0.26),
                 0.0 if flexion_at_zero else rng.uniform(0, 1.57),
                 0.0 if flexion_at_zero else rng.uniform(0, 1.57)) for f in FINGERS}
        distance, gap = aperture(hand, q)
        widest_gap = max(widest_gap, gap[1])
        if flexion_at_zero:
            assert distance == pytest.approx(0.080, abs=0.015)
    assert widest_gap == pytest.approx(0.080, abs=1e-9)


def test_closing_reduces_the_aperture(hand):
    previous = aperture(hand, open_hand())[0]
    for flexion in (0.1, 0.2, 0.3, 0.4):
        q = {f: (0.0, flexion, flexion) for f in FINGERS}
        current = aperture(hand, q)[0]
        assert current < previous - 0.002
        previous = current


def test_mass_is_about_1_5_kg(hand):
    assert hand.plant.CalcTotalMass(hand.plant_context, [hand.model]) == \
        pytest.approx(1.5, abs=0.2)
    for i in hand.plant.GetBodyIndices(hand.model):
        assert hand.plant.get_body(i).default_spatial_inertia().IsPhysicallyValid()


def test_hand_links_never_collide_with_each_other(hand):
    plant = hand.plant
    inspector = hand.scene_graph.model_inspector()
    ids = [g for i in plant.GetBodyIndices(hand.model)
           for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))]
    assert len(ids) == 1 + 5 * 3  # palm; two phalanges and a tip sphere per finger
    for a, b in itertools.combinations(ids, 2):
        assert inspector.CollisionFiltered(a, b)


def test_pads_are_soft_and_grippy(hand):
    plant = hand.plant
    inspector = hand.scene_graph.model_inspector()
    for i in plant.GetBodyIndices(hand.model):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(i)):
            props = inspector.GetProximityProperties(g)
            friction = props.GetProperty("material", "coulomb_friction")
            assert friction.static_friction() == pytest.approx(1.0)
            assert friction.dynamic_friction() == pytest.approx(1.0)
            assert props.HasProperty("hydroelastic", "compliance_type")
            assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == 5e6
            assert props.GetProperty("material", "hunt_crossley_dissipation") == 3.0
