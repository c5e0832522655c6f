"""The open-loop calibration session: the robot (a point cursor) moves center-out-and-back.

Vogel et al. 2015, §5.1 and its listing::

    A=[T1; T2; ...; Tn]; Center=[Tc]; Ap=randperm(A)
    for (i=1 to n)
        move_to(Ap(i)); wait(PAUSE_TIME); move_to(Center)
        if (grasp_training) close_hand(); wait(GRASP_TIME); open_hand(); end
        wait(PAUSE_TIME)
    end

2-D: four equidistant targets in a horizontal plane around the home (center) target; 3-D:
a fifth one above the center. The listing is run ``blocks`` times, each with a fresh
permutation, so the session lasts a few minutes (the paper: at most five).
"""

# No `from __future__ import annotations`: the params are loaded from scenario YAML.
import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["CenterOutLayout", "OpenLoopParams", "OpenLoopSchedule", "Segment",
           "OpenLoopCenterOut", "PHASE_REST", "PHASE_OUT", "PHASE_BACK", "PHASE_GRASP"]

#: Phase codes of the ``phase`` outputs (open and closed loop).
PHASE_REST, PHASE_OUT, PHASE_BACK, PHASE_GRASP = 0, 1, 2, 3


@dataclasses.dataclass(frozen=True)
class CenterOutLayout:
    """Where the targets are."""
    center: list[float] = dataclasses.field(default_factory=lambda: [0.55, 0.0, 0.95])
    """The home (center) target in the world, m (above the table, in front of the user)."""
    radius_m: float = 0.15
    """Distance of every peripheral target from the center."""
    dims: int = 2
    """2: four targets ±x, ±y around the center; 3: and a fifth one above it."""

    def check(self, where: str = "CenterOutLayout", key: str = "") -> None:
        p = f"{key}." if key else ""
        if len(self.center) != 3:
            raise ValueError(f"{where}: {p}center: expected [x, y, z], got {self.center!r}")
        for i, x in enumerate(self.center):
            check_number(where, f"{p}center[{i}]", x)
        check_number(where, f"{p}radius_m", self.radius_m, low=0.0, low_open=True)
        if self.dims not in (2, 3):
            raise ValueError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")

    def targets(self) -> np.ndarray:
        """(n, 3) peripheral targets: +x, +y, −x, −y (and +z in 3-D)."""
        c, r = np.asarray(self.center, dtype=float), self.radius_m
        dirs = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]] + ([[0, 0, 1]] if self.dims == 3
                                                                 else [])
        return c + r * np.asarray(dirs, dtype=float)


@dataclasses.dataclass(frozen=True)
class OpenLoopParams:
    """Timing of the open-loop session (the listing's PAUSE_TIME, GRASP_TIME, …)."""
    blocks: int = 8
    """Repetitions of the listing (each a new random permutation of the targets)."""
    move_s: float = 2.0
    """Duration of one move_to (minimum-jerk profile)."""
    pause_s: float = 1.0
    """PAUSE_TIME."""
    grasp_s: float = 1.0
    """GRASP_TIME: the hand is closed this long and the participant imagines a firm grasp."""
    grasp_training: bool = True
    start_s: float = 1.0
    """Rest at the center before the first move."""
    seed: int = 0
    """Seeds the permutations."""

    def check(self, where: str = "OpenLoopParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}blocks", self.blocks, low=1)
        for name in ("move_s", "pause_s", "grasp_s", "start_s"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0,
                         low_open=name == "move_s")


@dataclasses.dataclass(frozen=True)
class Segment:
    """One step of the listing: [t0, t1) doing ``kind`` ("rest", "out", "back", "grasp")."""
    t0: float
    t1: float
    kind: str
    start: tuple
    end: tuple
    target: int
    """Index of the peripheral target of this out-and-back (−1 for the initial rest)."""
    block: int


class OpenLoopSchedule:
    """The listing unrolled into timed segments (a pure function of the params and seed)."""

    def __init__(self, layout: CenterOutLayout, params: OpenLoopParams):
        layout.check()
        params.check()
        self.layout, self.params = layout, params
        targets = layout.targets()
        center = tuple(float(x) for x in layout.center)
        rng = np.random.default_rng([int(params.seed), 3])
        segments, t = [], 0.0

        def add(duration, kind, start, end, target, block):
            nonlocal t
            if duration > 0:
                segments.append(Segment(t, t + duration, kind, start, end, target, block))
                t += duration

        add(params.start_s, "rest", center, center, -1, -1)
        order = []
        for block in range(int(params.blocks)):
            permutation = rng.permutation(len(targets))              # Ap = randperm(A)
            order.append(permutation)
            for i in permutation:                                    # for i = 1 to n
                T = tuple(float(x) for x in targets[i])
                add(params.move_s, "out", center, T, int(i), block)  # move_to(Ap(i))
                add(params.pause_s, "rest", T, T, int(i), block)     # wait(PAUSE_TIME)
                add(params.move_s, "back", T, center, int(i), block)  # move_to(Center)
                if params.grasp_training:                            # close, wait, open
                    add(params.grasp_s, "grasp", center, center, int(i), block)
                add(params.pause_s, "rest", center, center, int(i), block)  # wait(PAUSE)
        self.segments: list[Segment] = segments
        self.order = np.asarray(order)
        self.duration = t

    def at(self, t: float):
        """(p_WT, p_WG goal, cue, velocity, phase, target) of the robot at time t."""
        starts = [s.t0 for s in self.segments]
        # A tolerance, so that the bin times k·bin_s fall on the right side of a boundary.
        t = float(t) + 1e-9
        j = int(np.searchsorted(starts, t, side="right")) - 1
        seg = self.segments[min(max(j, 0), len(self.segments) - 1)]
        a, b = np.asarray(seg.start), np.asarray(seg.end)
        tau = float(np.clip((t - seg.t0) / (seg.t1 - seg.t0), 0.0, 1.0))
        if t >= self.duration:
            tau = 1.0
        s = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)                 # minimum jerk
        ds = 30 * tau ** 2 * (1 - tau) ** 2 / (seg.t1 - seg.t0)
        moving = seg.kind in ("out", "back") and t < self.duration
        p = a + s * (b - a)
        v = ds * (b - a) if moving else np.zeros(3)
        phase = {"rest": PHASE_REST, "out": PHASE_OUT, "back": PHASE_BACK,
                 "grasp": PHASE_GRASP}[seg.kind]
        cue = 1.0 if seg.kind == "grasp" and t < self.duration else 0.0
        return p, b, cue, v, phase, seg.target


class OpenLoopCenterOut(LeafSystem):
    """The robot's preprogrammed open-loop calibration motion, as a point cursor.

    .. pydrake_system::

        name: OpenLoopCenterOut
        output_ports:
        - p_WT
        - p_WG
        - trigger_cue
        - velocity_label
        - phase

    Plays :class:`OpenLoopSchedule` (the paper's listing, module docstring) kinematically: no
    contact physics, so a five-minute session simulates in seconds. ``p_WT`` is the cursor
    (the TCP the participant watches), ``p_WG`` where it is going (the cued target, or the
    center on the way back), ``trigger_cue`` = 1 while the hand is closed for grasp training,
    ``velocity_label`` the cursor's velocity (3, the training states ξ of D15, D16) and
    ``phase`` one of ``PHASE_REST, PHASE_OUT, PHASE_BACK, PHASE_GRASP``. Outputs are state,
    updated every ``bin_s`` with the schedule at the update time (the default state is the
    schedule at t = 0).
    """

    def __init__(self, layout: CenterOutLayout | None = None,
                 params: OpenLoopParams | None = None, bin_s: float = 0.02):
        super().__init__()
        self._schedule = OpenLoopSchedule(layout or CenterOutLayout(), params or OpenLoopParams())
        check_number("OpenLoopCenterOut", "bin_s", bin_s, low=0.0, low_open=True)
        # The default state is the schedule at t = 0 (what the participant sees first).
        p, goal, cue, v, phase, _ = self._schedule.at(0.0)
        self._groups = {}
        for name, value in (("p_WT", p), ("p_WG", goal), ("trigger_cue", [cue]),
                            ("velocity_label", v), ("phase", [phase])):
            self._groups[name] = self.DeclareDiscreteState(vector=np.asarray(value, float))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=bin_s, offset_sec=0.0,
                                                update=self._update)
        self._outputs = {name: self.DeclareStateOutputPort(name=name, state_index=index)
                         for name, index in self._groups.items()}

    @property
    def schedule(self) -> OpenLoopSchedule:
        return self._schedule

    def get_output_port_p_WT(self):
        return self._outputs["p_WT"]

    def get_output_port_p_WG(self):
        return self._outputs["p_WG"]

    def get_output_port_trigger_cue(self):
        return self._outputs["trigger_cue"]

    def get_output_port_velocity_label(self):
        return self._outputs["velocity_label"]

    def get_output_port_phase(self):
        return self._outputs["phase"]

    def _update(self, context, discrete_state):
        p, goal, cue, v, phase, _ = self._schedule.at(context.get_time())
        for name, value in (("p_WT", p), ("p_WG", goal), ("trigger_cue", [cue]),
                            ("velocity_label", v), ("phase", [phase])):
            discrete_state.get_mutable_vector(self._groups[name]).SetFromVector(value)
