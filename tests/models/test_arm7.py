"""arm7: iiwa 14 R820 kinematics (checked against an independent DH chain), masses, limits."""

import itertools

import numpy as np
import pytest
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.multibody.tree import RevoluteJoint

from ._util import load, weld_to_world

DH = [(0.36, 0.0, -90), (0.0, 0.0, 90), (0.42, 0.0, 90), (0.0, 0.0, -90),
      (0.40, 0.0, -90), (0.0, 0.0, 90), (0.126, 0.0, 0)]  # (d, a, alpha in degrees)
LIMITS_DEG = [170, 120, 170, 120, 170, 120, 175]
VELOCITY_DEG = [85, 85, 100, 75, 130, 135, 135]
EFFORT = [320, 320, 176, 176, 110, 40, 40]
HOME = [0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0]
JOINTS = [f"joint{i}" for i in range(1, 8)]
LINKS = [f"link{i}" for i in range(8)]


def dh_matrix(theta, d, a, alpha):
    """Standard DH: Rz(theta) Tz(d) Tx(a) Rx(alpha), as 4x4 homogeneous matrices."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    Rz = np.array([[ct, -st, 0, 0], [st, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
    Tz, Tx = np.eye(4), np.eye(4)
    Tz[2, 3], Tx[0, 3] = d, a
    return Rz @ Tz @ Tx @ Rx


def dh_chain(q, n=7):
    """X_link0_link{n}: the product T_1 ... T_n."""
    T = np.eye(4)
    for theta, (d, a, alpha_deg) in zip(q[:n], DH[:n]):
        T = T @ dh_matrix(theta, d, a, np.radians(alpha_deg))
    return T


@pytest.fixture(scope="module")
def arm():
    return load("arm7.sdf", weld_to_world("base"))


def set_q(arm, q):
    for name, value in zip(JOINTS, q):
        arm.plant.GetJointByName(name, arm.model).set_angle(arm.plant_context, value)


def random_configurations(n=20, seed=20240601):
    rng = np.random.default_rng(seed)
    limits = np.radians(LIMITS_DEG)
    return [rng.uniform(-limits, limits) for _ in range(n)]


def test_dh_reference_is_the_iiwa_straight_up():
    np.testing.assert_allclose(dh_chain(np.zeros(7))[:3, 3], [0, 0, 1.306], atol=1e-12)


def test_flange_matches_dh_chain(arm):
    base = arm.plant.GetFrameByName("base", arm.model)
    flange = arm.plant.GetFrameByName("flange", arm.model)
    for q in random_configurations():
        set_q(arm, q)
        X = arm.plant.CalcRelativeTransform(arm.plant_context, base, flange).GetAsMatrix4()
        expected = dh_chain(q)
        np.testing.assert_allclose(X[:3, 3], expected[:3, 3], atol=1e-6, rtol=0)
        np.testing.assert_allclose(X[:3, :3], expected[:3, :3], atol=1e-6, rtol=0)


def test_each_link_frame_is_its_dh_frame(arm):
    base = arm.plant.GetFrameByName("base", arm.model)
    for q in random_configurations(n=3, seed=7):
        set_q(arm, q)
        for i in range(8):
            link = arm.plant.GetBodyByName(LINKS[i], arm.model).body_frame()
            X = arm.plant.CalcRelativeTransform(arm.plant_context, base, link).GetAsMatrix4()
            np.testing.assert_allclose(X, dh_chain(q, i), atol=1e-6, rtol=0,
                                       err_msg=LINKS[i])


def test_base_and_flange_frames(arm):
    plant = arm.plant
    base = plant.GetFrameByName("base", arm.model)
    flange = plant.GetFrameByName("flange", arm.model)
    assert base.body().name() == "link0"
    assert flange.body().name() == "link7"
    assert base.GetFixedPoseInBodyFrame().IsExactlyIdentity()
    assert flange.GetFixedPoseInBodyFrame().IsExactlyIdentity()


def test_mass_is_about_14_kg(arm):
    total = arm.plant.CalcTotalMass(arm.plant_context, [arm.model])
    assert total == pytest.approx(14.0, abs=0.5)
    for name in LINKS:
        body = arm.plant.GetBodyByName(name, arm.model)
        inertia = body.default_spatial_inertia()
        assert inertia.get_mass() > 0.5, name
        assert inertia.IsPhysicallyValid(), name


def test_joints_limits_and_actuators(arm):
    plant = arm.plant
    assert plant.num_actuators() == 7
    assert plant.num_positions() == 7  # base welded: the seven joints only
    for i, name in enumerate(JOINTS):
        joint = plant.GetJointByName(name, arm.model)
        assert isinstance(joint, RevoluteJoint)
        assert joint.parent_body().name() == LINKS[i]
        assert joint.child_body().name() == LINKS[i + 1]
        limit = np.radians(LIMITS_DEG[i])
        assert joint.position_lower_limits()[0] == pytest.approx(-limit, abs=1e-8)
        assert joint.position_upper_limits()[0] == pytest.approx(limit, abs=1e-8)
        assert joint.velocity_upper_limits()[0] == pytest.approx(np.radians(VELOCITY_DEG[i]))
        assert 0 < joint.default_damping() <= 2.0
        actuator = plant.GetJointActuatorByName(name, arm.model)
        assert actuator.joint().name() == name
        assert actuator.effort_limit() == pytest.approx(EFFORT[i])


def test_links_filtered_from_each_other(arm):
    inspector = arm.scene_graph.model_inspector()
    ids = [g for name in LINKS
           for g in arm.plant.GetCollisionGeometriesForBody(
               arm.plant.GetBodyByName(name, arm.model))]
    assert len({inspector.GetFrameId(g) for g in ids}) == 8  # every link has collision
    for a, b in itertools.combinations(ids, 2):
        if inspector.GetFrameId(a) != inspector.GetFrameId(b):
            assert inspector.CollisionFiltered(a, b)


def non_adjacent_overlaps(q):
    """(link i, link j, depth) of the overlapping collision shapes of links |i - j| > 1."""
    arm = load("arm7.sdf", weld_to_world("base"))
    plant, sg = arm.plant, arm.scene_graph
    ids = [g for name in LINKS
           for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name, arm.model))]
    sg_context = sg.GetMyMutableContextFromRoot(arm.context)
    # Lift the model's own filter (and the plant's adjacent-body filter) to see overlaps.
    sg.collision_filter_manager(sg_context).Apply(
        CollisionFilterDeclaration().AllowWithin(GeometrySet(ids)))
    set_q(arm, q)
    query = sg.get_query_output_port().Eval(sg_context)
    link_of = {g: LINKS.index(plant.GetBodyFromFrameId(query.inspector().GetFrameId(g)).name())
               for g in ids}
    return [(link_of[p.id_A], link_of[p.id_B], p.depth)
            for p in query.ComputePointPairPenetration()
            if abs(link_of[p.id_A] - link_of[p.id_B]) > 1]


@pytest.mark.parametrize("q", [np.zeros(7), np.array(HOME)], ids=["zero", "home"])
def test_no_overlap_of_non_adjacent_links(q):
    assert non_adjacent_overlaps(q) == []


def test_overlap_check_sees_a_folded_elbow():
    # Beyond the joint limit, the forearm folded back onto the upper arm must overlap it.
    folded = np.zeros(7)
    folded[3] = np.pi
    assert non_adjacent_overlaps(folded) != []
