"""Where the robot's help aims for each candidate object: onto its approach line first."""

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from ..validation import ScenarioError, check_number

__all__ = ["ApproachGoals", "approach_points"]


def approach_points(X_WT, goals, lookahead_m: float) -> np.ndarray:
    """(n, 3): for each goal g, the point on the horizontal line through g along the hand's
    approach a (its z axis, horizontal, unit) ``lookahead_m`` ahead of the TCP's projection on
    that line: g − max(a·(g − p) − L, 0)·a — g itself once closer than L along a, and g where a
    is vertical or a goal has a NaN (it stays NaN)."""
    X_WT = np.asarray(X_WT, dtype=float)
    goals = np.array(goals, dtype=float).reshape(-1, 3)
    q = X_WT[:4]
    if not np.all(np.isfinite(X_WT)) or np.linalg.norm(q) < 1e-9:
        return goals
    a = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()[:2, 2]
    n = np.linalg.norm(a)
    if n < 1e-9:
        return goals
    a = a / n
    along = (goals[:, :2] - X_WT[4:6]) @ a
    goals[:, :2] -= np.maximum(along - lookahead_m, 0.0)[:, None] * a
    return goals


class ApproachGoals(LeafSystem):
    """The candidates' grasp points moved onto their approach lines, ahead of the hand.

    .. pydrake_system::

        name: ApproachGoals
        input_ports:
        - X_WT
        - p_WGoals
        output_ports:
        - p_WApproach

    A policy that steered the hand straight at a grasp point would bring it in at an angle
    and push the object with a finger (the open hand clears a bottle by 4 mm a side,
    ``hand5.sdf``): the robot's part of shared control aims instead at
    :func:`approach_points` — the point on the object's approach line ``lookahead_m`` ahead
    of the hand — so far off the line it moves across first, and then along it into the
    grasp: the robot policy toward a grasp is a pre-grasp then an approach (Dragan &
    Srinivasa 2013 blend the user with a motion planner's trajectory to the grasp pose, not
    to a point). Goal inference still reads the grasp points themselves. Direct
    feedthrough, no state.
    """

    def __init__(self, n_goals: int, lookahead_m: float = 0.03):
        super().__init__()
        if not isinstance(n_goals, int) or n_goals < 1:
            raise ScenarioError(f"ApproachGoals: n_goals: expected an integer ≥ 1, got "
                                f"{n_goals!r}")
        check_number("ApproachGoals", "lookahead_m", lookahead_m, low=0.0, high=0.5)
        self._lookahead = float(lookahead_m)
        self._X_WT = self.DeclareVectorInputPort(name="X_WT", size=7)
        self._goals = self.DeclareVectorInputPort(name="p_WGoals", size=3 * n_goals)
        self._out = self.DeclareVectorOutputPort(
            name="p_WApproach", size=3 * n_goals, calc=self._calc,
            prerequisites_of_calc={self._X_WT.ticket(), self._goals.ticket()})

    def get_input_port_X_WT(self):
        return self._X_WT

    def get_input_port_p_WGoals(self):
        return self._goals

    def get_output_port_p_WApproach(self):
        return self._out

    def _calc(self, context, output):
        output.SetFromVector(approach_points(self._X_WT.Eval(context), self._goals.Eval(context),
                                             self._lookahead).ravel())
