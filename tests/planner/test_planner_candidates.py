"""AssistivePlanner with several candidate objects (clutter): ``near: object`` holds near any
of them — the planner does not know which one the user wants — the grasp closes on the nearest
(named in the transition), whose mass becomes the payload."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake.hand import GraspState
from assistive_drake.planner import AssistivePlanner, PlannerParams, load_library
from assistive_drake.validation import ScenarioError

NAMES = ["bottle", "glass", "cup"]
OBJECTS = np.array([[0.55, -0.20, 0.80], [0.55, -0.06, 0.80], [0.55, 0.10, 0.80]])
MASSES = [0.6, 0.2, 0.18]
PERIOD = 0.02


def make(target=0):
    planner = AssistivePlanner(load_library("assisted"), PlannerParams(dims=2, period=PERIOD),
                               MASSES, candidates=NAMES)
    sim = Simulator(planner)
    c = sim.get_mutable_context()
    fixed = dict(velocity=[0.0, 0.0], trigger=[0.0], X_WT=np.r_[1, 0, 0, 0, 0.3, 0.0, 0.9],
                 contact=[0.0], grasp_state=[float(GraspState.NO_CONTACT)],
                 p_WObject=OBJECTS[target], p_WObjects=OBJECTS.ravel())
    for name, value in fixed.items():
        planner.GetInputPort(name).FixValue(c, np.asarray(value, dtype=float))
    return planner, sim, c


def step(planner, sim, c, n=1, **inputs):
    for name, value in inputs.items():
        planner.GetInputPort(name).FixValue(c, np.asarray(value, dtype=float))
    for _ in range(n):
        sim.AdvanceTo(c.get_time() + PERIOD)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_a_trigger_near_any_candidate_grasps_it(k):
    planner, sim, c = make(target=0)  # the user's object is the bottle; the planner can't know
    near = OBJECTS[k] + [0.02, -0.01, 0.05]
    step(planner, sim, c, 2, X_WT=np.r_[1, 0, 0, 0, near])
    step(planner, sim, c, 1, trigger=[1.0])
    assert planner.mode(c) == "grasp"
    assert planner.grasped(c) == NAMES[k]
    assert planner.transitions(c)[-1].cause == f"user: trigger ({NAMES[k]})"
    # A valid grasp lifts it; the payload ramps to that object's mass.
    step(planner, sim, c, 60, trigger=[0.0], grasp_state=[float(GraspState.VALID)])
    assert planner.mode(c) == "lift"
    assert planner.get_output_port_payload_kg().Eval(c)[0] == pytest.approx(MASSES[k])


def test_far_from_every_candidate_the_trigger_is_ignored():
    planner, sim, c = make()
    step(planner, sim, c, 2, X_WT=np.r_[1, 0, 0, 0, 0.55, -0.13, 0.85])  # 7 cm from two
    step(planner, sim, c, 1, trigger=[1.0])
    assert planner.mode(c) == "MOVE" and planner.counters(c)["ignored_triggers"] == 1
    assert planner.grasped(c) is None


def test_an_unknown_candidate_is_never_near():
    planner, sim, c = make()
    objects = OBJECTS.copy()
    objects[1] = np.nan
    step(planner, sim, c, 2, X_WT=np.r_[1, 0, 0, 0, OBJECTS[1]], p_WObjects=objects.ravel())
    step(planner, sim, c, 1, trigger=[1.0])
    assert planner.mode(c) == "MOVE"


def test_masses_must_match_the_candidates():
    with pytest.raises(ScenarioError, match=r"object_mass: expected one mass per candidate"):
        AssistivePlanner(load_library("assisted"), PlannerParams(), [0.5, 0.2],
                         candidates=NAMES)
    with pytest.raises(ScenarioError, match=r"object_mass\[1\]"):
        AssistivePlanner(load_library("assisted"), PlannerParams(), [0.5, -1.0, 0.2],
                         candidates=NAMES)
    # One mass for all, and no candidates: the single object (no p_WObjects port).
    assert AssistivePlanner(load_library("assisted"), PlannerParams(), 0.5,
                            candidates=NAMES).get_input_port_p_WObjects().size() == 9
    assert not AssistivePlanner(load_library("assisted"), PlannerParams(), 0.5) \
        .HasInputPort("p_WObjects")
