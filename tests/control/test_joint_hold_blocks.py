"""The joint hold law in Drake's C++ blocks equals JointHoldController (the LeafSystem)."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from assistive_drake import load_scenario
from assistive_drake.control import JointHoldController
from assistive_drake.control.joint_hold_blocks import add_joint_hold_blocks
from assistive_drake.robot_plant import make_robot_plant
from assistive_drake.station import make_station


@pytest.fixture(scope="module")
def robot():
    """The arm + hand controller plant of the reach scenario (22 joints, a payload body)."""
    return make_robot_plant(make_station(load_scenario("reach")))


def test_blocks_equal_the_leaf_system_on_random_states(robot):
    rng = np.random.default_rng(0)
    n = robot.num_positions()
    kp, kd, q0 = rng.uniform(0, 2, n), rng.uniform(0, 0.1, n), rng.uniform(-1, 1, n)
    leaf = JointHoldController(robot, kp, kd, q0)
    builder = DiagramBuilder()
    blocks = add_joint_hold_blocks(builder, robot, kp, kd, q0)
    builder.ExportInput(blocks.estimated_state, "estimated_state")
    builder.ExportOutput(blocks.actuation, "actuation")
    diagram = builder.Build()
    ctx, leaf_ctx = diagram.CreateDefaultContext(), leaf.CreateDefaultContext()
    for _ in range(20):
        x = np.r_[rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)]
        diagram.get_input_port(0).FixValue(ctx, x)
        leaf.get_input_port_estimated_state().FixValue(leaf_ctx, x)
        expected = leaf.get_output_port_actuation().Eval(leaf_ctx)
        np.testing.assert_allclose(diagram.get_output_port(0).Eval(ctx), expected,
                                   atol=1e-9, rtol=0)
        assert np.linalg.norm(expected) > 1.0                  # gravity and PD both act


def test_bad_gains_give_a_clear_error(robot):
    n = robot.num_positions()
    with pytest.raises(ValueError, match="kp must be"):
        add_joint_hold_blocks(DiagramBuilder(), robot, np.full(n, np.nan), np.zeros(n),
                              np.zeros(n))


def test_the_hand_hold_driver_runs_either_loop():
    import dataclasses

    from assistive_drake import build_diagram, simulate
    base = load_scenario("reach")
    finals = []
    for loop in ("python", "blocks"):
        hold = dataclasses.replace(base.drivers.hand.hold, loop=loop)
        s = dataclasses.replace(base, drivers=dataclasses.replace(
            base.drivers, hand=dataclasses.replace(base.drivers.hand, hold=hold)))
        built = build_diagram(s)
        graph = built.diagram.GetGraphvizString(max_depth=3)
        assert ("hand_hold_gravity" in graph) == (loop == "blocks")
        result = simulate(built, 0.3, progress=False, record=False)
        plant = built.station.plant
        finals.append(plant.GetPositions(plant.GetMyContextFromRoot(
            result.simulator.get_context())))
    np.testing.assert_allclose(finals[0], finals[1], atol=1e-9)


def test_the_diagram_owns_the_controller_plant():
    """_PlantOwner keeps the plant alive once the caller drops it (InverseDynamics only points
    at it; without the owner this evaluation read freed memory)."""
    import gc

    from assistive_drake.control.joint_hold_blocks import _PlantOwner

    def build():
        plant = make_robot_plant(make_station(load_scenario("reach")))
        n = plant.num_positions()
        builder = DiagramBuilder()
        blocks = add_joint_hold_blocks(builder, plant, np.zeros(n), np.zeros(n), np.zeros(n))
        builder.ExportInput(blocks.estimated_state, "estimated_state")
        builder.ExportOutput(blocks.actuation, "actuation")
        return builder.Build(), n
    diagram, n = build()
    gc.collect()
    owner = diagram.GetSubsystemByName("joint_hold_model")
    assert isinstance(owner, _PlantOwner) and owner.plant.num_positions() == n
    assert owner.num_input_ports() == owner.num_output_ports() == 0
    context = diagram.CreateDefaultContext()
    diagram.get_input_port(0).FixValue(context, np.zeros(2 * n))
    assert np.all(np.isfinite(diagram.get_output_port(0).Eval(context)))
