"""The fuzzy fault identifier: the report's rules give healthy 0 / sensor 2 / actuator 4,
Mamdani min/max with the centroid of the singletons, rules as data, one-line errors."""

import dataclasses

import pytest

from assistive_drake.safety import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE, FaultRule,
                                    FuzzyFaultParams, fault_code, identify)
from assistive_drake.validation import ScenarioError

P = FuzzyFaultParams()
STILL = {"residual": 0.0, "encoder_rate": 0.0, "model_rate": 0.0, "motor_torque": 0.2,
         "torque_deficit": 0.0}


def inputs(**changes):
    return {**STILL, **changes}


def test_the_report_s_three_cases():
    # Residual near zero: healthy, whatever else.
    assert identify(P, inputs(encoder_rate=0.3, model_rate=0.3)) == HEALTHY
    # A frozen encoder: residual large, the encoder still, the model moving, torque normal.
    y = identify(P, inputs(residual=0.05, encoder_rate=0.0, model_rate=-0.2))
    assert y == SENSOR_FAILURE and fault_code(y) == SENSOR_FAILURE
    # A limp joint: it falls where the model does not, no motor torque.
    y = identify(P, inputs(residual=-0.05, encoder_rate=-0.3, model_rate=0.0,
                           motor_torque=0.0, torque_deficit=0.3))
    assert y == ACTUATOR_FAILURE and fault_code(y) == ACTUATOR_FAILURE
    # Less torque than commanded (torque loss) with the joint moving: actuator.
    y = identify(P, inputs(residual=0.05, encoder_rate=0.3, motor_torque=0.1,
                           torque_deficit=0.2))
    assert fault_code(y) == ACTUATOR_FAILURE


def test_partial_memberships_give_the_centroid():
    # Residual half in NZ, half in P (3 mrad): both healthy rules fire, output 0.
    assert identify(P, inputs(residual=0.003)) == 0.0
    # A stuck encoder, the model at 8 mrad/s: 0.8 in NZ (a still joint: healthy), 0.2 in P
    # (the stuck-while-moving rule): (0.8·0 + 0.2·2) / 1 — healthy.
    y = identify(P, inputs(encoder_rate=0.0, model_rate=0.008))
    assert y == pytest.approx(0.4) and fault_code(y) == HEALTHY
    # At 14 mrad/s: 0.4 NZ, 0.6 P: 1.2, a sensor failure.
    y = identify(P, inputs(encoder_rate=0.0, model_rate=0.014))
    assert y == pytest.approx(1.2) and fault_code(y) == SENSOR_FAILURE
    # A residual of 16 mrad with the encoder stuck and the model still: 0.6 in LP (a stuck
    # encoder far from the model: sensor), the still-joint rule 1: (0 + 0.6·2) / 1.6.
    y = identify(P, inputs(residual=0.016, encoder_rate=0.0, model_rate=0.0))
    assert y == pytest.approx(1.2 / 1.6) and fault_code(y) == HEALTHY
    # A moving, changing encoder 16 mrad off: 0.4 in P (healthy), nothing else fires.
    assert identify(P, inputs(residual=0.016, encoder_rate=0.2, model_rate=0.2)) == 0.0


def test_no_rule_and_hostile_values_are_healthy():
    only_large = dataclasses.replace(P, rules=[FaultRule({"residual": ["LP"]}, "sensor")])
    assert identify(only_large, inputs()) == 0.0  # nothing fires: the healthy output
    for bad in (float("nan"), float("inf")):
        assert fault_code(identify(P, inputs(residual=float("nan"), encoder_rate=bad))) \
            == HEALTHY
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
