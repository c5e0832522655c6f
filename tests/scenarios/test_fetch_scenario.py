"""The fetch scenario: the raised hand triggers, the base stops within Algorithm 2's thresholds
of its goal, the hand reaches the grasp within Algorithm 3's, the grasp is valid."""

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.scenarios.fetch import GestureWaypoint, check
from assistive_drake.validation import ScenarioError


@pytest.fixture(scope="module")
def run():
    s = load_scenario("fetch")
    # The user raises the hand at once (the scenario file waits 0.5 s first).
    s.user_motion = [GestureWaypoint(0.0, [0.0, 0.0]), GestureWaypoint(0.5, [2.0, 0.0]),
                     GestureWaypoint(2.0, [2.0, 0.0]), GestureWaypoint(3.0, [0.0, 0.0])]
    return simulate(build_diagram(s), 13.6, progress=False, record=False).metrics


@pytest.mark.slow
def test_fetch_completes(run):
    m = run
    print(f"\nfetch: {m}")
    assert m["success"] and m["final_mode"] == "DONE"
    assert m["grasp_state"] == 1
    assert m["trigger_time_s"] < 1.0
    # The true errors add perception's (and the base's PD lag) to the servos' stopping
    # thresholds (Algorithm 2: 5 mm / 0.01 rad on the estimated goal; Algorithm 3: 1 cm /
    # 0.02 rad on the estimated grasp).
    assert m["base_final_error_m"] < 0.01 and m["base_final_error_rad"] < 0.015
    assert m["arm_final_error_m"] < 0.02 and m["arm_final_error_rad"] < 0.02
    assert 0 < m["task_time_s"] < 13.0
    assert m["realtime_factor"] > 0
    causes = [t.split("(")[1].split(":")[0] for t in m["transitions"]]
    assert causes == ["user", "sensor", "sensor", "sensor", "sensor"]


def test_checks():
    s = load_scenario("fetch")
    s.user_motion = [GestureWaypoint(1.0, [0.0, 0.0]), GestureWaypoint(0.5, [0.0, 0.0])]
    with pytest.raises(ScenarioError, match="increasing"):
        check(s, "fetch.yaml")
    s = load_scenario("fetch")
    s.fetch.standoff = [0.88]
    with pytest.raises(ScenarioError, match="standoff"):
        check(s, "fetch.yaml")
    s = load_scenario("fetch")
    s.base_model = "segway"
    with pytest.raises(ScenarioError, match="base_model"):
        build_diagram(s)
