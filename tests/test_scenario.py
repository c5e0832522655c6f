"""Scenario files: typed loading, and one-line errors for malformed files."""

import dataclasses

import pytest
from pydrake.multibody.plant import MultibodyPlantConfig

from assistive_drake.scenario import Scenario, ScenarioError
from assistive_drake.scenario_files import available_diagrams, available_scenarios, load_scenario

GOOD_DIRECTIVES = """diagram: assisted_task
directives:
- add_directives:
    file: package://assistive_drake/drinking.dmd.yaml
"""

# (case id, file body, fragments the one-line message must contain: key, what was expected)
BAD_FILES = [
    ("unknown_top_key", GOOD_DIRECTIVES + "simulaton: {duration: 1}\n",
     ["simulaton: unknown key", "expected one of", "simulation"]),
    ("unknown_nested_key", GOOD_DIRECTIVES + "simulation: {duraton: 1}\n",
     ["simulation.duraton: unknown key", "duration"]),
    ("unknown_plant_config_key", GOOD_DIRECTIVES + "plant_config: {time_stpe: 0.001}\n",
     ["plant_config.time_stpe: unknown key", "time_step"]),
    ("unknown_directive", "diagram: assisted_task\ndirectives:\n- add_modle: {name: x, file: y.sdf}\n",
     ["directives[0].add_modle: unknown key", "add_model"]),
    ("float_is_text", GOOD_DIRECTIVES + "simulation: {duration: ten}\n",
     ["simulation.duration: expected a number", "'ten'"]),
    ("int_is_float", GOOD_DIRECTIVES + "simulation: {seed: 1.5}\n",
     ["simulation.seed: expected an integer", "1.5"]),
    ("bool_is_number", GOOD_DIRECTIVES + "recording: {html: 3}\n",
     ["recording.html: expected true or false", "3"]),
    ("section_is_scalar", GOOD_DIRECTIVES + "simulation: 3\n",
     ["simulation: expected a mapping (SimulationConfig)"]),
    ("directives_not_list", "diagram: assisted_task\ndirectives: {add_model: 1}\n",
     ["directives: expected a list"]),
    ("joint_position_is_text", """diagram: assisted_task
directives:
- add_model:
    name: arm7
    file: package://assistive_drake/arm7.sdf
    default_joint_positions: {joint1: [up]}
""", ["directives[0].add_model.default_joint_positions.joint1: expected a number"]),
    ("missing_model_file", "diagram: assisted_task\ndirectives:\n- add_model: {name: x, "
     "file: package://assistive_drake/no_such_robot.sdf}\n",
     ["directives[0].add_model.file: model file", "no_such_robot.sdf", "not found"]),
    ("missing_directives_file", "diagram: assisted_task\ndirectives:\n- add_directives: {file: nowhere.dmd.yaml}\n",
     ["directives[0].add_directives.file: model file", "nowhere.dmd.yaml", "not found"]),
    ("unknown_package", "diagram: assisted_task\ndirectives:\n- add_model: {name: x, file: package://drake_models/x.sdf}\n",
     ["directives[0].add_model.file", "unknown package 'drake_models'"]),
    ("negative_duration", GOOD_DIRECTIVES + "simulation: {duration: -1}\n",
     ["simulation.duration: expected a finite number > 0", "-1"]),
    ("nan_time_step", GOOD_DIRECTIVES + "plant_config: {time_step: .nan}\n",
     ["plant_config.time_step: expected a finite number > 0 and <= 0.1", "nan"]),
    ("huge_time_step", GOOD_DIRECTIVES + "plant_config: {time_step: 0.5}\n",
     ["plant_config.time_step: expected a finite number > 0 and <= 0.1", "0.5"]),
    ("bad_solver", GOOD_DIRECTIVES + "plant_config: {discrete_contact_approximation: fast}\n",
     ["plant_config.discrete_contact_approximation: expected one of sap", "'fast'"]),
    ("bad_fill", GOOD_DIRECTIVES + "bottle: {fill: overflowing}\n",
     ["bottle.fill: expected one of empty, half, full", "'overflowing'"]),
    ("diagram_not_text", GOOD_DIRECTIVES + "diagram: [assisted_task]\n",
     ["diagram: expected a string"]),
    ("negative_gain", GOOD_DIRECTIVES + "drivers: {arm: {hold: {damping: [1, -2]}}}\n",
     ["drivers.arm.hold.damping[1]: expected a finite number >= 0", "-2"]),
    ("gain_not_list", GOOD_DIRECTIVES + "drivers: {arm: {hold: {damping: 2}}}\n",
     ["drivers.arm.hold.damping: expected a list", "2"]),
    ("unknown_driver", GOOD_DIRECTIVES + "drivers: {arm: {impedance: {}}}\n",
     ["drivers.arm.impedance: unknown key", "kernel, hold"]),
    ("unknown_role", GOOD_DIRECTIVES + "drivers: {leg: {hold: {}}}\n",
     ["drivers.leg: unknown key", "arm, hand"]),
    ("two_driver_kinds", GOOD_DIRECTIVES + "drivers: {arm: {hold: {}, kernel: {}}}\n",
     ["drivers.arm: expected exactly one of kernel, hold, got kernel, hold"]),
    ("no_driver_kind", GOOD_DIRECTIVES + "drivers: {hand: {model_instance: hand5}}\n",
     ["drivers.hand: expected exactly one of cascade, hold, got none"]),
    ("no_diagram", "directives: []\n", ["diagram: required (one of", "assisted_task"]),
    ("old_layout_kernel", GOOD_DIRECTIVES + "kernel: {}\n", ["kernel: unknown key"]),
    ("no_directives", "diagram: assisted_task\nsimulation: {duration: 1}\n",
     ["directives: expected at least one model directive"]),
    ("not_yaml", "simulation: [1, 2\nrecording: 3\n", ["not valid YAML"]),
    ("top_is_list", "- 1\n- 2\n", ["expected a mapping of scenario keys"]),
    ("source_in_file", GOOD_DIRECTIVES + "source: elsewhere\n",
     ["source: set by load_scenario"]),
]


@pytest.mark.parametrize("case,body,fragments", BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_file_gives_one_line_error(tmp_path, case, body, fragments):
    path = tmp_path / f"{case}.scenario.yaml"
    path.write_text(body)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path) + ": "), message
    for fragment in fragments:
        assert fragment in message, message


def test_drinking_loads_typed():
    s = load_scenario("drinking")
    assert isinstance(s, Scenario) and type(s).__name__ == "AssistedTaskScenario"
    assert s.name == "drinking" and s.diagram == "assisted_task"
    assert isinstance(s.plant_config, MultibodyPlantConfig)
    assert s.plant_config.time_step == 0.001
    assert s.plant_config.discrete_contact_approximation == "sap"
    assert s.bottle.fill == "half"
    assert s.source.endswith("drinking.scenario.yaml")
    assert len(s.directives) >= 1


def test_defaults_fill_what_a_file_leaves_out(tmp_path):
    path = tmp_path / "minimal.scenario.yaml"
    path.write_text(GOOD_DIRECTIVES)
    s = load_scenario(path)
    assert s.name == "minimal"
    assert s.simulation == type(s.simulation)()
    assert s.plant_config.discrete_contact_approximation == "sap"
    assert s.plant_config.time_step == 0.001


def test_yaml_number_quirk_is_accepted(tmp_path):
    # YAML 1.1 reads 1e-3 (no dot) as a string; it is still a number to us and to Drake.
    path = tmp_path / "quirk.scenario.yaml"
    path.write_text(GOOD_DIRECTIVES + "plant_config: {time_step: 1e-3}\n")
    assert load_scenario(path).plant_config.time_step == pytest.approx(1e-3)


def test_a_file_on_a_base_changes_only_what_it_says(tmp_path):
    path = tmp_path / "short.scenario.yaml"
    path.write_text("base: drinking\nsimulation: {duration: 5.0}\n"
                    "hmi: {participant: null, ideal: {}}\n")
    s, base = load_scenario(path), load_scenario("drinking")
    assert s.name == "short" and s.source == str(path)
    assert s.simulation.duration == 5.0 and s.simulation.seed == base.simulation.seed
    assert s.hmi.participant is None and s.hmi.ideal is not None   # null removes a key
    assert s.drivers == base.drivers
    assert [d.add_directives.file for d in s.directives] == [
        d.add_directives.file for d in base.directives]
    assert s.description == ""


@pytest.mark.parametrize("body,fragment", [
    ("base: nope\n", "base: unknown scenario 'nope'"),
    ("base: loop_b.scenario.yaml\n", "leads back to this file"),
    ("base: [drinking]\n", "base: expected"),
    ("base: drinking\nsimulation: {duraton: 1}\n", "simulation.duraton: unknown key"),
    ("base: drinking\nhmi: {participant: {retry_after_s: -1.0}}\n",
     "hmi.participant.retry_after_s: expected a finite number >= 0"),
])
def test_bad_base_gives_one_line_error(tmp_path, body, fragment):
    (tmp_path / "loop_b.scenario.yaml").write_text("base: loop_a.scenario.yaml\n")
    path = tmp_path / "loop_a.scenario.yaml"
    path.write_text(body)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message and fragment in message, message


def test_unknown_name_lists_known():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope' \\(known: .*drinking"):
        load_scenario("nope")


def test_available_scenarios_includes_drinking():
    assert "drinking" in available_scenarios()


def test_rng_is_seeded():
    s = load_scenario("drinking")
    assert s.rng().random() == s.rng().random()
    s2 = dataclasses.replace(s, simulation=dataclasses.replace(s.simulation, seed=1))
    assert s2.rng().random() != s.rng().random()


def _dataclasses_in(schema, seen):
    import typing
    if dataclasses.is_dataclass(schema) and schema not in seen:
        seen.add(schema)
        for f in dataclasses.fields(schema):
            yield schema, f
            for arg in (f.type, *typing.get_args(f.type)):
                yield from _dataclasses_in(arg, seen)


@pytest.mark.parametrize("diagram", available_diagrams())
def test_schemas_have_real_field_types(diagram):
    """yaml_load_typed reads dataclass field types as written: a module with
    `from __future__ import annotations` would turn them into strings and break loading."""
    from assistive_drake.scenario_files import diagram_module
    schema = diagram_module(diagram).SCHEMA
    assert issubclass(schema, Scenario)
    for owner, f in _dataclasses_in(schema, set()):
        assert not isinstance(f.type, str), f"{owner.__name__}.{f.name}: {f.type!r}"
