"""The hand rig of the hand tests: hand5 on a fixed mount, a fixed 7.2 cm bottle, and the
station's hand cascade driver (driver, cascade, drive, torque sensor, grasp check)."""

import dataclasses
import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.parsing import ModelDirectives
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.drivers import Drivers, HandDriver
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.hand import FINGERS, GraspState, HandMode
from assistive_drake.scenario import BottleConfig, Scenario
from assistive_drake.station import add_station

_DIRECTIVES = """
directives:
- add_model:
    name: hand5
    file: package://assistive_drake/hand5.sdf
- add_frame:
    name: palm_mount
    X_PF:
      base_frame: world
      translation: [0.0, 0.0, 0.5]
      rotation: !Rpy {deg: [0.0, -90.0, 0.0]}   # palm x (stacking) up, as in the side grasp
- add_weld:
    parent: palm_mount
    child: hand5::palm_link
"""

_BOTTLE = """
- add_model:
    name: bottle
    file: package://assistive_drake/bottle.sdf
- add_frame:
    name: bottle_mount
    X_PF:
      base_frame: hand5::tcp
      translation: [{x}, {y}, {z}]
      rotation: !Rpy {{deg: [0.0, 90.0, 0.0]}}   # bottle axis along the palm's x
- add_weld:
    parent: bottle_mount
    child: bottle::bottle_link
"""


def hand_scenario(bottle_offset=None, contact_model="point", cascade=None,
                  seed=0) -> Scenario:
    """hand5 on a fixed mount, driven by the hand cascade (``cascade``: its
    HandCascadeParams); with ``bottle_offset`` (x, y, z of the bottle's centre from the tcp,
    palm frame) a bottle welded there, its axis along the stacking direction."""
    text = _DIRECTIVES
    if bottle_offset is not None:
        x, y, z = bottle_offset
        text += _BOTTLE.format(x=x - 0.10, y=y, z=z)  # bottle origin: bottom centre
    directives = yaml_load_typed(schema=ModelDirectives, data=text).directives
    scenario = Scenario(name="hand_rig", directives=directives,
                        plant_config=MultibodyPlantConfig(
                            time_step=0.001, discrete_contact_approximation="sap",
                            contact_model=contact_model),
                        drivers=Drivers(hand=HandDriver(
                            model_instance="hand5",
                            cascade=cascade or HandCascadeParams())),
                        bottle=BottleConfig(model_instance="bottle" if bottle_offset is not None
                                            else "no_bottle"))
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation,
                                                                         seed=seed))


def hand_rig(bottle_offset=None, command=(HandMode.GRASP, 2.0), cascade=None, seed=0):
    """(diagram, station, hand systems by name) with a constant hand command."""
    builder = DiagramBuilder()
    station = add_station(builder, hand_scenario(bottle_offset, cascade=cascade, seed=seed))
    source = builder.AddNamedSystem("hand_command",
                                    ConstantVectorSource([float(command[0]), command[1]]))
    builder.Connect(source.get_output_port(), station.input("hand.command"))
    return builder.Build(), station, station.drivers["hand"].systems


def settle(diagram, duration=0.6):
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    return simulator.get_context()


def read(diagram, station, hand, context):
    """(hand q, measured torque, grasp state, f_ext (5 × 3))."""
    plant = station.plant
    q = plant.GetPositions(plant.GetMyContextFromRoot(context), station.hand)
    sc = station.diagram.GetMyContextFromRoot(context)
    tau = station.output("hand.measured_torque").Eval(sc)
    state = GraspState(int(round(station.output("hand.grasp_state").Eval(sc)[0])))
    f = station.output("hand.contact_force").Eval(sc).reshape(len(FINGERS), 3)
    return q, tau, state, f


def test_rig_places_the_bottle_on_the_tcp():
    diagram, station, _ = hand_rig((0.0, 0.0, 0.0))
    plant = station.plant
    context = plant.CreateDefaultContext()
    X_WT = plant.GetFrameByName("tcp", station.hand).CalcPoseInWorld(context)
    X_WC = plant.GetFrameByName("center", station.bottle).CalcPoseInWorld(context)
    X_TC = X_WT.inverse() @ X_WC
    np.testing.assert_allclose(X_TC.translation(), 0.0, atol=1e-12)
    # The bottle's axis is the palm's x axis, which points up.
    np.testing.assert_allclose(X_TC.rotation().matrix()[:, 2], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(X_WT.rotation().matrix()[:, 0], [0, 0, 1], atol=1e-12)


@pytest.mark.parametrize("offset,expected", [
    (None, GraspState.NO_CONTACT),
    ((0.0, 0.0, 0.12), GraspState.NO_CONTACT),   # beyond the fingertips
    ((0.0, 0.0, 0.07), GraspState.PUSHED_OUT),   # fingertips on its near side
])
def test_rig_situations(offset, expected):
    diagram, station, hand = hand_rig(offset)
    _, _, state, _ = read(diagram, station, hand, settle(diagram))
    assert state == expected


def test_a_bottle_glued_at_the_tcp_is_held_but_rests_off_the_plan():
    """With the bottle welded in place the fingers cannot slide into the planned (frictionless)
    rest posture: friction holds them near first touch, so every finger presses but its force
    turns ≈ 17° from f_fd. (On the free bottle of the grasp scenario the bottle settles and the
    angles stay below 5°: tests/scenarios/test_grasp_scenario.py.)"""
    diagram, station, hand = hand_rig((0.0, 0.0, 0.0))
    q, _, state, f = read(diagram, station, hand, settle(diagram))
    assert np.all(np.linalg.norm(f, axis=1) > HandCascadeParams().check.contact_force)
    assert state not in (GraspState.NO_CONTACT, GraspState.PUSHED_OUT)
