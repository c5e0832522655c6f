"""Diagram builders: every system named, ports wired, errors for unknown diagrams."""

import dataclasses

import pytest

from assistive_drake.build import build_diagram
from assistive_drake.scenario import ScenarioError
from assistive_drake.scenario_files import load_scenario
from assistive_drake.scenario_files import available_diagrams


def test_scene_builds_with_named_systems(scene):
    built = build_diagram(scene)
    names = [s.get_name() for s in built.diagram.GetSystems()]
    assert len(names) == len(set(names))
    for name in names:
        assert name and "@" not in name, f"unnamed system: {name}"
    assert "station" in names and "state_log" in names
    inner = [s.get_name() for s in built.station.diagram.GetSystems()]
    for expected in ("plant", "scene_graph", "arm_hold", "tcp_kinematics", "hand_hold"):
        assert expected in inner
    assert built.build_time_s > 0
    assert any("gravity compensation" in n for n in built.notes)


def test_unknown_diagram_is_a_scenario_error(scene, tmp_path):
    bad = dataclasses.replace(scene, diagram="juggling")
    with pytest.raises(ScenarioError, match="diagram: expected one of .*scene.*'juggling'"):
        build_diagram(bad)
    assert "assisted_task" in available_diagrams() and "drinking" not in available_diagrams()
    path = tmp_path / "juggling.scenario.yaml"
    path.write_text("diagram: juggling\n")
    with pytest.raises(ScenarioError, match=f"^{path}: diagram: expected one of"):
        load_scenario(path)


def test_missing_arm_instance_is_a_scenario_error(scene):
    arm = dataclasses.replace(scene.drivers.arm, model_instance="arm9")
    bad = dataclasses.replace(scene, drivers=dataclasses.replace(scene.drivers, arm=arm))
    with pytest.raises(ScenarioError,
                       match="drivers.arm.model_instance: no model instance named 'arm9'"):
        build_diagram(bad)


def test_graphviz_string(scene):
    dot = build_diagram(scene).diagram.GetGraphvizString(max_depth=1)
    assert "station" in dot and "state_log" in dot
