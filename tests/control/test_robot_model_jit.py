"""robot_model_jit: the compiled kinematics and dynamics equal Drake's on random states (the
arm with its rigid hand and payload, the hand's own finger tree, a pendulum with reflected
rotor inertia), Ṁq̇ equals AutoDiffXd's derivative of M along q̇, and plants it cannot model
keep Drake's calls."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (JacobianWrtVariable, RevoluteJoint, RotationalInertia,
                                    SpatialInertia)
from pydrake.systems.framework import DiagramBuilder

from assistive_drake import load_scenario
from assistive_drake.control import robot_model_jit
from assistive_drake.control.robot_model import RobotModel
from assistive_drake.station import add_station
from assistive_drake.robot_plant import make_robot_plant

from kernel_fixtures import robot_plant

pytestmark = pytest.mark.skipif(not robot_model_jit.AVAILABLE, reason="numba not installed")
TOL = 1e-10


def drake_reference(plant, frame, q, v, payload_kg, elbow=""):
    """Everything the compiled model returns, from Drake's calls (Ṁq̇ by AutoDiffXd)."""
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, np.r_[q, v])
    if plant.HasBodyNamed("payload"):
        plant.GetBodyByName("payload").SetMass(context, payload_kg)
    world, tcp = plant.world_frame(), plant.GetFrameByName(frame)
    X = tcp.CalcPoseInWorld(context)
    J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, tcp, np.zeros(3),
                                          world, world)
    ad = plant.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    ad.SetPositions(ad_context, np.array([AutoDiffXd(qi, [vi]) for qi, vi in zip(q, v)]))
    if ad.HasBodyNamed("payload"):
        ad.GetBodyByName("payload").SetMass(ad_context, AutoDiffXd(payload_kg, [0.0]))
    M_ad = ad.CalcMassMatrix(ad_context)
    Mdot = np.vectorize(lambda e: e.derivatives()[0] if e.derivatives().size else 0.0)(M_ad)
    out = dict(R_WT=X.rotation().matrix(), p_WT=X.translation(), J=J,
               M=plant.CalcMassMatrix(context), g=-plant.CalcGravityGeneralizedForces(context),
               Cv=plant.CalcBiasTerm(context), Mdv=Mdot @ v)
    if elbow:
        e = plant.GetFrameByName(elbow)
        out["J_e"] = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, e, np.zeros(3), world, world)
        out["p_e"] = e.CalcPoseInWorld(context).translation()
    return out


def compare(chain, reference, q, v, payload_kg, elbow):
    names = ["R_WT", "p_WT", "J", "M", "g", "Cv", "Mdv", "J_e", "p_e"]
    got = dict(zip(names, chain.evaluate(q, v, payload_kg, True, elbow)))
    for name, expected in reference.items():
        np.testing.assert_allclose(got[name], expected, rtol=0, atol=TOL, err_msg=name)


@pytest.fixture(scope="module")
def arm_plant():
    return robot_plant()


def test_the_arm_with_its_rigid_hand_and_payload_equals_drake(arm_plant):
    plant = arm_plant
    elbow = "elbow" if plant.HasFrameNamed("elbow") else ""
    chain = robot_model_jit.chain_model(plant, "tcp", elbow)
    assert chain is not None
    rng = np.random.default_rng(1)
    n = plant.num_velocities()
    for _ in range(20):
        q, v = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
        payload = float(rng.choice([0.0, rng.uniform(0.1, 1.5)]))
        compare(chain, drake_reference(plant, "tcp", q, v, payload, elbow), q, v, payload,
                bool(elbow))


def test_the_hand_s_finger_tree_equals_drake():
    """hand_joints=True: 15 finger joints branching from the palm, beside the arm's chain."""
    station = add_station(DiagramBuilder(), load_scenario("drinking"))
    plant = make_robot_plant(station, hand_joints=True)
    tip = next(plant.GetFrameByName(name).name() for name in ("thumb_tip", "tcp")
               if plant.HasFrameNamed(name))
    chain = robot_model_jit.chain_model(plant, tip)
    assert chain is not None and chain.nv == plant.num_velocities() > 7
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, v = rng.uniform(-1, 1, chain.nv), rng.uniform(-2, 2, chain.nv)
        compare(chain, drake_reference(plant, tip, q, v, 0.0), q, v, 0.0, False)


def pendulum(rotor_inertia: float, gear_ratio: float, with_planar: bool = False):
    """Two links on a tilted, offset weld; an actuator with reflected inertia on joint 1."""
    plant = MultibodyPlant(0.0)
    inertia = SpatialInertia.MakeFromCentralInertia(
        2.0, [0.1, 0.02, -0.3], RotationalInertia(0.03, 0.04, 0.02, 0.001, 0.0, -0.002))
    base = plant.AddRigidBody("base", inertia)
    plant.WeldFrames(plant.world_frame(), base.body_frame(),
                     RigidTransform(RollPitchYaw(0.3, -0.2, 0.1), [0.1, 0.5, 1.0]))
    upper = plant.AddRigidBody("upper", inertia)
    lower = plant.AddRigidBody("lower", SpatialInertia.MakeFromCentralInertia(
        1.0, [0.0, 0.0, -0.4], RotationalInertia(0.05, 0.05, 0.002)))
    j1 = plant.AddJoint(RevoluteJoint("j1", base.body_frame(), upper.body_frame(),
                                      [0.0, 0.6, 0.8]))
    plant.AddJoint(RevoluteJoint(
        "j2", plant.AddFrame(_offset("upper_end", upper, [0.0, 0.0, -0.5])),
        lower.body_frame(), [1.0, 0.0, 0.0]))
    plant.AddFrame(_offset("tcp", lower, [0.02, 0.0, -0.6]))
    actuator = plant.AddJointActuator("m1", j1)
    if with_planar:
        from pydrake.multibody.tree import PlanarJoint
        extra = plant.AddRigidBody("extra", inertia)
        plant.AddJoint(PlanarJoint("planar", plant.world_frame(), extra.body_frame(),
                                   np.zeros(3)))
    plant.Finalize()
    actuator.set_default_rotor_inertia(rotor_inertia)
    actuator.set_default_gear_ratio(gear_ratio)
    return plant


def _offset(name, body, p):
    from pydrake.multibody.tree import FixedOffsetFrame
    return FixedOffsetFrame(name, body.body_frame(), RigidTransform(p))


def test_reflected_rotor_inertia_and_offset_frames_equal_drake():
    plant = pendulum(rotor_inertia=0.01, gear_ratio=12.0)
    chain = robot_model_jit.chain_model(plant, "tcp")
    assert chain is not None
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        compare(chain, drake_reference(plant, "tcp", q, v, 0.0), q, v, 0.0, False)
    assert chain.evaluate(np.zeros(2), np.zeros(2), 0.0, True, False)[3][0, 0] > 1.44


def test_plants_it_cannot_model_keep_drake_s_calls():
    plant = pendulum(0.0, 1.0, with_planar=True)
    assert robot_model_jit.chain_model(plant, "tcp") is None
    assert RobotModel(plant, float, "tcp")._chain is None


def test_robot_model_runs_the_compiled_path_and_agrees_with_its_drake_path(arm_plant):
    compiled = RobotModel(arm_plant, float, "tcp")
    drake = RobotModel(arm_plant, float, "tcp")
    drake._chain = None
    assert compiled._chain is not None
    rng = np.random.default_rng(4)
    x = rng.uniform(-1, 1, 14)
    a = compiled.kinematics(x, 0.4, dynamics=True, mass_rate=True)
    b = drake.kinematics(x, 0.4, dynamics=True, mass_rate=True)
    for name in ("R_WT", "p_WT", "J_WT", "M", "M_inv", "g", "Cv"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=TOL, err_msg=name)
    # The Drake path's Ṁq̇ is a one-sided difference (step 1e-6): within its truncation.
    np.testing.assert_allclose(a.Mdot_v, b.Mdot_v, atol=1e-5)
    assert compiled.kinematics(x).M is None  # only what was asked for
    compiled.set_payload_mass(1.2)  # kept for calls without payload_kg, like the context
    drake.set_payload_mass(1.2)
    np.testing.assert_allclose(compiled.kinematics(x, dynamics=True).g,
                               drake.kinematics(x, dynamics=True).g, atol=TOL)
