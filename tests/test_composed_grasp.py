"""A grasp-and-lift diagram composed from the station and parts alone — no scenario module: the
public API is enough (issue 10). Station with the arm's control kernel and the hand cascade, a
scripted velocity source and hand command, the payload from the grasp check, logs, finish()."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.parsing import ModelDirectives
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from assistive_drake.control import (CartesianImpedanceParams, DesiredPoseIntegratorParams,
                                     VelocityProfileSource)
from assistive_drake.drivers import ArmDriver, ControlKernelParams, Drivers, HandDriver
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.hand import GraspPayload, GraspState, HandMode
from assistive_drake.grasp_placement import GraspPlacement, placement_poses, solve_arm_ik
from assistive_drake.parts import add_logs, finish
from assistive_drake.bottle import BOTTLE_FILL_MASS_KG
from assistive_drake.scenario import BottleConfig, Scenario
from assistive_drake.station import add_station

APPROACH_M, SPEED = 0.095, 0.25            # m, m/s
CLOSE_S, LIFT_S, LIFT_SPEED = 0.58, 0.98, 0.10
END_S = LIFT_S + 1.0 + 0.2                 # 10 cm up, then hold


def composed_scenario(fill="full") -> Scenario:
    directives = yaml_load_typed(schema=ModelDirectives, data="""
directives:
- add_directives:
    file: package://assistive_drake/grasp.dmd.yaml
""").directives
    kernel = ControlKernelParams(
        impedance=CartesianImpedanceParams(translational_stiffness=1500.0,
                                           rotational_stiffness=100.0, damping_ratio=0.7),
        integrator=DesiredPoseIntegratorParams(speed_limit=0.25))
    return Scenario(name="composed_grasp", directives=directives,
                    plant_config=MultibodyPlantConfig(time_step=0.001,
                                                      discrete_contact_approximation="sap",
                                                      contact_model="point"),
                    drivers=Drivers(arm=ArmDriver(model_instance="arm7", kernel=kernel),
                                    hand=HandDriver(model_instance="hand5",
                                                    cascade=HandCascadeParams())),
                    bottle=BottleConfig(model_instance="bottle", fill=fill))


def compose(fill="full"):
    """(built diagram, the arm's start posture): station + script + payload + logs."""
    scenario = composed_scenario(fill)
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    _, start, approach = placement_poses(station, GraspPlacement(), APPROACH_M)
    q_start = solve_arm_ik(station, start)
    v_in = np.r_[np.zeros(3), SPEED * approach]
    v_up = np.r_[np.zeros(5), LIFT_SPEED]
    arm = builder.AddNamedSystem("arm_script", VelocityProfileSource(
        [0.0, APPROACH_M / SPEED, LIFT_S, LIFT_S + 1.0], [v_in, np.zeros(6), v_up, np.zeros(6)],
        hold=1e-3))
    hand = builder.AddNamedSystem("hand_script", TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold(
            [0.0, CLOSE_S, 1e6], np.array([[HandMode.OPEN, HandMode.GRASP, HandMode.GRASP],
                                           [0.0, 2.0, 2.0]], dtype=float))))
    payload = builder.AddNamedSystem("payload", GraspPayload(BOTTLE_FILL_MASS_KG[fill]))
    builder.Connect(arm.get_output_port_V_WT_commanded(), station.input("arm.V_WT_commanded"))
    builder.Connect(hand.get_output_port(), station.input("hand.command"))
    builder.Connect(hand.get_output_port(), payload.get_input_port_hand_command())
    builder.Connect(station.output("hand.grasp_state"), payload.get_input_port_grasp_state())
    builder.Connect(payload.get_output_port_payload_kg(), station.input("arm.payload_kg"))
    logs = add_logs(builder, {"state": station.output("state"),
                              "grasp_state": station.output("hand.grasp_state"),
                              "collision": station.output("arm.collision")}, period=0.01)
    built = finish(builder, station, logs=logs, start_positions=q_start,
                   parts={"arm_script": arm, "hand_script": hand, "payload": payload})
    return built


@pytest.mark.slow
def test_composed_diagram_grasps_and_lifts_the_full_bottle():
    built = compose("full")
    station, plant = built.station, built.station.plant
    context = built.create_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, station.arm, built.start_positions)
    (b,) = plant.GetBodyIndices(station.bottle)
    bottle = plant.get_body(b)
    z0 = bottle.EvalPoseInWorld(plant_context).translation()[2]
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(END_S)
    log = built.logs.read(context)
    assert GraspState(int(log.at(LIFT_S)["grasp_state"][0])) == GraspState.VALID
    assert GraspState(int(log.at(END_S)["grasp_state"][0])) == GraspState.VALID
    lifted = bottle.EvalPoseInWorld(plant.GetMyContextFromRoot(context)).translation()[2] - z0
    assert 0.095 < lifted < 0.105, lifted
    assert np.all(log.trace("collision")[0] == 0)  # default thresholds, no false contact


def test_composing_needs_no_scenario_module():
    """Building the composed diagram imports nothing from assistive_drake.scenarios."""
    code = ("import sys; sys.path.insert(0, %r); import test_composed_grasp as t; t.compose(); "
            "bad = [m for m in sys.modules if m.startswith('assistive_drake.scenarios')]; "
            "assert not bad, bad; print('ok')" % str(Path(__file__).parent))
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0 and result.stdout.strip().endswith("ok"), result.stderr[-2000:]
