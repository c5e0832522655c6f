"""VirtualEnvironment: wall forces at known penetrations (D4), torques (D3), feedback flags."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.primitives import Linearize

from assistive_drake.control import (VirtualEnvironment, VirtualEnvironment_,
                                     VirtualEnvironmentParams)
from assistive_drake.validation import ScenarioError

from kernel_fixtures import REST_Q, robot_plant, tcp_pose

K, D = 30000.0, 400.0


@pytest.fixture(scope="module")
def plant():
    return robot_plant()


@pytest.fixture(scope="module")
def tcp(plant):
    X, ctx = tcp_pose(plant, REST_Q)
    Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                 plant.GetFrameByName("tcp"), np.zeros(3),
                                                 plant.world_frame(), plant.world_frame())
    return X.translation(), Jv


def roomy(p, **overrides):
    """Walls far from the TCP at p, then the overrides."""
    params = dict(box_min=list(p - 1.0), box_max=list(p + 1.0), box_stiffness=K,
                  box_damping=D, table_stiffness=K, table_damping=D, head_stiffness=K,
                  head_damping=D)
    params.update(overrides)
    return VirtualEnvironmentParams(**params)


def outputs(plant, params, v=np.zeros(7)):
    ve = VirtualEnvironment(plant, params)
    ctx = ve.CreateDefaultContext()
    ve.get_input_port_estimated_state().FixValue(ctx, np.r_[REST_Q, v])
    return (ve, ve.get_output_port_wall_wrench().Eval(ctx),
            ve.get_output_port_wall_torque().Eval(ctx),
            ve.get_output_port_active_walls().Eval(ctx))


def test_ports(plant):
    ve = VirtualEnvironment(plant, VirtualEnvironmentParams(table_z=0.7,
                                                            head_center=[1, 0, 1.2]))
    assert ve.get_input_port_estimated_state().get_name() == "estimated_state"
    assert ve.get_output_port_wall_wrench().get_name() == "wall_wrench"
    assert ve.get_output_port_wall_wrench().size() == 6
    assert ve.get_output_port_wall_torque().get_name() == "wall_torque"
    assert ve.get_output_port_wall_torque().size() == 7
    assert ve.get_output_port_active_walls().get_name() == "active_walls"
    assert [w.name for w in ve.walls] == ["box_x_min", "box_x_max", "box_y_min", "box_y_max",
                                          "box_z_min", "box_z_max", "table", "head"]


def test_inside_no_force(plant, tcp):
    p, _ = tcp
    _, wrench, torque, active = outputs(plant, roomy(p, table_z=p[2] - 0.1))
    np.testing.assert_array_equal(wrench, np.zeros(6))
    np.testing.assert_array_equal(torque, np.zeros(7))
    np.testing.assert_array_equal(active, np.zeros(7))


def test_table_wall_at_known_penetration(plant, tcp):
    """TCP 1 cm below the table wall, at rest: f = K·0.01 up; τ = Jvᵀ f."""
    p, Jv = tcp
    _, wrench, torque, active = outputs(plant, roomy(p, table_z=p[2] + 0.01))
    np.testing.assert_allclose(wrench, [0, 0, 0, 0, 0, K * 0.01], atol=1e-9)
    np.testing.assert_allclose(torque, Jv.T @ [0, 0, K * 0.01], atol=1e-9)
    np.testing.assert_array_equal(active, [0, 0, 0, 0, 0, 0, 1])


def test_damping_into_and_out_of_the_wall(plant, tcp):
    p, Jv = tcp
    v = np.linalg.pinv(Jv) @ np.array([0.0, 0.0, -0.1])  # TCP moving down, into the wall
    _, wrench, _, _ = outputs(plant, roomy(p, table_z=p[2] + 0.01), v)
    np.testing.assert_allclose(wrench[3:], [0, 0, K * 0.01 + D * 0.1], atol=1e-6)
    # Leaving fast (ẋ·n = 1 m/s > Kδ/D = 0.75 m/s): unilateral, the wall never pulls.
    v_out = np.linalg.pinv(Jv) @ np.array([0.0, 0.0, 1.0])
    _, wrench, _, active = outputs(plant, roomy(p, table_z=p[2] + 0.01), v_out)
    np.testing.assert_allclose(wrench, np.zeros(6), atol=1e-9)
    assert active[6] == 1  # still penetrating: still reported


def test_box_walls_on_each_side(plant, tcp):
    p, _ = tcp
    for axis in range(3):
        for side, sign in (("min", 1.0), ("max", -1.0)):
            lo, hi = list(p - 1.0), list(p + 1.0)
            if side == "min":
                lo[axis] = p[axis] + 0.004
            else:
                hi[axis] = p[axis] - 0.004
            _, wrench, _, active = outputs(plant, roomy(p, box_min=lo, box_max=hi))
            expected = np.zeros(3)
            expected[axis] = sign * K * 0.004
            np.testing.assert_allclose(wrench[3:], expected, atol=1e-6)
            assert active.sum() == 1


def test_head_sphere(plant, tcp):
    """TCP 2 cm inside a 20 cm keep-out sphere: pushed radially out with K·0.02."""
    p, _ = tcp
    direction = np.array([0.6, 0.0, 0.8])
    center = p - 0.18 * direction
    _, wrench, _, active = outputs(plant, roomy(p, head_center=list(center), head_radius=0.2))
    np.testing.assert_allclose(wrench[3:], K * 0.02 * direction, atol=1e-6)
    assert active[-1] == 1


def test_forces_add_in_a_corner(plant, tcp):
    p, _ = tcp
    lo = list(p - 1.0)
    lo[0] = p[0] + 0.002
    _, wrench, _, active = outputs(plant, roomy(p, box_min=lo, table_z=p[2] + 0.003))
    np.testing.assert_allclose(wrench[3:], [K * 0.002, 0, K * 0.003], atol=1e-6)
    assert active.sum() == 2


def test_autodiff_and_linearize(plant, tcp):
    p, Jv = tcp
    ve = VirtualEnvironment(plant, roomy(p, table_z=p[2] + 0.01))
    assert isinstance(ve.ToAutoDiffXd(), VirtualEnvironment_[AutoDiffXd])
    ctx = ve.CreateDefaultContext()
    ve.get_input_port_estimated_state().FixValue(ctx, np.r_[REST_Q, np.zeros(7)])
    lin = Linearize(ve, ctx, output_port_index=ve.get_output_port_wall_wrench().get_index())
    # ∂f_z/∂q̇ = −D (n·Jv) = −D Jv_z; ∂f_z/∂q = −K Jv_z (p_z rises → less penetration).
    np.testing.assert_allclose(lin.D()[5, 7:], -D * Jv[2], atol=1e-6)
    np.testing.assert_allclose(lin.D()[5, :7], -K * Jv[2], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("overrides,fragment", [
    (dict(box_min=[0, 0, 1], box_max=[1, 1, 0.5]), "box_min < box_max"),
    (dict(box_min=[0, 0]), "box_min: expected 3 numbers"),
    (dict(head_center=[0, 0, 1], head_radius=0.0), "head_radius: expected a finite number > 0"),
    (dict(box_stiffness=-1.0), "box_stiffness: expected a finite number >= 0"),
    (dict(table_z=float("nan")), "table_z: expected a finite number"),
])
def test_bad_params(overrides, fragment):
    with pytest.raises(ScenarioError, match=fragment):
        VirtualEnvironmentParams(**overrides).check("file.yaml", "kernel.walls")
