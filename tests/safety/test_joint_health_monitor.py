"""The joint health monitor in the station (``health:``): its ports, no false alarm over the
whole reach scenario (free motion, the wall, the table contact), and a limp shoulder or elbow
identified as an actuator failure of that joint within 100 ms, a frozen encoder
as a sensor failure within 100 ms."""

import dataclasses

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario
from assistive_drake.safety import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE,
                                    FaultConfig, JointHealthMonitor,
                                    JointHealthParams)
from assistive_drake.robot_plant import make_robot_plant
from assistive_drake.station import make_station


def with_health(faults=()):
    s = load_scenario("reach")
    return dataclasses.replace(s, health=JointHealthParams(), faults=list(faults),
                               recording=dataclasses.replace(s.recording, html=False))


def test_ports():
    monitor = JointHealthMonitor(make_robot_plant(make_station(load_scenario("reach")),
                                                  hand_joints=False, payload_frame="tcp"))
    assert [monitor.get_input_port(i).get_name() for i in range(monitor.num_input_ports())] \
        == ["encoder_state", "commanded_torque", "motor_torque", "payload_kg", "reset",
            "external_torque"]
    assert [monitor.get_output_port(i).get_name()
            for i in range(monitor.num_output_ports())] == [
        "residual", "fuzzy_output", "joint_status", "fault", "faulty_joint", "latched_at",
        "estimated_state"]
    station = make_station(with_health())
    assert {"arm.fault", "arm.faulty_joint", "arm.joint_status", "arm.health_residual",
            "arm.fuzzy_output", "arm.encoder_state", "arm.fault_latched_at",
            "arm.brake"} <= set(station.output_names())
    assert "arm.health_reset" in station.input_names()


def run(scenario, duration):
    built = build_diagram(scenario)
    station = built.station
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    sc = station.diagram.GetMyContextFromRoot(context)
    first, peak = None, 0.0
    while context.get_time() < duration - 1e-9:
        simulator.AdvanceTo(context.get_time() + 0.01)
        peak = max(peak, float(np.abs(station.output("arm.health_residual").Eval(sc)).max()))
        fault = station.output("arm.fault").Eval(sc)[0]
        if fault != HEALTHY and first is None:
            first = (context.get_time(), fault, station.output("arm.faulty_joint").Eval(sc)[0])
    return first, peak


@pytest.mark.slow
def test_no_false_alarm_over_the_reach_scenario():
    first, peak = run(with_health(), 12.0)
    print(f"\nreach, healthy: largest residual {1e3 * peak:.1f} mrad")
    assert first is None, first


@pytest.mark.slow
@pytest.mark.parametrize("joint", [1, 3])
def test_a_limp_joint_is_an_actuator_failure_within_100_ms(joint):
    first, _ = run(with_health([FaultConfig("actuator_limp", joint=joint, at=1.0)]), 1.3)
    assert first is not None
    t, code, faulty = first
    print(f"\nlimp joint {joint}: actuator failure of joint {faulty:.0f} after "
          f"{1e3 * (t - 1.0):.0f} ms")
    assert code == ACTUATOR_FAILURE and faulty == joint
    assert t - 1.0 <= 0.1


@pytest.mark.slow
@pytest.mark.parametrize("joint", [3, 5])
def test_an_encoder_freeze_in_motion_is_a_sensor_failure_within_100_ms(joint):
    """Frozen mid-reach (these joints move at 0.17 and 0.33 rad/s then): no restart from
    the stuck reading, so the model keeps the joint moving while its encoder stands still.
    (A joint frozen as it reverses — joint 2 then, 9 mrad/s — is identified once the model
    moves it faster than ~14 mrad/s: 100 ms later.)"""
    first, _ = run(with_health([FaultConfig("encoder_freeze", joint=joint, at=2.0)]), 2.3)
    assert first is not None
    t, code, faulty = first
    print(f"\nfrozen encoder {joint}: sensor failure of joint {faulty:.0f} after "
          f"{1e3 * (t - 2.0):.0f} ms")
    assert code == SENSOR_FAILURE and faulty == joint
    assert t - 2.0 <= 0.1


@pytest.mark.slow
def test_no_false_alarm_over_two_drinking_trials_with_the_default_participant():
    """The main job's participant, sessions 0 and 1, 31 s of each trial (grasp, lift, the
    carry to the mouth, the drink: over 60 s of task motion together): the monitor stays
    healthy and the planner never stops."""
    from assistive_drake.simulate import simulate
    total = 0.0
    for seed in (0, 1):
        s = load_scenario("drinking")
        s = dataclasses.replace(s, health=JointHealthParams(),
                                simulation=dataclasses.replace(s.simulation, seed=seed))
        built = build_diagram(s)
        result = simulate(built, 31.0, progress=False, record=False)
        m = result.metrics
        sc = built.station.diagram.GetMyContextFromRoot(result.simulator.get_context())
        assert built.station.output("arm.fault").Eval(sc)[0] == HEALTHY, seed
        assert "SAFE_STOP" not in [t for _, _, t, _ in m["transitions"]], seed
        total += m["sim_time_s"]
    print(f"\ndrinking, sessions 0 and 1: {total:.1f} s of task, no false alarm")
    assert total >= 60.0


@pytest.mark.slow
def test_no_false_alarm_over_a_grasp_and_lift_of_the_full_bottle():
    """The heaviest load the arm lifts (the full bottle, 0.62 kg) from the grasp through the
    lift and the carry toward the mouth (ideal HMI, 10 s): healthy throughout."""
    from assistive_drake.hmi_config import HmiConfig, IdealHmi
    from assistive_drake.hand import GraspState
    s = load_scenario("drinking")
    s = dataclasses.replace(s, hmi=HmiConfig(ideal=IdealHmi()), health=JointHealthParams(),
                            bottle=dataclasses.replace(s.bottle, fill="full"),
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    station, planner = built.station, built.parts["planner"]
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    sc = station.diagram.GetMyContextFromRoot(context)
    for t in np.arange(0.1, 10.0 + 1e-9, 0.1):
        simulator.AdvanceTo(t)
        assert station.output("arm.fault").Eval(sc)[0] == HEALTHY, t
    pc = planner.GetMyContextFromRoot(context)
    assert [tr.target for tr in planner.transitions(pc)][:3] == ["grasp", "lift",
                                                                 "MOVE_WITH_OBJECT"]
    assert station.output("hand.grasp_state").Eval(sc)[0] == float(GraspState.VALID)
