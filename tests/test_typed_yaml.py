"""load_typed builds frozen parameter dataclasses as Drake's yaml_load_typed fills mutable
ones: defaults kept under a partial section, lists replaced, mappings merged, Drake's own types
read by Drake; replace_nested; every dataclass of every shipped scenario is frozen."""

import dataclasses
import typing

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig

from assistive_drake import load_scenario
from assistive_drake.control import ArmControlKernelParams, CollisionDetectorParams
from assistive_drake.scenario_files import available_scenarios
from assistive_drake.typed_yaml import load_typed, replace_nested


@dataclasses.dataclass(frozen=True)
class Inner:
    a: float = 1.0
    b: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0, 2.0])


@dataclasses.dataclass(frozen=True)
class Outer:
    inner: Inner = dataclasses.field(default_factory=lambda: Inner(a=5.0))
    maybe: typing.Optional[Inner] = None
    named: typing.Dict[str, Inner] = dataclasses.field(
        default_factory=lambda: {"kept": Inner(a=7.0)})
    array: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    count: int = 3
    plant: MultibodyPlantConfig = dataclasses.field(
        default_factory=lambda: MultibodyPlantConfig(time_step=0.002))
    directives: typing.List[ModelDirective] = dataclasses.field(default_factory=list)


def test_a_partial_section_keeps_its_defaults():
    o = load_typed(Outer, yaml_load(data="inner: {b: [3.0]}\ncount: 4\n"))
    assert o.inner == Inner(a=5.0, b=[3.0])  # the field's default a = 5 kept, b replaced
    assert o.count == 4 and isinstance(o.count, int)
    assert o.maybe is None and o.named == {"kept": Inner(a=7.0)}


def test_optionals_mappings_arrays_numbers():
    o = load_typed(Outer, yaml_load(data="""
maybe: {a: 2}
named: {kept: {b: []}, new: {a: 9}}
array: [1, 2, 3]
inner: {a: 1e-3}
"""))
    assert o.maybe == Inner(a=2.0) and isinstance(o.maybe.a, float)
    assert o.named == {"kept": Inner(a=7.0, b=[]), "new": Inner(a=9.0)}
    np.testing.assert_array_equal(o.array, [1.0, 2.0, 3.0])
    assert o.inner.a == 0.001  # YAML 1.1 reads 1e-3 as a string


def test_drake_types_are_read_by_drake():
    o = load_typed(Outer, yaml_load(data="""
plant: {discrete_contact_approximation: sap}
directives:
- add_model: {name: bottle, file: package://assistive_drake/bottle.sdf}
"""))
    assert o.plant.time_step == 0.002  # the field's default kept
    assert o.plant.discrete_contact_approximation == "sap"
    assert o.directives[0].add_model.name == "bottle"


def test_replace_nested():
    p = ArmControlKernelParams()
    q = replace_nested(p, {"walls.table_z": 0.9, "detector.contact_threshold": [1.0] * 7,
                           "observer.gain": 20.0})
    assert (q.walls.table_z, q.observer.gain) == (0.9, 20.0)
    assert q.detector.contact_threshold == [1.0] * 7
    assert p.walls.table_z is None and p.detector == CollisionDetectorParams()
    with pytest.raises(ValueError, match="both replaced and changed inside"):
        replace_nested(p, {"walls": None, "walls.table_z": 1.0})
    with pytest.raises(TypeError):
        replace_nested(p, {"walls.no_such_key": 1.0})


def _dataclasses_in(value, path="scenario"):
    if dataclasses.is_dataclass(value):
        yield path, value
        for f in dataclasses.fields(value):
            yield from _dataclasses_in(getattr(value, f.name), f"{path}.{f.name}")
    elif isinstance(value, (list, tuple)):
        for i, x in enumerate(value):
            yield from _dataclasses_in(x, f"{path}[{i}]")
    elif isinstance(value, dict):
        for k, x in value.items():
            yield from _dataclasses_in(x, f"{path}.{k}")


@pytest.mark.parametrize("name", available_scenarios())
def test_every_section_of_a_shipped_scenario_is_frozen(name):
    scenario = load_scenario(name)
    sections = list(_dataclasses_in(scenario))
    assert len(sections) >= 5
    for path, section in sections:
        field = dataclasses.fields(section)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(section, field, getattr(section, field))
