"""A task is data: a new one is one scenario file of the ``assisted_task`` diagram, with no
module of its own -- here "set the bottle aside", written in a temporary folder."""

import dataclasses

import pytest

from assistive_drake import ScenarioError, build_diagram, load_scenario, simulate
from assistive_drake.hmi_config import HmiConfig, IdealHmi

SET_ASIDE = """\
# A task no module knows: the drinking scene and station, the bottle put 15 cm to the side.
base: drinking
description: set the bottle aside
hmi: {participant: null, ideal: {}}
task:
  place_offset: [0.0, -0.15, 0.0]
  subgoals:
    assisted:
    - {name: "reach the bottle, trigger the grasp", goal: object, until: [lift]}
    - {name: "carry it aside, trigger the release", goal: place, until: [release]}
    - {name: "rest", goal: here, cue: false}
    manual: null                          # drinking's (it drinks) does not fit this task
  success: {place_tolerance_m: 0.03}
simulation: {duration: 60.0}
recording: {html: false}
"""


@pytest.fixture(scope="module")
def set_aside(tmp_path_factory):
    path = tmp_path_factory.mktemp("tasks") / "set_aside.scenario.yaml"
    path.write_text(SET_ASIDE)
    return load_scenario(path)


def test_a_new_task_file_loads_as_the_assisted_task(set_aside):
    assert set_aside.diagram == "assisted_task" and set_aside.name == "set_aside"
    assert [g.name for g in set_aside.task.subgoals["assisted"]][0] == \
        "reach the bottle, trigger the grasp"
    assert set_aside.task.success.place_tolerance_m == 0.03
    assert set_aside.task.success.max_tilt_deg == 10.0           # the default criterion


@pytest.mark.slow
def test_a_new_task_file_runs_with_the_planner_and_the_ideal_hmi(set_aside):
    built = build_diagram(set_aside)
    m = simulate(built, set_aside.simulation.duration, progress=False, record=False).metrics
    path = [target for _, _, target, _ in m["transitions"]]
    assert path == ["grasp", "lift", "MOVE_WITH_OBJECT", "release", "open", "retract", "MOVE"]
    assert list(m["phase_times_s"]) == ["reach the bottle, trigger the grasp",
                                        "carry it aside, trigger the release"]
    assert m["success"] and not m["dropped"] and m["task_complete"]
    assert m["bottle_upright_error_m"] <= 0.03
    assert 0.12 < m["object_displacement_m"] < 0.18             # aside, by the task's 15 cm
    print(f"\nset_aside: task {m['task_time_s']:.1f} s, "
          f"{1000 * m['bottle_upright_error_m']:.1f} mm from the target")


def test_a_task_without_sub_goals_for_its_assistance_is_a_one_line_error(set_aside):
    manual = dataclasses.replace(set_aside, planner=dataclasses.replace(
        set_aside.planner, assistance=False), hmi=HmiConfig(ideal=IdealHmi(dims=3)))
    with pytest.raises(ScenarioError, match=r"task.subgoals.manual: the participant has no "
                                            r"sub-goals .*\(sub-goals for: assisted\)") as e:
        build_diagram(manual)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("text,message", [
    ("task: {subgoals: {sometimes: []}}", "task.subgoals.sometimes: expected assisted or manual"),
    ("task: {success: {max_tilt_deg: 120.0}}", "task.success.max_tilt_deg"),
    ("task: {success: {place_tolerance_m: 0.0}}", "task.success.place_tolerance_m"),
    ("task: {subgoals: {assisted: [{goal: kitchen}]}}", None),
])
def test_bad_task_data_is_a_one_line_error(tmp_path, text, message):
    path = tmp_path / "bad.scenario.yaml"
    path.write_text(f"base: drinking\nhmi: {{participant: null, ideal: {{}}}}\n{text}\n")
    if message is None:  # a goal no participant knows: found when the task is built
        with pytest.raises(ScenarioError, match=r"task.subgoals: .*goal: expected one of"):
            build_diagram(load_scenario(path))
        return
    with pytest.raises(ScenarioError, match=message) as e:
        load_scenario(path)
    assert "\n" not in str(e.value)
