"""CartesianImpedanceController: eq. (D2) by hand, limits, payload, and the linearised loop."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from assistive_drake.control import (CartesianImpedanceController,
                                     CartesianImpedanceController_, CartesianImpedanceParams)

from kernel_fixtures import REST_Q, pose_vector, robot_plant, tcp_pose

K_T, K_R, ZETA = 800.0, 40.0, 0.7


@pytest.fixture(scope="module")
def plant():
    return robot_plant()


def make(plant, **overrides):
    params = CartesianImpedanceParams(translational_stiffness=K_T, rotational_stiffness=K_R,
                                      damping_ratio=ZETA, **overrides)
    return CartesianImpedanceController(plant, params, REST_Q)


def evaluate(controller, q, v, X_desired, feedforward=None):
    ctx = controller.CreateDefaultContext()
    controller.get_input_port_estimated_state().FixValue(ctx, np.r_[q, v])
    controller.get_input_port_X_WT_desired().FixValue(ctx, pose_vector(X_desired))
    controller.get_input_port_feedforward_torque().FixValue(
        ctx, np.zeros(7) if feedforward is None else feedforward)
    return controller, ctx


def by_hand(plant, q, v, X_desired, payload=0.0):
    """τ = Jᵀ(K x̃ − D J v) + g(q), D_ii = 2ζ sqrt(K_ii Λ_ii) (no elbow term)."""
    X, ctx = tcp_pose(plant, q)
    plant.SetVelocities(ctx, v)
    plant.GetBodyByName("payload").SetMass(ctx, payload)
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV,
                                          plant.GetFrameByName("tcp"), np.zeros(3),
                                          plant.world_frame(), plant.world_frame())
    M = plant.CalcMassMatrix(ctx)
    Lambda = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
    K = np.r_[[K_R] * 3, [K_T] * 3]
    D = 2 * ZETA * np.sqrt(K * np.diag(Lambda))
    R_err = X_desired.rotation() @ X.rotation().inverse()
    aa = R_err.ToAngleAxis()
    error = np.r_[aa.angle() * aa.axis(), X_desired.translation() - X.translation()]
    return J.T @ (K * error - D * (J @ v)) - plant.CalcGravityGeneralizedForces(ctx)


def test_ports(plant):
    c = make(plant)
    assert c.get_input_port_estimated_state().get_name() == "estimated_state"
    assert c.get_input_port_estimated_state().size() == 14
    assert c.get_input_port_X_WT_desired().get_name() == "X_WT_desired"
    assert c.get_input_port_X_WT_desired().size() == 7
    assert c.get_input_port_feedforward_torque().get_name() == "feedforward_torque"
    assert c.get_output_port_actuation().get_name() == "actuation"
    assert c.get_output_port_actuation().size() == 7
    assert c.get_output_port_torque_limited().get_name() == "torque_limited"


@pytest.mark.parametrize("offset,rpy,v", [
    ([0.0, 0.0, 0.0], [0, 0, 0], np.zeros(7)),
    ([0.01, -0.02, 0.005], [0, 0, 0], np.zeros(7)),
    ([0.0, 0.0, 0.0], [0.1, -0.05, 0.08], np.zeros(7)),
    ([0.02, 0.0, -0.01], [0.0, 0.2, 0.0], np.array([0.1, -0.2, 0.05, 0.3, 0.0, -0.1, 0.2])),
])
def test_hand_computed_torque(plant, offset, rpy, v):
    """At the nominal posture the elbow term vanishes (f_e = 0 when v = 0; else checked
    separately), so the output is eq. (2) exactly."""
    c = make(plant, elbow_stiffness=0.0, elbow_damping=0.0)
    X, _ = tcp_pose(plant, REST_Q)
    X_d = RigidTransform(RotationMatrix(RollPitchYaw(rpy)) @ X.rotation(),
                         X.translation() + offset)
    c, ctx = evaluate(c, REST_Q, v, X_d)
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(ctx),
                               by_hand(plant, REST_Q, v, X_d), rtol=1e-9, atol=1e-9)


def test_rest_output_is_gravity(plant):
    X, ctx = tcp_pose(plant, REST_Q)
    c, cctx = evaluate(make(plant), REST_Q, np.zeros(7), X)
    np.testing.assert_allclose(c.get_output_port_actuation().Eval(cctx),
                               -plant.CalcGravityGeneralizedForces(ctx), atol=1e-9)
    assert c.get_output_port_torque_limited().Eval(cctx)[0] == 0.0


def test_elbow_term_is_in_the_null_space(plant):
    """The elbow term must not change the TCP wrench: J M⁻¹ (τ_with − τ_without) = 0."""
    q = REST_Q + np.array([0.1, -0.05, 0.2, 0.1, 0.0, 0.05, 0.0])
    X, ctx = tcp_pose(plant, q)
    with_elbow, c1 = evaluate(make(plant), q, np.zeros(7), X)
    without, c2 = evaluate(make(plant, elbow_stiffness=0.0, elbow_damping=0.0), q,
                           np.zeros(7), X)
    delta = (with_elbow.get_output_port_actuation().Eval(c1)
             - without.get_output_port_actuation().Eval(c2))
    assert np.linalg.norm(delta) > 1e-3  # the elbow is away from nominal: a real torque
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV,
                                          plant.GetFrameByName("tcp"), np.zeros(3),
                                          plant.world_frame(), plant.world_frame())
    np.testing.assert_allclose(J @ np.linalg.solve(plant.CalcMassMatrix(ctx), delta),
                               np.zeros(6), atol=1e-9)


def test_payload_parameter(plant):
    X, _ = tcp_pose(plant, REST_Q)
    c, ctx = evaluate(make(plant), REST_Q, np.zeros(7), X)
    u0 = c.get_output_port_actuation().Eval(ctx).copy()
    c.set_payload_mass(ctx, 0.55)
    u1 = c.get_output_port_actuation().Eval(ctx)
    np.testing.assert_allclose(u1, by_hand(plant, REST_Q, np.zeros(7), X, payload=0.55),
                               atol=1e-9)
    # 0.55 kg at the TCP: Jvᵀ (0, 0, m g) more holding torque.
    _, pctx = tcp_pose(plant, REST_Q)
    Jv = plant.CalcJacobianTranslationalVelocity(pctx, JacobianWrtVariable.kV,
                                                 plant.GetFrameByName("tcp"), np.zeros(3),
                                                 plant.world_frame(), plant.world_frame())
    np.testing.assert_allclose(u1 - u0, Jv.T @ [0, 0, 0.55 * 9.81], atol=1e-9)


def test_torque_limits_hold_and_are_flagged(plant):
    X, _ = tcp_pose(plant, REST_Q)
    far = RigidTransform(X.rotation(), X.translation() + [2.0, -3.0, 1.0])
    c, ctx = evaluate(make(plant), REST_Q, np.zeros(7), far, feedforward=np.full(7, 500.0))
    u = c.get_output_port_actuation().Eval(ctx)
    limits = np.array([320, 320, 176, 176, 110, 40, 40.0])
    assert np.all(np.abs(u) <= limits + 1e-12)
    assert np.any(np.isclose(np.abs(u), limits))
    assert c.get_output_port_torque_limited().Eval(ctx)[0] == 1.0


def test_bad_nominal(plant):
    with pytest.raises(ValueError, match="q_nominal must be 7 finite"):
        CartesianImpedanceController(plant, CartesianImpedanceParams(), [np.nan] * 7)


def test_autodiff(plant):
    c = make(plant)
    assert isinstance(c.ToAutoDiffXd(), CartesianImpedanceController_[AutoDiffXd])
    X, _ = tcp_pose(plant, REST_Q)
    c, ctx = evaluate(c, REST_Q, np.zeros(7), X)
    lin = Linearize(c, ctx, input_port_index=c.get_input_port_feedforward_torque().get_index(),
                    output_port_index=c.get_output_port_actuation().get_index())
    # du/d(feedforward) is the identity (below the limits).
    np.testing.assert_allclose(lin.D(), np.eye(7), atol=1e-9)
    lin = Linearize(c, ctx, input_port_index=c.get_input_port_estimated_state().get_index(),
                    output_port_index=c.get_output_port_actuation().get_index())
    assert lin.D().shape == (7, 14) and np.all(np.isfinite(lin.D()))


def test_linearised_closed_loop_matches_task_space_frequencies(plant):
    """Plant (continuous) + controller at rest: stable, and the six task-space natural
    frequencies are sqrt(eig(Λ⁻¹K)) within 10%, Λ computed here."""
    builder = DiagramBuilder()
    sim_plant = builder.AddSystem(robot_plant(time_step=0.0))
    X, ctx = tcp_pose(plant, REST_Q)
    c = builder.AddSystem(make(plant))
    desired = builder.AddSystem(ConstantVectorSource(pose_vector(X)))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(7)))
    builder.Connect(sim_plant.get_state_output_port(), c.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(), c.get_input_port_X_WT_desired())
    builder.Connect(zero.get_output_port(), c.get_input_port_feedforward_torque())
    builder.Connect(c.get_output_port_actuation(), sim_plant.get_actuation_input_port())
    diagram = builder.Build()
    dctx = diagram.CreateDefaultContext()
    sim_plant.SetPositions(sim_plant.GetMyMutableContextFromRoot(dctx), REST_Q)
    lin = Linearize(diagram, dctx, equilibrium_check_tolerance=1e-6)
    eig = np.linalg.eigvals(lin.A())
    assert np.all(eig.real < 0), eig
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV,
                                          plant.GetFrameByName("tcp"), np.zeros(3),
                                          plant.world_frame(), plant.world_frame())
    Lambda = np.linalg.inv(J @ np.linalg.inv(plant.CalcMassMatrix(ctx)) @ J.T)
    K = np.diag([K_R] * 3 + [K_T] * 3)
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(Lambda, K)).real))
    # Natural (undamped) frequencies of the linearised loop ẍ = −M⁻¹K_q x − M⁻¹D_q ẋ:
    # A = [[0, I], [−M⁻¹K_q, −M⁻¹D_q]]. (The damping makes some stiff modes overdamped, so
    # |λ| of complex pairs alone would not show all seven.)
    stiffness = -lin.A()[7:, :7]
    natural = np.sort(np.sqrt(np.abs(np.linalg.eigvals(stiffness))))
    assert len(natural) == 7  # six task-space modes and the null-space (elbow) mode
    for w in expected:
        nearest = natural[np.argmin(np.abs(natural - w))]
        assert abs(nearest - w) <= 0.10 * w, (w, natural)
    np.testing.assert_allclose(lin.A()[:7, :7], 0, atol=1e-9)
    np.testing.assert_allclose(lin.A()[:7, 7:], np.eye(7), atol=1e-9)
