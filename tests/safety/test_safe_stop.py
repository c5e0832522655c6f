"""SAFE_STOP end to end: in the drinking task (ideal HMI) the elbow goes limp mid-lift; the
health monitor names it, the planner stops within 100 ms, the hand keeps the bottle and the
TCP stays inside the walls."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake import build_diagram, load_scenario
from assistive_drake.hand import GraspState
from assistive_drake.hand.hand_driver import HandMode
from assistive_drake.hmi_config import HmiConfig, IdealHmi
from assistive_drake.safety import ACTUATOR_FAILURE, FaultConfig, JointHealthParams


@pytest.mark.slow
def test_a_limp_elbow_mid_lift_is_a_safe_stop_that_keeps_the_bottle():
    s = load_scenario("drinking")
    s = dataclasses.replace(s, hmi=HmiConfig(ideal=IdealHmi()), health=JointHealthParams(),
                            faults=[FaultConfig("actuator_limp", joint=3, at=3.5)],
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    station, planner = built.station, built.parts["planner"]
    context = built.create_context()
    initial = context.Clone()
    simulator = Simulator(built.diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(6.0)
    sc, pc = station.diagram.GetMyContextFromRoot(context), planner.GetMyContextFromRoot(context)
    assert station.output("arm.fault").Eval(sc)[0] == ACTUATOR_FAILURE
    assert station.output("arm.faulty_joint").Eval(sc)[0] == 3
    stop = [t for t in planner.transitions(pc) if t.target == "SAFE_STOP"]
    assert len(stop) == 1 and stop[0].source == "lift"
    assert stop[0].cause == "sensor: actuator failure"
    print(f"\nlimp elbow at 3.50 s: SAFE_STOP at {stop[0].t:.2f} s")
    assert stop[0].t - 3.5 <= 0.1
    assert planner.mode(pc) == "SAFE_STOP"  # nothing leaves it without a reset
    np.testing.assert_array_equal(planner.get_output_port_V_WT_commanded().Eval(pc),
                                  np.zeros(6))
    assert planner.get_output_port_hand_command().Eval(pc)[0] == float(HandMode.GRASP)
    assert station.output("hand.grasp_state").Eval(sc)[0] == float(GraspState.VALID)
    m = built.metrics(initial, context)
    assert not m["dropped"] and m["max_wall_penetration_m"] <= 0.01
