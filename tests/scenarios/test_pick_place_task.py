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
