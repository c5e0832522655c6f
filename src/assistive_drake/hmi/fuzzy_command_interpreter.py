"""Fuzzy voice commands ("move closer", "a little closer", "away", "faster", "slower").

After ISAC's fuzzy command interpreter (Kawamura et al., §III.A): the command and the
context-dependent offset between the gripper and the object of the current context go
through Mamdani rules, e.g.::

    RULE 1: IF (command is closer) AND (offset is small) THEN (position is small)
    RULE 2: IF (command is little closer) AND (offset is small) THEN (position is very small)

and the output membership functions are defuzzified (centroid) into how far to move. The
paper shows its membership functions only as figures (4, 5); ours are in
:class:`FuzzyParams` (trapezoids ``[a, b, c, d]``: 0 at a, 1 from b to c, 0 at d).
"""

# No `from __future__ import annotations`: FuzzyParams is loaded from scenario YAML.
import dataclasses
import enum

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..validation import check_number

__all__ = ["FuzzyCommandInterpreter", "FuzzyParams", "VoiceCommand", "trapezoid",
           "mamdani_displacement"]


class VoiceCommand(enum.IntEnum):
    """Codes on the ``command`` input (from a speech recognizer)."""
    NONE = 0
    CLOSER = 1
    LITTLE_CLOSER = 2
    AWAY = 3
    FASTER = 4
    SLOWER = 5
    STOP = 6
    TRIGGER = 7
    """"do it": fires the trigger (the planner's next skill)."""


_RULE_KEYS = {VoiceCommand.CLOSER: "closer", VoiceCommand.LITTLE_CLOSER: "little_closer",
              VoiceCommand.AWAY: "away"}


def _default_offset_sets():
    return {"small": [0.0, 0.0, 0.05, 0.15], "medium": [0.05, 0.15, 0.15, 0.30],
            "large": [0.15, 0.30, 10.0, 10.0]}


def _default_position_sets():
    return {"very_small": [0.0, 0.01, 0.01, 0.03], "small": [0.01, 0.03, 0.03, 0.06],
            "medium": [0.03, 0.08, 0.08, 0.15], "large": [0.08, 0.15, 0.15, 0.25]}


def _default_rules():
    return {"closer": {"small": "small", "medium": "medium", "large": "large"},
            "little_closer": {"small": "very_small", "medium": "small", "large": "medium"},
            "away": {"small": "medium", "medium": "small", "large": "very_small"}}


@dataclasses.dataclass(frozen=True)
class FuzzyParams:
    """Membership functions, rules and motion of the fuzzy command interpreter."""
    offset_sets: dict[str, list[float]] = dataclasses.field(
        default_factory=_default_offset_sets)
    """Input sets on the offset ‖p_WO − p_WT‖, m."""
    position_sets: dict[str, list[float]] = dataclasses.field(
        default_factory=_default_position_sets)
    """Output sets on the distance to move, m."""
    rules: dict[str, dict[str, str]] = dataclasses.field(default_factory=_default_rules)
    """command (closer, little_closer, away) → {offset set → position set}."""
    universe: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.3])
    """Range of the output variable, m (the centroid is taken over it)."""
    resolution: int = 3001
    """Points on which the aggregated output is sampled for the centroid."""
    standoff_m: float = 0.02
    """"Closer" never brings the gripper nearer than this to the object."""
    speed_mps: float = 0.05
    """Initial speed of the moves."""
    speed_limits: list[float] = dataclasses.field(default_factory=lambda: [0.01, 0.15])
    speed_factor: float = 1.5
    """"Faster" multiplies the speed by this, "slower" divides (within the limits)."""
    dims: int = 3
    bin_s: float = 0.02

    def check(self, where: str = "FuzzyParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        for group in ("offset_sets", "position_sets"):
            for name, s in getattr(self, group).items():
                if (len(s) != 4 or not all(np.isfinite(s)) or
                        not s[0] <= s[1] <= s[2] <= s[3] or s[0] == s[3]):
                    raise ValueError(f"{where}: {p}{group}.{name}: expected a trapezoid "
                                     f"[a <= b <= c <= d], a < d, got {s!r}")
        for command, table in self.rules.items():
            if command not in _RULE_KEYS.values():
                raise ValueError(f"{where}: {p}rules.{command}: unknown command (expected "
                                 f"{', '.join(_RULE_KEYS.values())})")
            for a, b in table.items():
                if a not in self.offset_sets or b not in self.position_sets:
                    raise ValueError(f"{where}: {p}rules.{command}.{a}: {a!r} → {b!r} names "
                                     "a set that is not defined")
        if len(self.universe) != 2 or not self.universe[0] < self.universe[1]:
            raise ValueError(f"{where}: {p}universe: expected [low, high], got "
                             f"{self.universe!r}")
        check_number(where, f"{p}resolution", self.resolution, low=3)
        check_number(where, f"{p}standoff_m", self.standoff_m, low=0.0)
        if len(self.speed_limits) != 2 or not 0 < self.speed_limits[0] <= self.speed_limits[1]:
            raise ValueError(f"{where}: {p}speed_limits: expected [low, high] > 0, got "
                             f"{self.speed_limits!r}")
        check_number(where, f"{p}speed_mps", self.speed_mps, low=self.speed_limits[0],
                     high=self.speed_limits[1])
        check_number(where, f"{p}speed_factor", self.speed_factor, low=1.0)
        if self.dims not in (2, 3):
            raise ValueError(f"{where}: {p}dims: expected 2 or 3, got {self.dims!r}")
        check_number(where, f"{p}bin_s", self.bin_s, low=0.0, low_open=True)


def trapezoid(x, abcd) -> np.ndarray:
    """Membership of x in the trapezoid [a, b, c, d] (1 on [b, c]; shoulders where a = b or
    c = d)."""
    a, b, c, d = abcd
    x = np.asarray(x, dtype=float)
    up = np.ones_like(x) if b == a else np.clip((x - a) / (b - a), 0.0, 1.0)
    down = np.ones_like(x) if d == c else np.clip((d - x) / (d - c), 0.0, 1.0)
    inside = (x >= a) & (x <= d)
    return np.where(inside, np.minimum(up, down), 0.0)


def mamdani_displacement(params: FuzzyParams, command: str, offset: float) -> float:
    """How far to move for ``command`` (closer, little_closer, away) at this offset, m.

    Mamdani inference: each rule fires with w = μ_offset-set(offset) (the command is crisp),
    clips its output set at w (min), the clipped sets are aggregated by max, and the result
    is the centroid ∫xμ(x)dx / ∫μ(x)dx over ``universe`` (trapezoidal rule on ``resolution``
    points). No rule firing gives 0.
    """
    x = np.linspace(params.universe[0], params.universe[1], int(params.resolution))
    mu = np.zeros_like(x)
    for in_set, out_set in params.rules.get(command, {}).items():
        w = float(trapezoid(offset, params.offset_sets[in_set]))
        if w > 0:
            mu = np.maximum(mu, np.minimum(w, trapezoid(x, params.position_sets[out_set])))
    area = np.trapezoid(mu, x)
    return float(np.trapezoid(x * mu, x) / area) if area > 0 else 0.0


class FuzzyCommandInterpreter(LeafSystem):
    """Voice commands with the task context → a TCP velocity (and the trigger).

    .. pydrake_system::

        name: FuzzyCommandInterpreter
        input_ports:
        - command
        - offset
        output_ports:
        - velocity
        - trigger

    ``command`` carries a :class:`VoiceCommand` code, taken on the bin in which it changes to
    a non-zero code (a recognizer's one-utterance pulse); ``offset`` = p_WO − p_WT, from the
    gripper to the object of the current context (the blackboard's "move closer to what",
    ISAC §III.A). On "closer" / "a little closer" the distance
    s = min(mamdani_displacement(offset), ‖offset‖ − standoff) (≥ 0) is to be travelled
    toward the object, on "away" s = mamdani_displacement(offset) away from it. The move is
    then executed at the current speed: ``velocity`` = speed · direction until s is covered
    (the last bin covers the remainder). "faster"/"slower" scale the speed by
    ``speed_factor`` within ``speed_limits``; "stop" ends the move; "trigger" makes
    ``trigger`` 1 for one bin. Updated every ``bin_s`` (state outputs).
    """

    def __init__(self, params: FuzzyParams | None = None):
        super().__init__()
        self._params = params = params or FuzzyParams()
        params.check()
        d = params.dims
        self._command = self.DeclareVectorInputPort(name="command", size=1)
        self._offset = self.DeclareVectorInputPort(name="offset", size=d)
        self._v_state = self.DeclareDiscreteState(num_state_variables=d)
        self._trig_state = self.DeclareDiscreteState(num_state_variables=1)
        # [remaining move (dims), speed, last command code]
        self._internal = self.DeclareDiscreteState(
            vector=np.concatenate([np.zeros(d), [params.speed_mps, 0.0]]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.bin_s, offset_sec=0.0,
                                                update=self._update)
        self._velocity = self.DeclareStateOutputPort(name="velocity", state_index=self._v_state)
        self._trigger = self.DeclareStateOutputPort(name="trigger",
                                                    state_index=self._trig_state)

    @property
    def params(self) -> FuzzyParams:
        return self._params

    def get_input_port_command(self):
        return self._command

    def get_input_port_offset(self):
        return self._offset

    def get_output_port_velocity(self):
        return self._velocity

    def get_output_port_trigger(self):
        return self._trigger

    def displacement(self, code: int, offset) -> np.ndarray:
        """The move (vector, m) a closer/little-closer/away command asks for at ``offset``."""
        p = self._params
        offset = np.asarray(offset, dtype=float)
        dist = float(np.linalg.norm(offset))
        if not np.isfinite(dist) or dist == 0.0 or code not in _RULE_KEYS:
            return np.zeros(p.dims)
        s = mamdani_displacement(p, _RULE_KEYS[code], dist)
        if code == VoiceCommand.AWAY:
            return -s * offset / dist
        return min(s, max(dist - p.standoff_m, 0.0)) * offset / dist

    def _update(self, context, discrete_state):
        p = self._params
        d = p.dims
        internal = context.get_discrete_state(self._internal).get_value()
        remaining, speed, last = internal[:d].copy(), float(internal[d]), int(internal[d + 1])
        raw = float(self._command.Eval(context)[0])
        code = int(round(raw)) if np.isfinite(raw) and abs(raw) < 1e6 else 0
        if code not in VoiceCommand._value2member_map_:
            code = VoiceCommand.NONE
        trigger = 0.0
        if code != last and code != VoiceCommand.NONE:
            if code in _RULE_KEYS:
                remaining = self.displacement(code, self._offset.Eval(context))
            elif code == VoiceCommand.FASTER:
                speed = min(speed * p.speed_factor, p.speed_limits[1])
            elif code == VoiceCommand.SLOWER:
                speed = max(speed / p.speed_factor, p.speed_limits[0])
            elif code == VoiceCommand.STOP:
                remaining = np.zeros(d)
            elif code == VoiceCommand.TRIGGER:
                trigger = 1.0
        left = float(np.linalg.norm(remaining))
        step = min(speed * p.bin_s, left)
        v = remaining / left * (step / p.bin_s) if left > 0 else np.zeros(d)
        remaining = remaining - v * p.bin_s if left > step else np.zeros(d)
        discrete_state.get_mutable_vector(self._internal).SetFromVector(
            np.concatenate([remaining, [speed, code]]))
        discrete_state.get_mutable_vector(self._v_state).SetFromVector(v)
        discrete_state.get_mutable_vector(self._trig_state).SetAtIndex(0, trigger)
