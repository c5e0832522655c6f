"""The station: plant from directives, the robot's own controller plant, bottle fill."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.bottle import BOTTLE_FILL_MASS_KG
from assistive_drake.station import add_station
from assistive_drake.bottle import bottle_spatial_inertia
from assistive_drake.robot_plant import make_robot_plant, robot_state_permutation


@pytest.fixture(scope="module")
def station(scene):
    return add_station(DiagramBuilder(), scene)


def test_plant_is_discrete_sap_at_1ms(station):
    plant = station.plant
    from pydrake.multibody.plant import DiscreteContactApproximation, DiscreteContactSolver
    assert plant.time_step() == 0.001
    assert plant.get_discrete_contact_solver() == DiscreteContactSolver.kSap
    assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kSap
    assert plant.get_name() == "plant" and station.scene_graph.get_name() == "scene_graph"


def test_scene_has_its_models(station):
    plant = station.plant
    for name in ("table", "arm7", "hand5", "bottle", "glass", "seated_user"):
        assert plant.HasModelInstanceNamed(name), name
    assert plant.num_actuators(station.arm) == 7
    assert plant.num_actuators(station.hand) == 15


def test_scene_layout(station):
    """Arm on the table edge, bottle on the table, user across, mouth above the table."""
    plant = station.plant
    ctx = plant.CreateDefaultContext()
    world = lambda frame, model: plant.GetFrameByName(frame, plant.GetModelInstanceByName(
        model)).CalcPoseInWorld(ctx).translation()
    top = world("top_center", "table")
    base = world("base", "arm7")
    bottle = plant.GetBodyByName("bottle_link").EvalPoseInWorld(ctx).translation()
    mouth = world("mouth", "seated_user")
    assert base[2] == pytest.approx(top[2])
    assert abs(base[1]) > 0.3 and abs(base[1]) < 0.4  # at the table's long edge
    assert bottle[2] == pytest.approx(top[2])
    assert mouth[0] > 0.6 and 1.0 < mouth[2] < 1.3


def _reachable(station, p_WT, approach_W):
    """IK: can the TCP reach p_WT with the hand's approach axis along approach_W, x up?"""
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve
    plant = station.plant
    ctx = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName("tcp", station.hand)
    ik = InverseKinematics(plant, with_joint_limits=True)
    ik.AddPositionConstraint(tcp, [0, 0, 0], plant.world_frame(), p_WT - 1e-3, p_WT + 1e-3)
    ik.AddAngleBetweenVectorsConstraint(tcp, [0, 0, 1], plant.world_frame(), approach_W, 0, 0.1)
    ik.AddAngleBetweenVectorsConstraint(tcp, [1, 0, 0], plant.world_frame(), [0, 0, 1], 0, 0.1)
    q0 = plant.GetPositions(ctx)
    arm = [plant.get_joint(j).position_start() for j in plant.GetJointIndices(station.arm)
           if plant.get_joint(j).num_positions() == 1]
    fixed = [i for i in range(len(q0)) if i not in arm]
    prog = ik.get_mutable_prog()
    prog.AddBoundingBoxConstraint(q0[fixed], q0[fixed], ik.q()[fixed])
    return Solve(prog, q0).is_success()


def test_bottle_and_mouth_are_reachable(station):
    """The grasp (TCP at the bottle's centre, approach from the arm) and a pose in front of
    the mouth (bottle axis vertical, approach toward the user) have IK solutions."""
    plant = station.plant
    ctx = plant.CreateDefaultContext()
    base = plant.GetFrameByName("base", station.arm).CalcPoseInWorld(ctx).translation()
    bottle = plant.GetFrameByName("center", station.bottle).CalcPoseInWorld(ctx).translation()
    mouth = plant.GetFrameByName("mouth", plant.GetModelInstanceByName("seated_user")) \
        .CalcPoseInWorld(ctx).translation()
    approach = (bottle - base) * [1, 1, 0]
    assert _reachable(station, bottle, approach / np.linalg.norm(approach))
    assert _reachable(station, mouth + [-0.15, 0, 0], np.array([0.0, 1.0, 0.0]))


def test_no_initial_contact_except_resting_objects(station):
    """At the default pose nothing touches but the bottle and glass standing on the table."""
    diagram_builder = DiagramBuilder()
    st = add_station(diagram_builder, station.scenario)
    diagram = diagram_builder.Build()
    ctx = diagram.CreateDefaultContext()
    query = st.scene_graph.get_query_output_port().Eval(
        st.scene_graph.GetMyContextFromRoot(ctx))
    inspector = query.inspector()
    pairs = []
    for p in query.ComputePointPairPenetration():
        names = sorted(inspector.GetName(inspector.GetFrameId(g)) for g in (p.id_A, p.id_B))
        pairs.append(tuple(n.split("::")[0] for n in names))
    allowed = {("bottle", "table"), ("glass", "table")}
    assert set(pairs) <= allowed, pairs


def test_robot_plant_matches_scene(station):
    robot = make_robot_plant(station)
    scene = station.plant
    assert robot.num_positions() == 22 and robot.num_actuators() == 22
    names = [n for i in (station.arm, station.hand)
             for n in scene.GetPositionNames(i, add_model_instance_prefix=True)]
    assert robot.GetPositionNames(add_model_instance_prefix=True) == names
    # Same kinematics as mounted in the scene, for a random configuration.
    rng = np.random.default_rng(0)
    q = rng.uniform(-0.5, 0.5, 22)
    sc = scene.CreateDefaultContext()
    scene.SetPositions(sc, station.arm, q[:7])
    scene.SetPositions(sc, station.hand, q[7:])
    rc = robot.CreateDefaultContext()
    robot.SetPositions(rc, q)
    X_scene = scene.GetFrameByName("tcp", station.hand).CalcPoseInWorld(sc)
    X_robot = robot.GetFrameByName("tcp").CalcPoseInWorld(rc)
    assert X_scene.IsNearlyEqualTo(X_robot, 1e-12)


def test_state_permutation(station):
    P = robot_state_permutation(station)
    x_arm = np.arange(14.0)
    x_hand = 100 + np.arange(30.0)
    y = P @ np.r_[x_arm, x_hand]
    np.testing.assert_array_equal(y[:7], x_arm[:7])
    np.testing.assert_array_equal(y[7:22], x_hand[:15])
    np.testing.assert_array_equal(y[22:29], x_arm[7:])
    np.testing.assert_array_equal(y[29:], x_hand[15:])


@pytest.mark.parametrize("fill", ["empty", "half", "full"])
def test_bottle_fill_sets_mass(station, fill):
    ctx = station.plant.CreateDefaultContext()
    station.set_default_parameters(ctx, fill)
    body = station.plant.GetBodyByName("bottle_link")
    assert body.get_mass(ctx) == pytest.approx(BOTTLE_FILL_MASS_KG[fill])
    M = bottle_spatial_inertia(fill)
    assert M.IsPhysicallyValid()
    assert 0 < M.get_com()[2] <= 0.1 + 1e-12  # water sits low in a part-filled bottle


def test_robot_plant_with_welded_hand(station):
    """hand_joints=False: the arm's 7 joints, the hand as a rigid payload of the same mass."""
    welded = make_robot_plant(station, hand_joints=False)
    full = make_robot_plant(station)
    assert welded.num_positions() == 7 and welded.num_actuators() == 7
    wc, fc = welded.CreateDefaultContext(), full.CreateDefaultContext()
    q_arm = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.9, 0.1])
    welded.SetPositions(wc, q_arm)
    q_hand = station.plant.GetPositions(station.plant.CreateDefaultContext(), station.hand)
    full.SetPositions(fc, np.r_[q_arm, q_hand])
    # Same mass, same gravity torques on the arm, same TCP.
    assert welded.CalcTotalMass(wc) == pytest.approx(full.CalcTotalMass(fc), rel=1e-12)
    np.testing.assert_allclose(welded.CalcGravityGeneralizedForces(wc),
                               full.CalcGravityGeneralizedForces(fc)[:7], atol=1e-10)
    assert welded.GetFrameByName("tcp").CalcPoseInWorld(wc).IsNearlyEqualTo(
        full.GetFrameByName("tcp").CalcPoseInWorld(fc), 1e-12)
    # The arm block of the full mass matrix is the arm's inertia with the hand locked.
    np.testing.assert_allclose(welded.CalcMassMatrix(wc), full.CalcMassMatrix(fc)[:7, :7],
                               rtol=1e-12, atol=1e-12)
    full.SetVelocities(fc, np.r_[np.linspace(-1, 1, 7), np.zeros(15)])
    welded.SetVelocities(wc, np.linspace(-1, 1, 7))
    np.testing.assert_allclose(welded.CalcBiasTerm(wc), full.CalcBiasTerm(fc)[:7], atol=1e-10)
    # One rigid body for the hand (world, 8 arm links, the hand; no per-link bodies).
    assert welded.num_bodies() == 10
    for name in ("tcp", "palm"):
        assert welded.HasFrameNamed(name)
    np.testing.assert_array_equal(robot_state_permutation(station, hand_joints=False),
                                  np.eye(14))


def test_the_welded_hand_is_the_open_hand_whatever_the_scene_s_default(drinking):
    """The drinking station's hand (cascade driver) rests with its fingers sagged under
    gravity; the controllers' rigid hand is still the open hand (q = 0), so it does not
    depend on which driver was built first."""
    station = add_station(DiagramBuilder(), drinking)
    scene = station.plant
    rest = scene.GetPositions(scene.CreateDefaultContext(), station.hand)
    assert np.abs(rest).max() > 0.01
    welded, full = make_robot_plant(station, hand_joints=False), make_robot_plant(station)
    wc, fc = welded.CreateDefaultContext(), full.CreateDefaultContext()
    q_arm = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.9, 0.1])
    welded.SetPositions(wc, q_arm)
    tau_g = {}
    for name, q_hand in (("open", np.zeros(15)), ("rest", rest)):
        full.SetPositions(fc, np.r_[q_arm, q_hand])
        tau_g[name] = full.CalcGravityGeneralizedForces(fc)[:7]
    np.testing.assert_allclose(welded.CalcGravityGeneralizedForces(wc), tau_g["open"],
                               atol=1e-10)
    assert np.abs(tau_g["rest"] - tau_g["open"]).max() > 1e-4
