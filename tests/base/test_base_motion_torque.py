"""BaseMotionTorque: the arm's torque for its base's motion, against a per-body Newton–Euler
reference (each link's mass and inertia in the accelerating, turning base frame)."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from assistive_drake import load_scenario
from assistive_drake.base import BASE_STATE_SIZE, BaseMotionTorque, BaseMotionTorque_
from assistive_drake.station import add_station
from assistive_drake.robot_plant import make_robot_plant

Q = np.array([0.264, 1.084, 0.637, -1.885, -0.182, -1.051, 2.572])
H = 0.001


@pytest.fixture(scope="module")
def plants():
    station = add_station(DiagramBuilder(), load_scenario("reach"))
    return (make_robot_plant(station, hand_joints=False, payload_frame="tcp"),
            make_robot_plant(station, hand_joints=False, payload_frame="tcp",
                             planar_base=True))


def evaluate(system, q, v_arm, theta, v_world, a_world, payload=None):
    """τ_B with the base at yaw θ, its world velocity v_world = [ẋ, ẏ, θ̇] and the
    previous step's velocity v_world − a_world·h (so the difference is a_world)."""
    context = system.CreateDefaultContext()
    base = np.zeros(BASE_STATE_SIZE)
    base[2], base[5:8] = theta, v_world
    system.get_input_port_arm_state().FixValue(context, np.concatenate([q, v_arm]))
    system.get_input_port_base_state().FixValue(context, base)
    if payload is not None:
        system.get_input_port_payload_kg().FixValue(context, [payload])
    context.SetDiscreteState(np.asarray(v_world) - np.asarray(a_world) * H)
    return system.get_output_port_torque().Eval(context)


def newton_euler(plant, q, a, alpha, omega, payload=0.0):
    """Σ_links J_v,comᵀ m (a + α×r + ω×(ω×r)) + J_ωᵀ (I α + ω×(I ω)) in the base frame, the
    arm at rest relative to the base (a, α, ω: the base's, in its own frame)."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    if payload:
        plant.GetBodyByName("payload").SetMass(context, payload)
    world = plant.world_frame()
    z = np.array([0.0, 0.0, 1.0])
    tau = np.zeros(plant.num_velocities())
    for index in plant.GetBodyIndices(plant.GetModelInstanceByName("arm7")) + \
            plant.GetBodyIndices(plant.GetModelInstanceByName("hand5")):
        body = plant.get_body(index)
        M = body.CalcSpatialInertiaInBodyFrame(context)
        if M.get_mass() == 0.0:
            continue
        X = body.EvalPoseInWorld(context)
        p_com = X.rotation().matrix() @ M.get_com()
        r = X.translation() + p_com
        I = (M.Shift(M.get_com()).ReExpress(X.rotation()).CalcRotationalInertia()
             .CopyToFullMatrix3())
        f = M.get_mass() * (a + np.cross(alpha * z, r)
                            + np.cross(omega * z, np.cross(omega * z, r)))
        moment = I @ (alpha * z) + np.cross(omega * z, I @ (omega * z))
        Jv = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, body.body_frame(), M.get_com(), world, world)
        Jw = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, body.body_frame(), M.get_com(), world, world)[:3]
        tau += Jv.T @ f + Jw.T @ moment
    return tau


def test_ports(plants):
    system = BaseMotionTorque(plants[1], H)
    assert [system.get_input_port(i).get_name() for i in range(system.num_input_ports())] \
        == ["arm_state", "base_state", "payload_kg"]
    assert system.get_output_port(0).get_name() == "torque"
    assert system.get_output_port_torque().size() == 7


def test_base_at_rest_needs_nothing(plants):
    system = BaseMotionTorque(plants[1], H)
    tau = evaluate(system, Q, np.array([0.3, -0.2, 0.1, 0.4, 0.0, -0.3, 0.2]), 0.7,
                   np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(tau, 0.0, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.9])
def test_linear_acceleration_is_m_J_com_a(plants, theta):
    """A braking base (world acceleration a_W, base at yaw θ) asks m J_comᵀ Rᵀa_W."""
    fixed, planar = plants
    a_world = np.array([0.3, -0.2, 0.0])
    tau = evaluate(BaseMotionTorque(planar, H), Q, np.zeros(7), theta, np.zeros(3), a_world)
    c, s = np.cos(theta), np.sin(theta)
    a_base = np.array([c * a_world[0] + s * a_world[1], -s * a_world[0] + c * a_world[1], 0.0])
    context = fixed.CreateDefaultContext()
    fixed.SetPositions(context, Q)
    J_com = fixed.CalcJacobianCenterOfMassTranslationalVelocity(
        context, JacobianWrtVariable.kV, fixed.world_frame(), fixed.world_frame())
    np.testing.assert_allclose(tau, fixed.CalcTotalMass(context) * J_com.T @ a_base,
                               atol=1e-10)
    assert np.max(np.abs(tau)) > 0.5  # a real load: the test can fail


@pytest.mark.parametrize("payload", [0.0, 0.55])
def test_turning_and_accelerating_base_against_newton_euler(plants, payload):
    """Yaw rate ω, yaw acceleration α and linear acceleration together (the arm at rest
    relative to the base): the Euler, centrifugal and linear terms of every link and of a
    held payload, to 1e-9."""
    fixed, planar = plants
    theta, omega, alpha = 0.4, 0.6, -0.8
    a_base = np.array([0.25, 0.1, 0.0])
    c, s = np.cos(theta), np.sin(theta)
    a_world = np.array([c * a_base[0] - s * a_base[1], s * a_base[0] + c * a_base[1], alpha])
    tau = evaluate(BaseMotionTorque(planar, H), Q, np.zeros(7), theta,
                   np.array([0.0, 0.0, omega]), a_world, payload=payload)
    # The base's own linear velocity changes nothing (a uniform translation).
    moving = evaluate(BaseMotionTorque(planar, H), Q, np.zeros(7), theta,
                      np.array([0.4, -0.3, omega]), a_world, payload=payload)
    reference = newton_euler(fixed, Q, a_base, alpha, omega, payload)
    np.testing.assert_allclose(tau, reference, atol=1e-9)
    np.testing.assert_allclose(moving, reference, atol=1e-9)
    assert abs(tau[0]) > 0.5  # the shoulder's yaw joint feels the Euler torque


def test_autodiff_instance_agrees(plants):
    system = BaseMotionTorque_[AutoDiffXd](plants[1], H)
    float_system = BaseMotionTorque(plants[1], H)
    v_arm = np.array([0.1, 0.2, -0.1, 0.0, 0.3, 0.0, 0.1])
    v_world, a_world = np.array([0.2, 0.1, 0.5]), np.array([0.3, 0.0, 0.4])
    expected = evaluate(float_system, Q, v_arm, 0.2, v_world, a_world)
    context = system.CreateDefaultContext()
    base = np.zeros(BASE_STATE_SIZE)
    base[2], base[5:8] = 0.2, v_world
    system.get_input_port_arm_state().FixValue(
        context, np.array([AutoDiffXd(x) for x in np.concatenate([Q, v_arm])]))
    system.get_input_port_base_state().FixValue(context, [AutoDiffXd(x) for x in base])
    context.SetDiscreteState([AutoDiffXd(x) for x in v_world - a_world * H])
    got = [x.value() for x in system.get_output_port_torque().Eval(context)]
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_bad_arguments(plants):
    with pytest.raises(ValueError, match="period must be > 0"):
        BaseMotionTorque(plants[1], 0.0)
    with pytest.raises(RuntimeError, match="moving_base"):
        BaseMotionTorque(plants[0], H)  # no planar joint


@pytest.mark.parametrize("fused", [True, False])
def test_the_arm_driver_adds_it_when_the_arm_rides_on_the_base(fused):
    """In the fetch station (arm7 on the mobile base) the arm driver feeds the torque to the
    kernel, or to the modular impedance and observer; without a base there is none."""
    from assistive_drake.station import make_station
    import dataclasses
    scenario = load_scenario("fetch")
    kernel = dataclasses.replace(scenario.drivers.arm.kernel, fused=fused)
    scenario = dataclasses.replace(scenario, drivers=dataclasses.replace(
        scenario.drivers, arm=dataclasses.replace(scenario.drivers.arm, kernel=kernel)))
    station = make_station(scenario)
    torque = station.system("base_motion_torque")
    fed = {(system.get_name(), system.get_input_port(i).get_name())
           for (system, i), (source, _) in station.diagram.connection_map().items()
           if source is torque}
    expected = ({("arm_control_kernel", "base_motion_torque")} if fused else
                {("cartesian_impedance", "base_motion_torque"),
                 ("momentum_observer", "base_motion_torque")})
    assert fed == expected
    assert not make_station(load_scenario("reach")).diagram.HasSubsystemNamed(
        "base_motion_torque")
