"""Every HMI parameter dataclass loads from scenario YAML (real field types, round trip) and
is frozen."""

import dataclasses

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load

from assistive_drake import hmi
from assistive_drake.typed_yaml import load_typed

SCHEMAS = [hmi.NeuralPopulationParams, hmi.ParticipantParams, hmi.SimulatedParticipantParams,
           hmi.CenterOutLayout, hmi.OpenLoopParams, hmi.ClosedLoopParams,
           hmi.CalibrationParams, hmi.TriggerParams, hmi.SwitchParams, hmi.FuzzyParams,
           hmi.UdpHmiParams]


@pytest.mark.parametrize("schema", SCHEMAS, ids=lambda s: s.__name__)
def test_yaml_round_trip(schema):
    for f in dataclasses.fields(schema):
        assert not isinstance(f.type, str), f"{schema.__name__}.{f.name}: string annotation"
    default = schema()
    loaded = load_typed(schema, yaml_load(data=yaml_dump_typed(default)))
    assert loaded == default
    default.check()
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.__setattr__(dataclasses.fields(schema)[0].name, None)


def test_yaml_overrides_a_nested_value():
    data = "population: {n_tuned: 9, modulation_hz: 20.0}\nintent: {reaction_time_s: 0.4}\n"
    p = load_typed(hmi.SimulatedParticipantParams, yaml_load(data=data))
    assert p.population.n_tuned == 9 and p.intent.reaction_time_s == 0.4
    assert p.population.n_channels == 96
