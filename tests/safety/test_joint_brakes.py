"""The arm's brakes: after a latched fault whose safe state is ``brake`` every joint locks
(in the plant: its velocity is zero, not only commanded) after the engage delay; a reset
releases them; a plain Simulator, which cannot lock joints, is refused rather than trusted.
End to end: a limp shoulder mid-carry ends braked, the TCP inside the walls, the bottle
held."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake import build_diagram, load_scenario
from assistive_drake.hmi_config import HmiConfig, IdealHmi
from assistive_drake.safety import (ACTUATOR_FAILURE, SENSOR_FAILURE, FaultConfig,
                                    JointBrakes, JointHealthParams)
from assistive_drake.validation import ScenarioError


def brakes_at(fault, safe_states, times, reset_at=None):
    brakes = JointBrakes(3, safe_states, engage_delay_s=0.05, period=0.001)
    context = brakes.CreateDefaultContext()
    brakes.get_input_port_fault().FixValue(context, [fault])
    brakes.get_input_port_reset().FixValue(context, [0.0])
    simulator = Simulator(brakes, context)
    out = []
    for t in times:
        if reset_at is not None and t >= reset_at:
            brakes.get_input_port_reset().FixValue(context, [1.0])
        simulator.AdvanceTo(t)
        out.append(brakes.get_output_port_brake().Eval(context).copy())
    return out


def test_the_brakes_engage_after_the_delay_and_a_reset_releases_them():
    before, after, released = brakes_at(ACTUATOR_FAILURE, {"actuator": "brake"},
                                        [0.045, 0.06, 0.2], reset_at=0.1)
    np.testing.assert_array_equal(before, np.zeros(3))
    np.testing.assert_array_equal(after, np.ones(3))
    np.testing.assert_array_equal(released, np.zeros(3))


def test_a_safe_state_other_than_brake_never_brakes():
    (late,) = brakes_at(SENSOR_FAILURE, {"sensor": "hold", "actuator": "brake"}, [1.0])
    np.testing.assert_array_equal(late, np.zeros(3))
    (healthy,) = brakes_at(0.0, {"sensor": "brake", "actuator": "brake"}, [1.0])
    np.testing.assert_array_equal(healthy, np.zeros(3))


@pytest.mark.parametrize("states, fragment", [
    ({"sensor": "float"}, "health.safe_states.sensor: expected one of brake, hold"),
    ({"actuator": "hold"}, "health.safe_states.actuator: expected one of brake, float"),
    ({"camera": "brake"}, "health.safe_states.camera: expected one of sensor, actuator"),
])
def test_a_safe_state_a_verdict_cannot_have_is_a_one_line_error(states, fragment):
    with pytest.raises(ScenarioError) as info:
        JointHealthParams(safe_states=states).check("s.yaml", "health")
    assert fragment in str(info.value) and "\n" not in str(info.value)


def carry_with_limp_shoulder(until=None):
    s = load_scenario("drinking")
    s = dataclasses.replace(
        s, hmi=HmiConfig(ideal=IdealHmi()), health=JointHealthParams(),
        bottle=dataclasses.replace(s.bottle, fill="full"),
        faults=[FaultConfig("actuator_limp", joint=1, at=6.0, until=until)],
        recording=dataclasses.replace(s.recording, html=False))
    return build_diagram(s)


@pytest.fixture(scope="module")
def braked():
    """The drinking task (ideal HMI, full bottle), the shoulder limp from 6 s (carrying the
    bottle toward the mouth) to 6.5 s, run to 7 s."""
    built = carry_with_limp_shoulder(until=6.5)
    context = built.create_context()
    initial = context.Clone()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(7.0)
    return built, context, initial, simulator


@pytest.mark.slow
def test_a_limp_shoulder_mid_carry_ends_braked_with_the_bottle_held(braked):
    built, context, initial, _ = braked
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    plant = station.plant
    pc = plant.GetMyContextFromRoot(context)
    assert station.output("arm.fault").Eval(sc)[0] == ACTUATOR_FAILURE
    assert station.output("arm.faulty_joint").Eval(sc)[0] == 1
    np.testing.assert_array_equal(station.output("arm.brake").Eval(sc), np.ones(7))
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(station.arm)
              if plant.get_joint(j).num_velocities() == 1]
    assert len(joints) == 7 and all(j.is_locked(pc) for j in joints)
    # A real lock: the plant's arm joints stand still.
    np.testing.assert_array_equal(plant.GetVelocities(pc, station.arm), np.zeros(7))
    m = built.metrics(initial, context)
    print(f"\nlimp shoulder mid-carry: verdict {m['fault_verdict']}, safe state "
          f"{m['safe_state']}, wall {1e3 * m['max_wall_penetration_m']:.1f} mm, hold gap "
          f"{1e3 * m['max_hold_gap_m']:.1f} mm")
    assert m["safe_state"] == "brake" and m["brakes_engaged"]
    assert m["fault_verdict"]["delay_s"] <= 0.1 and m["fault_verdict"]["joint"] == 1
    assert m["max_wall_penetration_m"] <= 0.01
    assert not m["dropped"]


@pytest.mark.slow
def test_a_reset_releases_the_brakes(braked):
    built, context, _, simulator = braked
    station = built.station
    context = context.Clone()  # the module's run stays as it was for the other test
    simulator = built.make_simulator(context)
    from pydrake.systems.analysis import InitializeParams
    simulator.Initialize(InitializeParams(suppress_initialization_events=True))
    reset = station.input("arm.health_reset")
    sc = station.diagram.GetMyMutableContextFromRoot(context)
    reset.FixValue(sc, [1.0])
    simulator.AdvanceTo(7.02)
    reset.FixValue(sc, [0.0])
    simulator.AdvanceTo(7.3)
    plant = station.plant
    pc = plant.GetMyContextFromRoot(context)
    assert station.output("arm.fault").Eval(sc)[0] == 0  # the motor is back since 6.5 s
    np.testing.assert_array_equal(station.output("arm.brake").Eval(sc), np.zeros(7))
    assert not any(plant.get_joint(j).is_locked(pc) for j in plant.GetJointIndices(station.arm))


@pytest.mark.slow
def test_a_plain_simulator_cannot_pretend_to_brake():
    built = carry_with_limp_shoulder()
    simulator = Simulator(built.diagram, built.create_context())
    simulator.Initialize()
    with pytest.raises(RuntimeError, match="nothing locks them.*make_simulator"):
        simulator.AdvanceTo(6.5)
