"""JointHoldController: gravity compensation + joint PD, on a pendulum and on the arm."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, RotationalInertia, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize

from assistive_drake.control import JointHoldController, JointHoldController_

M, L, G = 1.5, 0.4, 9.81


def point_mass(mass, p_BoBcm):
    return SpatialInertia.MakeFromCentralInertia(mass, p_BoBcm, RotationalInertia(0, 0, 0))


def pendulum(time_step=0.0):
    """A point mass M at distance L from a revolute joint about y; q = 0 hangs down."""
    plant = MultibodyPlant(time_step=time_step)
    body = plant.AddRigidBody("bob", point_mass(M, [0, 0, -L]))
    joint = plant.AddJoint(RevoluteJoint("pivot", plant.world_frame(), body.body_frame(),
                                         [0, 1, 0]))
    plant.AddJointActuator("pivot_motor", joint)
    plant.Finalize()
    return plant


def test_ports():
    c = JointHoldController(pendulum(), [0.0], [0.0], [0.0])
    assert c.get_input_port_estimated_state().get_name() == "estimated_state"
    assert c.get_input_port_estimated_state().size() == 2
    assert c.get_output_port_actuation().get_name() == "actuation"
    assert c.get_output_port_actuation().size() == 1


@pytest.mark.parametrize("q,v", [(0.0, 0.0), (0.7, 0.0), (-1.2, 0.3), (2.0, -1.0)])
def test_hand_computed_torque(q, v):
    kp, kd, q0 = 3.0, 0.5, 0.2
    c = JointHoldController(pendulum(), [kp], [kd], [q0])
    ctx = c.CreateDefaultContext()
    c.get_input_port_estimated_state().FixValue(ctx, [q, v])
    u = c.get_output_port_actuation().Eval(ctx)
    # Gravity torque holding a point mass at angle q from hanging: M g L sin(q).
    expected = M * G * L * np.sin(q) + kp * (q0 - q) - kd * v
    np.testing.assert_allclose(u, [expected], atol=1e-12)


def test_bad_arguments():
    with pytest.raises(ValueError, match="kp must be 1 finite"):
        JointHoldController(pendulum(), [np.nan], [0.0], [0.0])
    with pytest.raises(ValueError, match=">= 0"):
        JointHoldController(pendulum(), [1.0], [-1.0], [0.0])
    underactuated = MultibodyPlant(time_step=0.0)
    b = underactuated.AddRigidBody("b", point_mass(1.0, [0, 0, -1]))
    underactuated.AddJoint(RevoluteJoint("j", underactuated.world_frame(), b.body_frame(),
                                         [0, 1, 0]))
    underactuated.Finalize()
    with pytest.raises(ValueError, match="fully actuated"):
        JointHoldController(underactuated, [1.0], [1.0], [0.0])


def test_autodiff_and_linearize():
    kp, kd, q0 = 3.0, 0.5, 0.0
    c = JointHoldController(pendulum(), [kp], [kd], [q0])
    assert isinstance(c.ToAutoDiffXd(), JointHoldController_[AutoDiffXd])
    ctx = c.CreateDefaultContext()
    c.get_input_port_estimated_state().FixValue(ctx, [0.3, 0.0])
    lin = Linearize(c, ctx)
    # du/dq = M g L cos(q) - kp,  du/dv = -kd.
    np.testing.assert_allclose(lin.D(), [[M * G * L * np.cos(0.3) - kp, -kd]], atol=1e-10)


def test_closed_loop_pendulum_is_held_and_linearly_stable():
    builder = DiagramBuilder()
    plant = builder.AddSystem(pendulum())
    kp, kd, q0 = 2.0, 0.8, 1.0
    c = builder.AddSystem(JointHoldController(pendulum(), [kp], [kd], [q0]))
    builder.Connect(plant.get_state_output_port(), c.get_input_port_estimated_state())
    builder.Connect(c.get_output_port_actuation(), plant.get_actuation_input_port())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), [0.4])
    Simulator(diagram, ctx).AdvanceTo(10.0)
    q = plant.GetPositions(plant.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(q, [q0], atol=1e-3)  # gravity is cancelled: PD settles on q0
    # Linearised at q0: I q'' = -kp q - kd q', I = M L^2.
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), [q0, 0.0])
    lin = Linearize(diagram, ctx)
    eig = np.linalg.eigvals(lin.A())
    expected = np.roots([M * L**2, kd, kp])
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(expected), atol=1e-6)
    assert np.all(eig.real < 0)


def test_holds_the_arm_of_the_drinking_scene(scene):
    from assistive_drake.build import build_diagram
    from assistive_drake.simulate import simulate
    built = build_diagram(scene)
    m = simulate(built, 1.0, progress=False, record=False).metrics
    assert m["arm_joint_drift_max_rad"] < 2e-3
    assert m["tcp_drift_m"] < 2e-3
