"""The monitor's former gaps against the legitimate event each must not be taken for: a
bump that twists the hand is no lost wrist motor. (Encoder offsets and torque-sensor biases
are identified on every joint by the fault matrix, tests/experiments; the drinking task's
motion with no fault is tested for false alarms in test_joint_health_monitor.)"""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from assistive_drake import build_diagram, load_scenario
from assistive_drake.safety import (ACTUATOR_FAILURE, HEALTHY, FaultRule, FuzzyFaultParams,
                                    JointHealthParams)


def pushed_reach(health: JointHealthParams, torque=(1.0, 0.0, 0.0)):
    """The reach (moving toward its target) with a bump on the palm from 1.0 to 1.1 s (a
    torque, N·m, world); the latched verdict and its joint at 1.6 s."""
    s = load_scenario("reach")
    s = dataclasses.replace(s, health=health,
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    station = built.station
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(1.0)
    plant = station.plant
    push = ExternallyAppliedSpatialForce()
    push.body_index = plant.GetBodyByName("palm_link", station.hand).index()
    push.F_Bq_W = SpatialForce(np.asarray(torque), np.zeros(3))
    sc = station.diagram.GetMyMutableContextFromRoot(context)
    port = station.input("applied_spatial_force")
    port.FixValue(sc, [push])
    simulator.AdvanceTo(1.1)
    port.FixValue(sc, [])
    simulator.AdvanceTo(1.6)
    return (station.output("arm.fault").Eval(sc)[0],
            station.output("arm.faulty_joint").Eval(sc)[0])


@pytest.mark.slow
def test_a_bump_that_twists_the_hand_is_no_fault_and_the_old_rules_took_it_for_one():
    code, joint = pushed_reach(JointHealthParams())
    print(f"\n1 N·m on the palm for 0.1 s: verdict {code:.0f} (joint {joint:.0f})")
    assert code == HEALTHY
    # The rules before: a joint far from its model, moving, its motor giving little torque
    # is a lost motor — true of a wrist bumped while it is commanded almost nothing.
    large, moving, changing = ["LN", "LP"], ["N", "P"], ["CN", "CP"]
    old = dataclasses.replace(FuzzyFaultParams(), rules=[
        FaultRule({"residual": ["NZ"], "encoder_rate": changing}, "healthy"),
        FaultRule({"residual": moving, "encoder_rate": changing}, "healthy"),
        FaultRule({"encoder_rate": ["Z"], "model_rate": ["NZ"]}, "healthy"),
        FaultRule({"encoder_rate": ["Z"], "model_rate": moving}, "sensor"),
        FaultRule({"residual": large, "encoder_rate": ["Z"]}, "sensor"),
        FaultRule({"residual": large, "encoder_rate": moving, "motor_torque": ["NZ"]},
                  "actuator"),
        FaultRule({"residual": large, "encoder_rate": moving, "torque_deficit": ["L"]},
                  "actuator")])
    code, joint = pushed_reach(JointHealthParams(fuzzy=old))
    print(f"with the rules before: verdict {code:.0f} (joint {joint:.0f})")
    assert code == ACTUATOR_FAILURE and joint == 6
