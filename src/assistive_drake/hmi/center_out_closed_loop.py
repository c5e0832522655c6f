"""The closed-loop calibration session: the participant moves a point cursor to targets.

Vogel et al. 2015 §5.2: from the home target the participant moves to one randomly selected
peripheral target; after acquiring it, or after a 20 s time limit, the robot is repositioned
at the exact target location and the participant moves it back home. Erroneous motion is
attenuated (D17, D18, :class:`~assistive_drake.hmi.ErrorAttenuation`) with α raised from 0 to
1 over the training; the decoder is refitted between runs
(:mod:`~assistive_drake.experiments.calibration`).
"""

# No `from __future__ import annotations`: ClosedLoopParams is loaded from scenario YAML.
import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number
from .center_out_open_loop import (PHASE_BACK, PHASE_GRASP, PHASE_OUT, PHASE_REST,
                                   CenterOutLayout)

__all__ = ["ClosedLoopCenterOut", "ClosedLoopParams"]

# Internal steps of a trial (the ``phase`` output maps them onto PHASE_*).
_START, _OUT, _PAUSE_TARGET, _BACK, _GRASP, _PAUSE_HOME, _DONE = range(7)
_PUBLIC = {_START: PHASE_REST, _OUT: PHASE_OUT, _PAUSE_TARGET: PHASE_REST, _BACK: PHASE_BACK,
           _GRASP: PHASE_GRASP, _PAUSE_HOME: PHASE_REST, _DONE: PHASE_REST}


@dataclasses.dataclass(frozen=True)
class ClosedLoopParams:
    """A closed-loop run: ``trials`` out-and-back movements, α ramped over them."""
    trials: int = 8
    """Out-and-back trials (targets in blocks of random permutations)."""
    alpha: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0])
    """α of the first and of the last trial (linear in between)."""
    time_limit_s: float = 20.0
    """A movement not acquired by then is ended by repositioning (the paper's 20 s)."""
    target_radius_m: float = 0.04
    """Acquisition radius (the paper's reaching targets: 4 cm)."""
    dwell_s: float = 0.2
    """The cursor must stay inside the radius this long to acquire."""
    pause_s: float = 1.0
    grasp_training: bool = True
    """After each return home the hand closes for ``grasp_s`` (trigger cue), as open loop."""
    grasp_s: float = 1.0
    start_s: float = 1.0
    seed: int = 0
    """Seeds the target order."""

    def check(self, where: str = "ClosedLoopParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        check_number(where, f"{p}trials", self.trials, low=1)
        if len(self.alpha) != 2:
            raise ValueError(f"{where}: {p}alpha: expected [first, last], got {self.alpha!r}")
        for i, a in enumerate(self.alpha):
            check_number(where, f"{p}alpha[{i}]", a, low=0.0, high=1.0)
        for name in ("time_limit_s", "target_radius_m"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0, low_open=True)
        for name in ("dwell_s", "pause_s", "grasp_s", "start_s"):
            check_number(where, f"{p}{name}", getattr(self, name), low=0.0)

    def alpha_of_trial(self, j: int) -> float:
        a0, a1 = self.alpha
        return a0 if self.trials == 1 else a0 + (a1 - a0) * j / (self.trials - 1)


class ClosedLoopCenterOut(LeafSystem):
    """Closed-loop center-out-and-back with a kinematic point cursor driven by the decoder.

    .. pydrake_system::

        name: ClosedLoopCenterOut
        input_ports:
        - velocity_command
        output_ports:
        - p_WT
        - p_WG
        - trigger_cue
        - target_direction
        - alpha
        - phase
        - progress

    Every bin: while moving (out to the target or back home) the cursor integrates the
    commanded velocity, ``p_WT ← p_WT + bin_s · velocity_command`` (the first ``dims`` axes;
    a non-finite command counts as zero); it acquires when it stays within
    ``target_radius_m`` of ``p_WG`` for ``dwell_s``, or times out after ``time_limit_s``;
    either way it is repositioned exactly on ``p_WG``, rests ``pause_s`` (and, home again,
    closes the hand for ``grasp_s``: ``trigger_cue`` = 1), then goes on. ``target_direction``
    = (p_WG − p_WT) on the first ``dims`` axes while moving (zero otherwise) is r of D18;
    ``alpha`` is α of the current trial; ``phase`` is PHASE_REST/OUT/BACK/GRASP;
    ``progress`` = [trial, acquired, timed out, done]. All outputs are state.
    """

    def __init__(self, layout: CenterOutLayout | None = None,
                 params: ClosedLoopParams | None = None, bin_s: float = 0.02):
        super().__init__()
        self._layout = layout = layout or CenterOutLayout()
        self._params = params = params or ClosedLoopParams()
        layout.check()
        params.check()
        check_number("ClosedLoopCenterOut", "bin_s", bin_s, low=0.0, low_open=True)
        self._bin_s, self._dims = bin_s, layout.dims
        self._home = np.asarray(layout.center, dtype=float)
        targets = layout.targets()
        rng = np.random.default_rng([int(params.seed), 4])
        order = np.concatenate([rng.permutation(len(targets))
                                for _ in range(-(-params.trials // len(targets)))])
        self.target_order = order[:params.trials]
        self._targets = targets[self.target_order]
        b = lambda s: int(round(s / bin_s))  # noqa: E731
        self._bins = {"start": b(params.start_s), "pause": b(params.pause_s),
                      "grasp": b(params.grasp_s), "limit": max(1, b(params.time_limit_s)),
                      "dwell": max(1, b(params.dwell_s))}
        d = layout.dims
        # The default state: resting at home before the first trial.
        initial = {"p_WT": self._home, "p_WG": self._home, "trigger_cue": [0.0],
                   "target_direction": np.zeros(d), "alpha": [params.alpha_of_trial(0)],
                   "phase": [_PUBLIC[_START]], "progress": np.zeros(4)}
        self._groups = {name: self.DeclareDiscreteState(vector=np.asarray(value, float))
                        for name, value in initial.items()}
        # [step, trial, bins in this step, dwell bins]
        self._internal = self.DeclareDiscreteState(vector=np.array([_START, 0.0, 0.0, 0.0]))
        self._command = self.DeclareVectorInputPort(name="velocity_command", size=d)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=bin_s, offset_sec=0.0,
                                                update=self._update)
        self._outputs = {name: self.DeclareStateOutputPort(name=name, state_index=index)
                         for name, index in self._groups.items()}

    @property
    def params(self) -> ClosedLoopParams:
        return self._params

    @property
    def layout(self) -> CenterOutLayout:
        return self._layout

    def get_input_port_velocity_command(self):
        return self._command

    def get_output_port_p_WT(self):
        return self._outputs["p_WT"]

    def get_output_port_p_WG(self):
        return self._outputs["p_WG"]

    def get_output_port_trigger_cue(self):
        return self._outputs["trigger_cue"]

    def get_output_port_target_direction(self):
        return self._outputs["target_direction"]

    def get_output_port_alpha(self):
        return self._outputs["alpha"]

    def get_output_port_phase(self):
        return self._outputs["phase"]

    def get_output_port_progress(self):
        return self._outputs["progress"]

    def max_duration(self) -> float:
        """An upper bound of the run's length (every movement timing out)."""
        b = self._bins
        per_trial = 2 * b["limit"] + 2 * b["pause"] + b["grasp"] * self._params.grasp_training
        return (b["start"] + self._params.trials * per_trial + 2) * self._bin_s

    def _write(self, ds, step, trial, elapsed, dwell, p, progress):
        params = self._params
        goal = (self._targets[trial] if step in (_OUT, _PAUSE_TARGET) else self._home)
        r = (goal - p)[:self._dims] if step in (_OUT, _BACK) else np.zeros(self._dims)
        values = {"p_WT": p, "p_WG": goal, "trigger_cue": [1.0 if step == _GRASP else 0.0],
                  "target_direction": r,
                  "alpha": [params.alpha_of_trial(min(trial, params.trials - 1))],
                  "phase": [_PUBLIC[step]], "progress": progress}
        for name, value in values.items():
            ds.get_mutable_vector(self._groups[name]).SetFromVector(value)
        ds.get_mutable_vector(self._internal).SetFromVector([step, trial, elapsed, dwell])

    def _update(self, context, discrete_state):
        step, trial, elapsed, dwell = (int(x) for x in
                                       context.get_discrete_state(self._internal).get_value())
        p = context.get_discrete_state(self._groups["p_WT"]).get_value().copy()
        progress = context.get_discrete_state(self._groups["progress"]).get_value().copy()
        b, params = self._bins, self._params
        elapsed += 1
        if step == _START and elapsed >= b["start"]:
            step, elapsed = _OUT, 0
        elif step in (_OUT, _BACK):
            goal = self._targets[trial] if step == _OUT else self._home
            v = np.asarray(self._command.Eval(context), dtype=float)
            if np.all(np.isfinite(v)):
                p[:self._dims] += self._bin_s * v
            dwell = dwell + 1 if np.linalg.norm(goal - p) < params.target_radius_m else 0
            acquired, timed_out = dwell >= b["dwell"], elapsed >= b["limit"]
            if acquired or timed_out:
                progress[1 if acquired else 2] += 1
                p = goal.copy()                                  # reposition exactly
                dwell, elapsed = 0, 0
                if step == _OUT:
                    step = _PAUSE_TARGET
                else:
                    step = _GRASP if params.grasp_training and b["grasp"] else _PAUSE_HOME
        elif step == _PAUSE_TARGET and elapsed >= b["pause"]:
            step, elapsed = _BACK, 0
        elif step == _GRASP and elapsed >= b["grasp"]:
            step, elapsed = _PAUSE_HOME, 0
        elif step == _PAUSE_HOME and elapsed >= b["pause"]:
            trial, elapsed = trial + 1, 0
            step = _OUT if trial < params.trials else _DONE
            trial = min(trial, params.trials - 1)
        progress[0] = trial
        progress[3] = 1.0 if step == _DONE else 0.0
        self._write(discrete_state, step, trial, elapsed, dwell, p, progress)
