"""ParticipantTask alone, with fixed inputs: the sub-goal advances when the planner enters an
``until`` mode, when the TCP comes within ``at_m`` or after ``for_s``; planar goals take the
TCP's height; the cue waits ``wait_s``."""

import numpy as np
import pytest
from pydrake.math import RotationMatrix
from pydrake.systems.analysis import Simulator

from assistive_drake.hmi import ParticipantTask, SubGoal
from assistive_drake.hmi.participant_task import VIA_TOLERANCE_M
from assistive_drake.scenario_files import load_scenario
from assistive_drake.validation import ScenarioError

# The drinking task's sub-goals, as its scenario file gives them (task data).
DRINKING_SUBGOALS = load_scenario("drinking").task.subgoals["assisted"]
MANUAL_DRINKING_SUBGOALS = load_scenario("drinking").task.subgoals["manual"]

ASSISTED = ["MOVE", "MOVE_WITH_OBJECT", "grasp", "open_failed", "lift", "drink_tilt", "drink",
            "drink_untilt", "back_off", "release", "open", "retract"]
MANUAL = ["MOVE", "MOVE_WITH_OBJECT", "close", "hold", "open"]
OBJECT = np.array([0.55, -0.20, 0.80])
DRINK_POSE = np.array([0.61, 0.35, 1.04])
PLACE = np.array([0.45, -0.30, 0.80])
TCP = np.array([0.30, 0.10, 0.95])
PERIOD = 0.02


def pose(p):
    return np.r_[1.0, 0.0, 0.0, 0.0, np.asarray(p, dtype=float)]


class Run:
    """The task alone; inputs stay as set. ``step`` runs the update at k·period."""

    def __init__(self, subgoals, modes=ASSISTED, planar=True, mouth=DRINK_POSE, linger_s=None):
        self.modes = modes
        self.task = ParticipantTask(subgoals, modes, planar=planar, period=PERIOD,
                                    linger_s=linger_s)
        self.simulator = Simulator(self.task)
        self.context = self.simulator.get_mutable_context()
        self.k = 0
        self.set(mode="MOVE", targets=np.r_[OBJECT, mouth, PLACE], X_WT=pose(TCP))

    def set(self, mode=None, targets=None, X_WT=None):
        if mode is not None:
            self.task.get_input_port_mode().FixValue(self.context, [float(self.modes.index(mode))])
        if targets is not None:
            self.task.get_input_port_targets().FixValue(self.context, targets)
        if X_WT is not None:
            self.task.get_input_port_X_WT().FixValue(self.context, X_WT)

    def step(self, n=1, **inputs):
        self.set(**inputs)
        for _ in range(n):
            self.simulator.AdvanceTo(self.k * PERIOD + 1e-6)
            self.k += 1

    @property
    def k_goal(self):
        k = int(self.task.get_output_port_subgoal().Eval(self.context)[0])
        assert self.task.subgoal(self.context) == self.task.subgoals[k]
        return k

    def goal(self):
        return self.task.get_output_port_p_WG().Eval(self.context).copy()

    def cue(self, t=None):
        context = self.context
        if t is not None:
            context = context.Clone()
            context.SetTime(t)
        return self.task.get_output_port_trigger_cue().Eval(context)[0]


def test_ports():
    task = ParticipantTask(DRINKING_SUBGOALS, ASSISTED)
    assert [(task.get_input_port(i).get_name(), task.get_input_port(i).size())
            for i in range(task.num_input_ports())] == [("mode", 1), ("targets", 9),
                                                        ("X_WT", 7)]
    assert [(task.get_output_port(i).get_name(), task.get_output_port(i).size())
            for i in range(task.num_output_ports())] == [("p_WG", 3), ("trigger_cue", 1),
                                                         ("subgoal", 1)]
    assert task.subgoals == DRINKING_SUBGOALS


def test_the_drinking_subgoals_advance_on_their_until_modes():
    run = Run(DRINKING_SUBGOALS)
    run.step(3)
    assert run.k_goal == 0
    # The object, at the TCP's height (2-D control).
    np.testing.assert_allclose(run.goal(), [OBJECT[0], OBJECT[1], TCP[2]])
    assert run.cue() == 1.0
    # The grasp is not the lift; a failed grasp (back to MOVE) leaves the sub-goal.
    run.step(5, mode="grasp")
    run.step(5, mode="open_failed")
    run.step(5, mode="MOVE")
    assert run.k_goal == 0
    run.step(1, mode="grasp")
    run.step(1, mode="lift")
    assert run.k_goal == 1
    np.testing.assert_allclose(run.goal(), [DRINK_POSE[0], DRINK_POSE[1], TCP[2]])
    run.step(5, mode="MOVE_WITH_OBJECT")
    assert run.k_goal == 1
    run.step(1, mode="drink_tilt")
    assert run.k_goal == 2
    run.step(1, mode="drink")
    # Sub-goal 2 is done by either of its modes: back_off here.
    run.step(1, mode="back_off")
    assert run.k_goal == 3
    np.testing.assert_allclose(run.goal(), [PLACE[0], PLACE[1], TCP[2]])
    run.step(1, mode="MOVE_WITH_OBJECT")
    run.step(1, mode="release")
    assert run.k_goal == 4
    # The last sub-goal: rest where the TCP is, no cue, and it stays.
    np.testing.assert_allclose(run.goal(), TCP)
    assert run.cue() == 0.0
    for mode in ("open", "retract", "MOVE", "grasp", "lift"):
        run.step(2, mode=mode)
    assert run.k_goal == 4


def test_until_modes_the_planner_lacks():
    # "hold" is the manual library's, "lift" the assisted one's: each planner uses its own.
    goals = [SubGoal("grasp", "object", until=["lift", "hold"]), SubGoal("rest", "here")]
    run = Run(goals, modes=MANUAL)
    run.step(2, mode="close")
    assert run.k_goal == 0
    run.step(1, mode="hold")
    assert run.k_goal == 1
    run = Run(goals, modes=ASSISTED)
    run.step(1, mode="lift")
    assert run.k_goal == 1
    with pytest.raises(ScenarioError, match=r"subgoals\[1\]\.until: the planner has none of "
                                            r"the modes drink_tilt \(modes: MOVE, ") as info:
        ParticipantTask([SubGoal("grasp", "object", until=["hold"]),
                         SubGoal("drink", "mouth", until=["drink_tilt"])], MANUAL)
    assert "\n" not in str(info.value)


def test_bad_subgoals():
    for goals, match in (([], "at least one sub-goal"),
                         ([SubGoal("x", "table")], r"subgoals\[0\]\.goal: expected one of"),
                         ([SubGoal("x", wait_s=-1.0)], r"subgoals\[0\]\.wait_s"),
                         ([SubGoal("x", at_m=float("nan"))], r"subgoals\[0\]\.at_m"),
                         ([SubGoal("x", for_s=-0.1)], r"subgoals\[0\]\.for_s")):
        with pytest.raises(ScenarioError, match=match):
            ParticipantTask(goals, ASSISTED)


def test_at_m_uses_the_planar_goal():
    # Manual drinking: sub-goal 1 is done within 3 cm of the drink pose.
    run = Run(MANUAL_DRINKING_SUBGOALS, modes=MANUAL)
    run.step(1, mode="hold")
    assert run.k_goal == 1
    assert run.cue() == 0.0  # no trigger wanted: the user brings it there
    # 3.1 cm horizontally, 30 cm below: not there.
    run.step(3, mode="MOVE_WITH_OBJECT", X_WT=pose(DRINK_POSE + [0.031, 0.0, -0.30]))
    assert run.k_goal == 1
    np.testing.assert_allclose(run.goal(), [DRINK_POSE[0], DRINK_POSE[1], DRINK_POSE[2] - 0.3])
    # 2.9 cm horizontally, height ignored (planar): done.
    run.step(1, X_WT=pose(DRINK_POSE + [0.0, 0.029, -0.30]))
    assert run.k_goal == 2
    # 3-D control: the goal is the drink pose itself and the height counts.
    run = Run(MANUAL_DRINKING_SUBGOALS, modes=MANUAL, planar=False)
    run.step(1, mode="hold")
    run.step(3, mode="MOVE_WITH_OBJECT", X_WT=pose(DRINK_POSE + [0.0, 0.02, -0.03]))
    assert run.k_goal == 1  # 3.6 cm in 3-D
    np.testing.assert_allclose(run.goal(), DRINK_POSE)
    run.step(1, X_WT=pose(DRINK_POSE + [0.0, 0.02, -0.02]))  # 2.8 cm
    assert run.k_goal == 2


def test_for_s_counts_from_the_subgoals_start():
    goals = [SubGoal("grasp", "object", until=["lift"]),
             SubGoal("hold it", "mouth", cue=False, for_s=0.3),
             SubGoal("rest", "here", cue=False)]
    run = Run(goals)
    run.step(10)
    run.step(1, mode="lift")
    assert run.k_goal == 1
    start = (run.k - 1) * PERIOD
    run.step(14)  # 0.28 s
    assert run.k_goal == 1
    run.step(2)  # 0.32 s at the latest
    assert run.k_goal == 2
    assert start + 0.3 - 1e-9 <= (run.k - 1) * PERIOD


def test_the_cue_waits():
    goals = [SubGoal("drink", "mouth", wait_s=0.5, until=["drink_untilt"]),
             SubGoal("rest", "here", cue=False)]
    run = Run(goals)
    run.step(1)
    assert run.cue(0.49) == 0.0
    assert run.cue(0.5) == 1.0
    # After an advance the wait counts from the new sub-goal's start.
    goals = [SubGoal("grasp", "object", until=["lift"]),
             SubGoal("drink", "mouth", wait_s=0.5, until=["drink_untilt"]),
             SubGoal("rest", "here", cue=False)]
    run = Run(goals)
    run.step(5)
    assert run.cue() == 1.0  # the first sub-goal has no wait
    run.step(1, mode="lift")
    start = (run.k - 1) * PERIOD  # 0.1 s
    assert run.k_goal == 1
    assert run.cue() == 0.0
    assert run.cue(start + 0.49) == 0.0
    assert run.cue(start + 0.5) == 1.0
    run.step(30)  # 0.6 s later
    assert run.cue() == 1.0


def test_a_participants_linger_lengthens_waits_and_durations_alike():
    """Drinking lasts as long with the drink skill (a cue after wait_s) as without it (a
    sub-goal of for_s): the person's own extra time goes into both."""
    goals = [SubGoal("drink", "mouth", wait_s=0.2, until=["drink_untilt"]),
             SubGoal("hold it", "mouth", cue=False, for_s=0.2),
             SubGoal("grasp", "object", until=["lift"]),
             SubGoal("rest", "here", cue=False)]
    run = Run(goals, linger_s=[0.3, 0.3, 0.3, 0.0])
    assert [g.wait_s for g in run.task.subgoals] == [0.5, 0.0, 0.0, 0.0]
    assert [g.for_s for g in run.task.subgoals] == [0.0, 0.5, 0.0, 0.0]
    run.step(1)
    assert run.cue(0.49) == 0.0 and run.cue(0.5) == 1.0
    with pytest.raises(ScenarioError, match="linger_s"):
        ParticipantTask(goals, ASSISTED, linger_s=[0.1])
    with pytest.raises(ScenarioError, match=r"linger_s\[1\]"):
        ParticipantTask(goals, ASSISTED, linger_s=[0.1, -1.0, 0.0, 0.0])


def test_here_and_unknown_targets_are_the_tcp():
    goals = [SubGoal("drink", "mouth", until=["drink_tilt"]), SubGoal("rest", "here")]
    run = Run(goals, mouth=np.full(3, np.nan))  # no face tracker
    run.step(1)
    np.testing.assert_allclose(run.goal(), TCP)
    run.step(1, X_WT=pose(TCP + [0.1, 0.0, 0.0]))
    np.testing.assert_allclose(run.goal(), TCP + [0.1, 0.0, 0.0])
    run.step(1, mode="drink_tilt")
    assert run.k_goal == 1
    np.testing.assert_allclose(run.goal(), TCP + [0.1, 0.0, 0.0])
    assert run.cue() == 1.0  # "here" with a cue (the default)


def approach_pose(p):
    """A hand whose approach (its z axis) is horizontal, along world +x."""
    return np.r_[RotationMatrix.MakeYRotation(np.pi / 2).ToQuaternion().wxyz(),
                 np.asarray(p, dtype=float)]


def test_via_point_lines_the_hand_up_first():
    """``via_m``: the goal is first the point via_m behind the object along the approach (no
    cue), then, within VIA_TOLERANCE_M of it, the object (cued); backed off past the via
    point, the participant lines up again."""
    goals = [SubGoal("grasp", "object", via_m=0.10, until=["lift"]), SubGoal("rest", "here")]
    run = Run(goals)
    far = [0.30, 0.05, 0.95]
    run.step(2, X_WT=approach_pose(far))
    via = [OBJECT[0] - 0.10, OBJECT[1], 0.95]
    np.testing.assert_allclose(run.task.get_output_port_p_WG().Eval(run.context), via,
                               atol=1e-12)
    assert run.task.get_output_port_trigger_cue().Eval(run.context)[0] == 0.0
    # Just outside the tolerance: still the via point.
    run.step(2, X_WT=approach_pose(np.add(via, [0.0, VIA_TOLERANCE_M * 1.2, 0.0])))
    np.testing.assert_allclose(run.task.get_output_port_p_WG().Eval(run.context), via,
                               atol=1e-12)
    run.step(2, X_WT=approach_pose(np.add(via, [0.0, VIA_TOLERANCE_M * 0.8, 0.0])))
    np.testing.assert_allclose(run.task.get_output_port_p_WG().Eval(run.context),
                               [OBJECT[0], OBJECT[1], 0.95], atol=1e-12)
    assert run.task.get_output_port_trigger_cue().Eval(run.context)[0] == 1.0
    # On the way in (closer than via_m): the object stays the goal.
    run.step(2, X_WT=approach_pose([OBJECT[0] - 0.05, OBJECT[1] + 0.01, 0.95]))
    np.testing.assert_allclose(run.task.get_output_port_p_WG().Eval(run.context)[:2],
                               OBJECT[:2], atol=1e-12)
    # Backed off beyond the via point: line up again.
    run.step(2, X_WT=approach_pose([OBJECT[0] - 0.13, OBJECT[1] + 0.03, 0.95]))
    np.testing.assert_allclose(run.task.get_output_port_p_WG().Eval(run.context), via,
                               atol=1e-12)
    assert run.k_goal == 0


def test_via_m_is_checked():
    with pytest.raises(ScenarioError, match=r"subgoals\[0\]\.via_m"):
        ParticipantTask([SubGoal("x", via_m=-0.1)], ASSISTED)
