"""The pick-and-place task (``pick_place``): the glass from its start to the goal target with
the same planner and skill library as the drinking task."""

import dataclasses

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.hmi_config import HmiConfig, IdealHmi


@pytest.mark.slow
def test_ideal_hmi_moves_the_glass_to_the_goal_within_2_cm():
    """The participant's intention itself as the HMI: grasp, lift, carry, release until the
    table is felt, open, retract."""
    scenario = load_scenario("pick_place")
    scenario = dataclasses.replace(scenario, hmi=HmiConfig(ideal=IdealHmi()))
    m = simulate(build_diagram(scenario), 40.0, progress=False, record=False).metrics
    path = [target for _, _, target, _ in m["transitions"]]
    assert path == ["grasp", "lift", "MOVE_WITH_OBJECT", "release", "open", "retract", "MOVE"]
    assert m["success"] and not m["dropped"] and m["failed_grasps"] == 0
    assert m["bottle_upright_error_m"] <= 0.02 and m["object_tilt_deg"] < 2.0
    assert m["object_displacement_m"] > 0.2          # it did move (the goal is 25 cm away)
    assert m["max_wall_penetration_m"] <= 0.01
    print(f"\npick_place (ideal HMI): task {m['task_time_s']:.1f} s, glass "
          f"{1000 * m['bottle_upright_error_m']:.1f} mm from the goal, tilted "
          f"{m['object_tilt_deg']:.2f}°")


@pytest.mark.slow
def test_an_object_let_go_in_the_air_counts_as_dropped(tmp_path):
    """A library whose lift ends by opening the hand 20 cm above the table (hostile: what a
    false trigger does without assistance): the glass falls, the task fails, ``dropped``."""
    from assistive_drake.planner.skills import library_path
    text = library_path("assisted").read_text()
    exits = "  - {condition: position, next: free}\n  - {condition: timeout, after_s: 6.0, next: free}"
    assert text.count(exits) == 1                               # the lift's
    path = tmp_path / "drop.skills.yaml"
    path.write_text(text.replace(exits, exits.replace("next: free", "next: open")))
    scenario = load_scenario("pick_place")
    scenario = dataclasses.replace(
        scenario, hmi=HmiConfig(ideal=IdealHmi()),
        planner=dataclasses.replace(scenario.planner, skills=str(path)))
    m = simulate(build_diagram(scenario), 6.0, progress=False, record=False).metrics
    path = [target for _, _, target, _ in m["transitions"]]
    assert path[:4] == ["grasp", "lift", "open", "retract"]
    assert m["dropped"] and not m["knocked_over"] and not m["success"]
