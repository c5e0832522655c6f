"""The scripted head of the articulated user (``seated_user_articulated.sdf``): a part.

The user's head sits on three PD-driven slides (seat frame: +x toward the arm, y to the
user's left, z up); :func:`add_head_script` feeds a piecewise-linear trajectory of their set
points to the station's ``<user>.desired_state``. The face-tracking and drinking diagrams
use it to move the head (a slow sway, a sudden motion toward the arm).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from .validation import ScenarioError, check_number, check_numbers

__all__ = ["HeadScript", "HeadWaypoint", "add_head_script", "head_trajectory",
           "scripted_sudden_onset"]


@dataclasses.dataclass(frozen=True)
class HeadWaypoint:
    t: float = 0.0
    """Time of the waypoint, s (the head moves linearly between waypoints)."""
    q: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Head slides (x, y, z) of the seat frame, m: +x moves the head toward the arm."""


@dataclasses.dataclass(frozen=True)
class HeadScript:
    """The user's scripted head motion."""
    model_instance: str = "seated_user"
    """The articulated user (``seated_user_articulated.sdf``) whose head slides move."""
    head_motion: typing.List[HeadWaypoint] = dataclasses.field(default_factory=list)
    """Held after the last waypoint; empty: the head holds still at the seat's rest."""

    def check(self, where: str, key: str, required: bool = True) -> None:
        if required and not self.head_motion:
            raise ScenarioError(f"{where}: {key}.head_motion: expected at least one waypoint")
        previous = -np.inf
        for i, w in enumerate(self.head_motion):
            item = f"{key}.head_motion[{i}]"
            check_number(where, f"{item}.t", w.t, low=0.0)
            if not w.t > previous:
                raise ScenarioError(f"{where}: {item}.t: expected increasing times, "
                                    f"got {w.t} after {previous}")
            previous = w.t
            check_numbers(where, f"{item}.q", w.q, 3, low=-0.25, high=0.25)


def head_trajectory(waypoints: list[HeadWaypoint], n_joints: int) -> PiecewisePolynomial:
    """Piecewise-linear desired positions of the user's joints (head slides first, the other
    joints held at 0); no waypoints: all held at 0."""
    waypoints = waypoints or [HeadWaypoint()]
    times = [w.t for w in waypoints]
    q = np.zeros((n_joints, len(waypoints)))
    for k, w in enumerate(waypoints):
        q[:3, k] = w.q
    if len(times) == 1:
        times, q = [times[0], times[0] + 1.0], np.repeat(q, 2, axis=1)
    return PiecewisePolynomial.FirstOrderHold(times, q)


def scripted_sudden_onset(waypoints: list[HeadWaypoint], toward_arm, threshold: float,
                          R_WS=np.diag([-1.0, -1.0, 1.0])):
    """Start time of the first scripted segment faster than ``threshold`` toward the arm
    (``R_WS``: the seat's orientation in the world; the user faces −x)."""
    d = np.asarray(toward_arm, dtype=float)
    d /= np.linalg.norm(d)
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        velocity = R_WS @ (np.subtract(b.q, a.q) / (b.t - a.t))
        if velocity @ d > threshold:
            return a.t
    return None


def add_head_script(builder: DiagramBuilder, station, script: HeadScript,
                    key: str = "script") -> TrajectorySource:
    """Adds ``head_motion`` (a TrajectorySource of the user's PD set points and rates) into
    the station's ``<user>.desired_state``; a one-line error if the user is not the
    articulated one."""
    plant, where = station.plant, station.scenario.source or station.scenario.name
    name = script.model_instance
    if not plant.HasModelInstanceNamed(name):
        raise ScenarioError(f"{where}: {key}.model_instance: no model instance named "
                            f"{name!r} in the directives")
    user = plant.GetModelInstanceByName(name)
    if not plant.HasFrameNamed("mouth", user) or plant.num_actuated_dofs(user) < 3:
        raise ScenarioError(f"{where}: {key}.model_instance: {name!r} must be the "
                            f"articulated user (seated_user_articulated.sdf)")
    head = builder.AddNamedSystem("head_motion", TrajectorySource(
        head_trajectory(script.head_motion, plant.num_positions(user)),
        output_derivative_order=1, zero_derivatives_beyond_limits=True))
    builder.Connect(head.get_output_port(), station.input(f"{name}.desired_state"))
    return head
