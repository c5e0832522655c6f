"""The fuzzy fault identifier: the report's rules give healthy 0 / sensor 2 / actuator 4,
Mamdani min/max, the centroid of the singletons as the output and the strongest output as
the verdict, rules as data, one-line errors."""

import dataclasses

import pytest

from assistive_drake.safety import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE, FaultRule,
                                    FuzzyFaultParams, fault_code, identify,
                                    strengths, verdict)
from assistive_drake.validation import ScenarioError

P = FuzzyFaultParams()
STILL = {"residual": 0.0, "encoder_rate": 0.0, "model_rate": 0.0, "motor_torque": 0.2,
         "torque_deficit": 0.0, "explained": 0.0}


def inputs(**changes):
    return {**STILL, **changes}


def code(**changes):
    return verdict(P, inputs(**changes))[1]


def test_the_report_s_three_cases():
    # Residual near zero: healthy, whatever else.
    assert identify(P, inputs(encoder_rate=0.3, model_rate=0.3)) == HEALTHY
    # A frozen encoder: residual large, the encoder still, the model moving, torque normal.
    y = identify(P, inputs(residual=0.05, encoder_rate=0.0, model_rate=-0.2))
    assert y == SENSOR_FAILURE and fault_code(y) == SENSOR_FAILURE
    # A limp joint: it falls where the model does not, no motor torque, and the measured
    # (zero) torque explains the fall.
    y = identify(P, inputs(residual=-0.05, encoder_rate=-0.3, model_rate=0.0,
                           motor_torque=0.0, torque_deficit=0.3, explained=0.04))
    assert y == ACTUATOR_FAILURE and fault_code(y) == ACTUATOR_FAILURE
    # Less torque than commanded (torque loss) with the joint moving: actuator.
    assert code(residual=0.05, encoder_rate=0.3, motor_torque=0.1, torque_deficit=0.2,
                explained=0.01) == ACTUATOR_FAILURE


def test_a_biased_torque_sensor_and_a_push_are_told_from_a_weak_motor():
    # The torque sensor reads 3 % of the limit more than commanded, and the joint moves as
    # the commanded torque says: the sensor.
    assert code(residual=0.0005, encoder_rate=0.1, model_rate=0.1, torque_deficit=0.03,
                explained=-0.004) == SENSOR_FAILURE
    # The same mismatch while neither torque explains the motion better: no verdict yet.
    assert code(residual=0.0005, encoder_rate=0.1, model_rate=0.1, torque_deficit=0.03,
                explained=0.0) == HEALTHY
    # Pushed: the joint far from its model, the torque delivered as commanded — healthy
    # (the old limp rule, "motor torque NZ", took a bumped wrist for a lost motor).
    assert code(residual=0.05, encoder_rate=0.4, model_rate=0.0, motor_torque=0.0,
                torque_deficit=0.0) == HEALTHY


def test_partial_memberships_give_the_centroid_and_the_strongest_output_decides():
    # Residual half in NZ, half in P (3 mrad): both healthy rules fire, output 0.
    assert identify(P, inputs(residual=0.003)) == 0.0
    # A stuck encoder, the model at 8 mrad/s: 0.8 in NZ (a still joint: healthy), 0.2 in P
    # (the stuck-while-moving rule): centroid (0.8·0 + 0.2·2) / 1, healthy the strongest.
    y, c = verdict(P, inputs(encoder_rate=0.0, model_rate=0.008))
    assert y == pytest.approx(0.4) and c == HEALTHY
    # At 14 mrad/s: 0.4 NZ, 0.6 P: 1.2, and the sensor rule the strongest.
    y, c = verdict(P, inputs(encoder_rate=0.0, model_rate=0.014))
    assert y == pytest.approx(1.2) and c == SENSOR_FAILURE
    # A limp joint's deficit just inside L (0.006: 0.2 L, 0.8 NZ), the encoder moving:
    # healthy 0.8 and actuator 0.2, healthy the strongest.
    w = strengths(P, inputs(encoder_rate=0.1, model_rate=0.1, torque_deficit=0.006,
                            explained=0.003))
    assert w["healthy"] == pytest.approx(0.8) and w["actuator"] == pytest.approx(0.2)
    # At 0.0075, 0.5 and 0.5: the centroid is 2 — a sensor failure no rule said (the trap
    # of the centroid over 0 / 2 / 4) — and the verdict a tie, healthy.
    y, c = verdict(P, inputs(encoder_rate=0.1, model_rate=0.1, torque_deficit=0.0075,
                             explained=0.003))
    assert y == pytest.approx(2.0) and fault_code(y) == SENSOR_FAILURE and c == HEALTHY
    # At 0.009: 0.2 and 0.8, an actuator failure either way.
    y, c = verdict(P, inputs(encoder_rate=0.1, model_rate=0.1, torque_deficit=0.009,
                             explained=0.003))
    assert y == pytest.approx(3.2) and c == ACTUATOR_FAILURE


def test_no_rule_and_hostile_values_are_healthy():
    only_large = dataclasses.replace(P, rules=[FaultRule({"residual": ["LP"]}, "sensor")])
    assert identify(only_large, inputs()) == 0.0  # nothing fires: the healthy output
    for bad in (float("nan"), float("inf")):
        assert verdict(P, inputs(residual=float("nan"), encoder_rate=bad))[1] == HEALTHY
    assert fault_code(0.99) == HEALTHY and fault_code(1.0) == SENSOR_FAILURE
    assert fault_code(2.99) == SENSOR_FAILURE and fault_code(3.0) == ACTUATOR_FAILURE


@pytest.mark.parametrize("change, fragment", [
    ({"rules": [FaultRule({"residual": ["XL"]}, "sensor")]}, "no set 'XL'"),
    ({"rules": [FaultRule({"pressure": ["NZ"]}, "sensor")]}, "no memberships for input"),
    ({"rules": [FaultRule({"residual": ["NZ"]}, "broken")]}, "is not an output"),
    ({"rules": [FaultRule({}, "sensor")]}, "a rule needs a condition"),
    ({"memberships": {"residual": {"NZ": [0.1, 0.0, 0.0, 0.1]}}}, "a <= b <= c <= d"),
    ({"memberships": {"speed": {"NZ": [0, 0, 0, 0]}}}, "unknown input"),
])
def test_malformed_rules_are_one_line_errors(change, fragment):
    with pytest.raises(ScenarioError) as info:
        dataclasses.replace(P, **change).check("s.yaml", "health.fuzzy")
    assert fragment in str(info.value) and "\n" not in str(info.value)
    assert str(info.value).startswith("s.yaml: health.fuzzy.")
