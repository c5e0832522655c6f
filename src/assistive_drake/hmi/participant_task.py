"""What the simulated participant is trying to do next: the task's sub-goals, in order.

The sub-goals are task data (``task.subgoals`` of an assisted-task scenario file, e.g.
``diagrams/drinking.scenario.yaml``), not code."""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from ..validation import ScenarioError, check_choice, check_number

__all__ = ["ParticipantTask", "SubGoal", "VIA_TOLERANCE_M"]

#: A sub-goal's via point is reached this close (horizontally), m. From there the hand
#: heads straight for the goal, so a lateral error e at the via point is 0.8 e when the
#: fingertips reach a bottle's front (``hand5.sdf``: tips 4.7 cm ahead of the TCP, inner
#: finger faces 4.0 cm to either side; the bottle's radius 3.6 cm, ``via_m`` 0.10 m): the
#: participant's own steering decides whether it enters clean (it sweeps through at its
#: speed; a tighter tolerance it cannot hold: its delayed loop circles a point by ~3 cm).
VIA_TOLERANCE_M = 0.015


@dataclasses.dataclass(frozen=True)
class SubGoal:
    name: str = ""
    goal: str = "object"
    """Where the participant steers the TCP: ``object``, ``mouth`` (the drink pose), ``place``
    (above the place target) or ``here`` (stay)."""
    cue: bool = True
    """Trigger once the TCP is at the goal (the participant's trigger radius)."""
    wait_s: float = 0.0
    """The cue comes only this long after the sub-goal began (e.g. drinking for a while)."""
    until: typing.List[str] = dataclasses.field(default_factory=list)
    """The sub-goal is done when the planner enters one of these modes (modes the planner
    does not have are left out; at least one must exist)…"""
    at_m: float = 0.0
    """…or when the TCP is this close to the goal (0: not used)…"""
    for_s: float = 0.0
    """…or when it has lasted this long, s (0: not used). None of the three: the last one."""
    via_m: float = 0.0
    """Line the hand up first: steer to the point this far behind the goal along the hand's
    approach (its horizontal z axis), and once lined up — within ``VIA_TOLERANCE_M`` across
    the approach line, at the via point or past it — go straight for the goal; backed off farther than the via point again (a push stopped the hand),
    line up anew (0: straight at the goal). How a person reaches one object of several
    without cutting across its neighbours, and enters the open hand straight (its fingers
    clear a bottle by 4 mm a side). No trigger is cued on the way."""
    tag: str = ""
    """What kind of sub-goal this is (``grasp``, ``transport``, ``drink``, ``release``, …):
    a participant's task behaviour may differ per tag
    (:class:`~assistive_drake.hmi.TaskBehaviour`)."""


class ParticipantTask(LeafSystem):
    """The simulated participant's task knowledge: its current sub-goal from the planner's mode.

    .. pydrake_system::

        name: ParticipantTask
        input_ports:
        - mode
        - targets
        - X_WT
        output_ports:
        - p_WG
        - trigger_cue
        - subgoal

    Sub-goal k (a :class:`SubGoal`) is done when the planner's ``mode`` enters one of its
    ``until`` modes; a failed grasp (back to MOVE) leaves it as it is, so the participant
    tries again. ``p_WG`` is the sub-goal's point from the planner's ``targets`` [object,
    drink pose, place] — with ``planar`` (2-D control) at the TCP's own height, since the
    participant only steers parallel to the table — or the TCP itself (``here``);
    ``trigger_cue`` is 1 when the sub-goal wants a trigger and ``wait_s`` has passed. With
    ``via_m`` the point is first the via point behind the goal (no cue), then the goal.
    ``subgoal`` is k. ``linger_s`` (one per sub-goal; a participant's
    ``behaviour.extra_wait_s`` for the sub-goal's tag) lengthens a sub-goal's ``wait_s`` and
    ``for_s`` where it has them: how much longer this person stays. The participant (:class:`~assistive_drake.hmi.ParticipantIntent`)
    steers toward ``p_WG`` and triggers when there. k and the sub-goal's start time are
    discrete state, updated every ``period``.
    """

    def __init__(self, subgoals: list[SubGoal], mode_names: list[str], *, planar: bool = True,
                 period: float = 0.02, linger_s: list[float] | None = None):
        super().__init__()
        if not subgoals:
            raise ScenarioError("ParticipantTask: expected at least one sub-goal")
        for i, g in enumerate(subgoals):
            check_choice("ParticipantTask", f"subgoals[{i}].goal", g.goal,
                         ("object", "mouth", "place", "here"))
            check_number("ParticipantTask", f"subgoals[{i}].wait_s", g.wait_s, low=0.0)
            check_number("ParticipantTask", f"subgoals[{i}].at_m", g.at_m, low=0.0)
            check_number("ParticipantTask", f"subgoals[{i}].for_s", g.for_s, low=0.0)
            check_number("ParticipantTask", f"subgoals[{i}].via_m", g.via_m, low=0.0,
                         high=0.5)
            if g.until and not any(m in mode_names for m in g.until):
                raise ScenarioError(f"ParticipantTask: subgoals[{i}].until: the planner has "
                                    f"none of the modes {', '.join(g.until)} (modes: "
                                    f"{', '.join(mode_names)})")
        linger_s = list(linger_s) if linger_s is not None else [0.0] * len(subgoals)
        if len(linger_s) != len(subgoals):
            raise ScenarioError(f"ParticipantTask: linger_s: expected one per sub-goal "
                                f"({len(subgoals)}), got {len(linger_s)}")
        for i, x in enumerate(linger_s):
            check_number("ParticipantTask", f"linger_s[{i}]", x, low=0.0)
        # The person's own time at a sub-goal lengthens its wait and its duration alike, so
        # that drinking lasts as long with the drink skill (a cue after wait_s) as without
        # (a sub-goal of for_s).
        self._goals = [dataclasses.replace(
            g, wait_s=g.wait_s + x if g.wait_s > 0 else g.wait_s,
            for_s=g.for_s + x if g.for_s > 0 else g.for_s) for g, x in zip(subgoals, linger_s)]
        self._until = [{mode_names.index(m) for m in g.until if m in mode_names}
                       for g in subgoals]
        self._planar = planar
        self._mode = self.DeclareVectorInputPort(name="mode", size=1)
        self._targets = self.DeclareVectorInputPort(name="targets", size=9)
        self._X_WT = self.DeclareVectorInputPort(name="X_WT", size=7)
        # [k, t_start, lined up at the via point]
        self._state = self.DeclareDiscreteState(vector=np.array([0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._update)
        self._p_WG = self.DeclareVectorOutputPort(name="p_WG", size=3, calc=self._calc_goal)
        self._cue = self.DeclareVectorOutputPort(name="trigger_cue", size=1, calc=self._calc_cue)
        self._k = self.DeclareVectorOutputPort(
            name="subgoal", size=1, calc=lambda c, o: o.SetAtIndex(0, self._x(c)[0]),
            prerequisites_of_calc={self.xd_ticket()})

    @property
    def subgoals(self) -> list[SubGoal]:
        return list(self._goals)

    def get_input_port_mode(self):
        return self._mode

    def get_input_port_targets(self):
        return self._targets

    def get_input_port_X_WT(self):
        return self._X_WT

    def get_output_port_p_WG(self):
        return self._p_WG

    def get_output_port_trigger_cue(self):
        return self._cue

    def get_output_port_subgoal(self):
        return self._k

    def subgoal(self, context) -> SubGoal:
        return self._goals[int(self._x(context)[0])]

    def _x(self, context):
        return context.get_discrete_state(self._state).get_value()

    def _update(self, context, discrete_state):
        k, t0, via = self._x(context)
        k = int(k)
        g, t = self._goals[k], context.get_time()
        if g.via_m > 0:
            p_WT = self._X_WT.Eval(context)[4:7]
            if via < 0.5:
                via = 1.0 if self._lined_up(context, g, p_WT) else 0.0
            else:  # backed off past the via point: line up again
                e = self._goal(context, g, p_WT) - p_WT
                via = 0.0 if np.hypot(*e[:2]) > g.via_m + VIA_TOLERANCE_M else 1.0
            discrete_state.set_value(self._state, [k, t0, via])
        if k + 1 >= len(self._goals):
            return
        done = int(round(self._mode.Eval(context)[0])) in self._until[k]
        if g.at_m > 0 and not done:
            p_WT = self._X_WT.Eval(context)[4:7]
            done = np.linalg.norm(self._goal(context, g, p_WT) - p_WT) < g.at_m
        if g.for_s > 0 and not done:
            done = t - t0 >= g.for_s
        if done:
            discrete_state.set_value(self._state, [k + 1.0, t, 0.0])

    def _goal(self, context, goal: SubGoal, p_WT) -> np.ndarray:
        if goal.goal == "here":
            return p_WT.copy()
        i = ("object", "mouth", "place").index(goal.goal)
        p = self._targets.Eval(context)[3 * i:3 * i + 3].copy()
        if not np.all(np.isfinite(p)):
            return p_WT.copy()
        if self._planar:
            p[2] = p_WT[2]
        return p

    def _via_point(self, context, goal: SubGoal, p_WT) -> np.ndarray:
        """The point ``via_m`` behind the goal along the hand's horizontal approach."""
        p = self._goal(context, goal, p_WT)
        q = self._X_WT.Eval(context)[:4]
        a = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()[:2, 2]
        n = np.linalg.norm(a)
        if n > 1e-9:
            p[:2] -= goal.via_m * a / n
        return p

    def _lined_up(self, context, goal: SubGoal, p_WT) -> bool:
        """On the goal's approach line (within ``VIA_TOLERANCE_M`` across it), behind the goal
        and no farther than the via point (within the tolerance): at the via point, or past
        it along the line (a helping robot may carry the hand on)."""
        e = (self._goal(context, goal, p_WT) - p_WT)[:2]
        a = self._via_point(context, goal, p_WT)[:2] - self._goal(context, goal, p_WT)[:2]
        n = np.linalg.norm(a)
        if n < 1e-9:
            return True
        a = -a / n  # the approach direction, toward the goal
        along, across = float(a @ e), abs(float(a[0] * e[1] - a[1] * e[0]))
        return across < VIA_TOLERANCE_M and -VIA_TOLERANCE_M < along < goal.via_m \
            + VIA_TOLERANCE_M

    def _on_the_way(self, context) -> bool:
        """Still lining up at the sub-goal's via point."""
        x = self._x(context)
        return self._goals[int(x[0])].via_m > 0 and x[2] < 0.5

    def _calc_goal(self, context, output):
        goal = self._goals[int(self._x(context)[0])]
        p_WT = self._X_WT.Eval(context)[4:7]
        output.SetFromVector(self._via_point(context, goal, p_WT) if self._on_the_way(context)
                             else self._goal(context, goal, p_WT))

    def _calc_cue(self, context, output):
        k, t0 = self._x(context)[:2]
        goal = self._goals[int(k)]
        output.SetAtIndex(0, 1.0 if goal.cue and context.get_time() - t0 >= goal.wait_s
                          and not self._on_the_way(context) else 0.0)
