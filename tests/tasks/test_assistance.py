"""The assistance a task runs with: names and aliases, refusals, what each puts in the
diagram, bad mode parameters (one line, exit 2)."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from assistive_drake.build import build_diagram
from assistive_drake.cli import main
from assistive_drake.control import EventLevelParams
from assistive_drake.scenario_files import load_scenario
from assistive_drake.tasks import TaskOptions, apply_options
from assistive_drake.tasks.assistance import ASSISTANCE, assistance_mode, library_of, sharing_of
from assistive_drake.validation import ScenarioError

CLI = [sys.executable, "-m", "assistive_drake.cli"]


@pytest.mark.parametrize("value, mode", [(True, "skills"), (False, "manual"), ("on", "skills"),
                                         ("off", "manual"), ("blend", "blend"),
                                         ("skills+hindsight", "skills+hindsight")])
def test_names_and_aliases(value, mode):
    assert assistance_mode(value, "x") == mode


def test_libraries_and_policies():
    assert {m: (library_of(m), sharing_of(m)) for m in ASSISTANCE} == {
        "manual": ("manual", ""), "skills": ("assisted", ""), "blend": ("manual", "blend"),
        "hindsight": ("manual", "hindsight"), "skills+blend": ("assisted", "blend"),
        "skills+hindsight": ("assisted", "hindsight")}


@pytest.mark.parametrize("value, message", [
    ("maybe", r"x: planner.assistance: expected one of manual, skills, blend, hindsight, "
              r"skills\+blend, skills\+hindsight \(or true/false, on/off\), got 'maybe'"),
    (3, r"got 3"),
    ("one_click", r"'one_click' is not available in the task diagram yet: the one-click "
                  r"approach needs the gripper camera"),
    ("suggestion", r"'suggestion' is not available in the task diagram yet"),
])
def test_refused(value, message):
    with pytest.raises(ScenarioError, match=message):
        assistance_mode(value, "x")


def _systems(scenario) -> set:
    built = build_diagram(scenario)
    return {s.get_name() for s in built.diagram.GetSystems()}


@pytest.fixture(scope="module")
def clutter():
    s = load_scenario("drinking_clutter")
    return dataclasses.replace(s, recording=dataclasses.replace(s.recording, html=False))


@pytest.mark.parametrize("mode, present, absent", [
    ("skills", set(), {"goal_inference", "blend", "hindsight", "event_levels"}),
    ("skills+blend", {"goal_inference", "approach_goals", "blend", "assist_gate"},
     {"hindsight"}),
    ("hindsight", {"goal_inference", "hindsight", "assist_gate"}, {"blend"}),
])
def test_what_each_puts_in_the_diagram(clutter, mode, present, absent):
    names = _systems(apply_options(clutter, TaskOptions(assistance=mode, hmi="ideal")))
    assert present <= names and not absent & names
    assert {"object_positions", "bottle_position", "glass_position", "cup_position"} <= names


def test_event_levels_in_the_command_path(clutter):
    from_yaml = load_scenario("drinking_clutter")  # events: null in the file
    assert from_yaml.planner.events is None
    events = dataclasses.replace(clutter, planner=dataclasses.replace(
        clutter.planner, events=EventLevelParams()))
    names = _systems(apply_options(events, TaskOptions(hmi="ideal")))
    assert {"event_levels", "event_gate"} <= names


def _bad_file(tmp_path, body):
    """The drinking scenario with its planner section replaced (its decoder path made
    absolute, so that the file may live elsewhere)."""
    source = Path(load_scenario("drinking").source)
    text = source.read_text()
    head, rest = text.split("\nplanner:", 1)
    tail = "task:" + rest.split("\ntask:", 1)[1]
    bad = tmp_path / "bad.scenario.yaml"
    bad.write_text(head.replace("decoders/", f"{source.parent}/decoders/") + "\n" + body + tail)
    return bad


@pytest.mark.parametrize("body, fragment", [
    ("planner: {assistance: maybe}\n", "planner.assistance: expected one of manual"),
    ("planner: {assistance: one_click}\n", "'one_click' is not available"),
    ("planner: {sharing: {blend: {alpha_max: 2.0}}}\n", "planner.sharing.blend.alpha_max"),
    ("planner: {sharing: {inference: {beta: -1.0}}}\n", "planner.sharing.inference.beta"),
    ("planner: {sharing: {lookahead_m: -0.1}}\n", "planner.sharing.lookahead_m"),
    ("planner: {events: {restricted: {resistance: 2.0}}}\n",
     "planner.events.restricted.resistance"),
])
def test_bad_values_are_one_line_errors(tmp_path, body, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario(_bad_file(tmp_path, body))
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_a_bad_value_exits_2_with_one_line(tmp_path):
    bad = _bad_file(tmp_path, "planner: {assistance: maybe}\n")
    proc = subprocess.run(CLI + ["run", str(bad), "--no-html", "--duration", "0.01"],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "planner.assistance: expected one of manual" in lines[0]


@pytest.mark.parametrize("value, fragment", [("bogus", "invalid choice: 'bogus'"),
                                             ("one_click", "invalid choice: 'one_click'")])
def test_bad_command_line_assistance(value, fragment, capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "drinking", "--assistance", value])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "Traceback" not in err and fragment in err
