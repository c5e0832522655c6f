"""SAFE_STOP end to end, in the drinking task (ideal HMI), mid-lift with the full bottle: a
limp elbow (the arm goes limp, gravity compensated, and settles) and a frozen elbow encoder
(the arm holds on the monitor's model); each time the planner stops within 100 ms, the hand
keeps the bottle and the TCP stays inside the walls."""

import dataclasses

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario
from assistive_drake.hand import GraspState
from assistive_drake.hand.hand_driver import HandMode
from assistive_drake.hmi_config import HmiConfig, IdealHmi
from assistive_drake.safety import (ACTUATOR_FAILURE, SENSOR_FAILURE, FaultConfig,
                                    JointHealthParams)


def run_to_stop(kind, until):
    """The drinking task with the elbow's ``kind`` fault at 3.5 s (mid-lift), to ``until``:
    (built, context, initial context, [(t, arm q, arm v)] every 0.25 s from 4 s)."""
    s = load_scenario("drinking")
    s = dataclasses.replace(s, hmi=HmiConfig(ideal=IdealHmi()), health=JointHealthParams(),
                            faults=[FaultConfig(kind, joint=3, at=3.5)],
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    station = built.station
    context = built.create_context()
    initial = context.Clone()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(4.0)
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    samples = []
    while context.get_time() < until - 1e-9:
        simulator.AdvanceTo(context.get_time() + 0.25)
        samples.append((context.get_time(), plant.GetPositions(plant_context, station.arm),
                        plant.GetVelocities(plant_context, station.arm)))
    return built, context, initial, samples


def check_stopped(built, context, code, cause):
    """The monitor latched ``code`` on the elbow, the planner stopped once within 100 ms
    and stays stopped, commands nothing, and the hand keeps its grasp."""
    station, planner = built.station, built.parts["planner"]
    sc, pc = station.diagram.GetMyContextFromRoot(context), planner.GetMyContextFromRoot(context)
    assert station.output("arm.fault").Eval(sc)[0] == code
    assert station.output("arm.faulty_joint").Eval(sc)[0] == 3
    stop = [t for t in planner.transitions(pc) if t.target == "SAFE_STOP"]
    assert len(stop) == 1 and stop[0].source == "lift"
    assert stop[0].cause == f"sensor: {cause}"
    print(f"\n{cause} of the elbow at 3.50 s: SAFE_STOP at {stop[0].t:.2f} s")
    assert stop[0].t - 3.5 <= 0.1
    assert planner.mode(pc) == "SAFE_STOP"  # nothing leaves it without a reset
    assert planner.get_output_port_suggestion().Eval(pc)[0] == -2  # the user is told
    np.testing.assert_array_equal(planner.get_output_port_V_WT_commanded().Eval(pc),
                                  np.zeros(6))
    assert planner.get_output_port_hand_command().Eval(pc)[0] == float(HandMode.GRASP)
    assert station.output("hand.grasp_state").Eval(sc)[0] == float(GraspState.VALID)


@pytest.mark.slow
def test_a_limp_elbow_mid_lift_goes_limp_settles_and_keeps_the_bottle():
    built, context, initial, samples = run_to_stop("actuator_limp", 9.0)
    check_stopped(built, context, ACTUATOR_FAILURE, "actuator failure")
    # Gravity compensation with the soft hold: the swing of the falling forearm decays
    # (with g at the swinging q it grew; see SafeStateTorque).
    late = max(np.abs(v).max() for t, q, v in samples if t >= 8.0)
    print(f"largest joint rate 8-9 s: {late:.4f} rad/s")
    assert late < 0.02
    m = built.metrics(initial, context)
    assert not m["dropped"] and m["max_wall_penetration_m"] <= 0.01


@pytest.mark.slow
def test_a_frozen_elbow_encoder_mid_lift_holds_on_the_model_and_keeps_the_bottle():
    built, context, initial, samples = run_to_stop("encoder_freeze", 7.0)
    check_stopped(built, context, SENSOR_FAILURE, "sensor failure")
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    # The kernel controls with the monitor's estimate: the encoders, but the model's elbow,
    # which stays within 2 mrad of the true one (the encoder reads its frozen value).
    monitor = station.diagram.GetSubsystemByName("joint_health_monitor")
    estimated = monitor.get_output_port_estimated_state().Eval(
        monitor.GetMyContextFromRoot(context))
    encoder = station.output("arm.encoder_state").Eval(sc)
    others = [i for i in range(14) if i not in (3, 10)]
    np.testing.assert_array_equal(estimated[others], encoder[others])
    assert estimated[3] != encoder[3] and encoder[10] == 0.0
    print(f"elbow: model - true {1e3 * (estimated[3] - samples[-1][1][3]):+.2f} mrad")
    assert abs(estimated[3] - samples[-1][1][3]) < 2e-3
    # The arm holds: the true elbow moves less than 5 mrad from 4 s to 7 s.
    elbow = [q[3] for t, q, v in samples]
    print(f"elbow drift 4-7 s: {1e3 * (max(elbow) - min(elbow)):.2f} mrad")
    assert max(elbow) - min(elbow) < 5e-3
    m = built.metrics(initial, context)
    assert not m["dropped"] and m["max_wall_penetration_m"] <= 0.01
