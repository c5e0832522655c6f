"""Every assistance completes a pick-and-place of the bottle (grasp it, lift it, put it back:
the drinking scene and station, the drink left out to keep the test short) with the ideal HMI
(the simulated participant's intention itself), and the shared-autonomy ones actually share:
the robot's part of the command outweighs the user's some of the time.

(``pick_place`` is not used: without the skills its participant steers at the glass's centre,
3 cm below its grasp height, and the hand does not enclose it — a known gap of that task's
manual sub-goals, not of the assistances.)"""

import dataclasses

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.tasks import TaskOptions, apply_options
from assistive_drake.tasks.assistance import ASSISTANCE

PICK_BOTTLE = """\
base: drinking
description: pick the bottle up and put it back
task:
  subgoals:
    assisted:
    - {name: "align with the bottle, trigger the grasp", tag: grasp, goal: object, until: [lift]}
    - {name: "above its place, trigger the release", tag: release, goal: place, until: [release]}
    - {name: "done: rest", tag: rest, goal: here, cue: false}
    manual:
    - {name: "align with the bottle, close the hand", tag: grasp, goal: object, until: [hold]}
    - {name: "put it back, open the hand", tag: release, goal: place, until: [open]}
    - {name: "done: rest", tag: rest, goal: here, cue: false}
simulation: {duration: 60.0}
recording: {html: false}
"""


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    path = tmp_path_factory.mktemp("tasks") / "pick_bottle.scenario.yaml"
    path.write_text(PICK_BOTTLE)
    return load_scenario(path)


@pytest.fixture(scope="module", params=list(ASSISTANCE))
def trial(request, base):
    s = apply_options(base, TaskOptions(assistance=request.param, hmi="ideal"))
    return request.param, simulate(build_diagram(s), progress=False).metrics


def test_each_assistance_completes_the_pick_task(trial):
    mode, m = trial
    assert m["assistance"] == mode
    assert m["success"], (mode, m.get("end_reason"), m["transitions"])
    assert m["wrong_object_grasps"] == 0 and m["reach_s"] is not None
    assert m["path_length_m"] > 0.1  # to the bottle and back


def test_shared_autonomy_shares_and_the_others_do_not(trial):
    mode, m = trial
    if "blend" in mode or "hindsight" in mode:
        # One object: the goal is certain from the start, so the robot helps at once.
        assert m["user_dominant_fraction"] < 0.9, m["user_dominant_fraction"]
    else:
        assert m["user_dominant_fraction"] == 1.0
