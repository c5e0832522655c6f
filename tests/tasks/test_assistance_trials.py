"""Every assistance completes the drinking task (grasp, lift, carry, put back) with the ideal
HMI (the simulated participant's intention itself), and the shared-autonomy ones actually
share: the robot's part of the command outweighs the user's some of the time.

(``pick_place`` is not used: without the skills its participant steers at the glass's centre,
3 cm below its grasp height, and the hand does not enclose it — a known gap of that task's
manual sub-goals, not of the assistances.)"""

import dataclasses

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.tasks import TaskOptions, apply_options
from assistive_drake.tasks.assistance import ASSISTANCE

BASE = load_scenario("drinking")


@pytest.fixture(scope="module", params=list(ASSISTANCE))
def trial(request):
    s = apply_options(BASE, TaskOptions(assistance=request.param, hmi="ideal"))
    s = dataclasses.replace(s, recording=dataclasses.replace(s.recording, html=False),
                            simulation=dataclasses.replace(s.simulation, duration=90.0))
    return request.param, simulate(build_diagram(s), progress=False).metrics


def test_each_assistance_completes_the_pick_task(trial):
    mode, m = trial
    assert m["assistance"] == mode
    assert m["success"], (mode, m.get("end_reason"), m["transitions"])
    assert m["wrong_object_grasps"] == 0 and m["reach_s"] is not None
    assert m["path_length_m"] > 0.5  # to the bottle, the mouth (~0.5 m away) and back


def test_shared_autonomy_shares_and_the_others_do_not(trial):
    mode, m = trial
    if "blend" in mode or "hindsight" in mode:
        # One object: the goal is certain from the start, so the robot helps at once.
        assert m["user_dominant_fraction"] < 0.9, m["user_dominant_fraction"]
    else:
        assert m["user_dominant_fraction"] == 1.0
