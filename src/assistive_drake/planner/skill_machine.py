"""The skill machine's core, shared by the runners of skill libraries (the assistive planner and
the fetch's sequencer, DESIGN §5.4): the named layout of a runner's numeric state, its modes
(free modes, the library's skills, a stop), the user's feedback codes, the causes of a fault,
the transition record and the skills' exit logic (``after_s``, ``held_s``, timeout and grasp
exits). A runner adds only what its skills do (motions, servos) and its own exit conditions.

This module sits below :mod:`.skills` (the library's checks refuse skill names that are
modes here), so it reads skills without importing them: a skill is anything with ``exits``
(each with ``condition``, ``next``, ``after_s``, ``held_s``), ``cause()``, ``hand`` and
``grasp_force``, as :class:`~.skills.Skill` has.
"""

import enum
import typing

import numpy as np

from ..hand.friction_cone_grasp_check import GraspState
from ..hand.hand_driver import HandMode
from ..safety.fuzzy_fault_identifier import ACTUATOR_FAILURE, SENSOR_FAILURE

__all__ = ["FAULT_NAMES", "FREE", "FREE_MODES", "GRASP_EXITS", "MOVE", "MOVE_WITH_OBJECT",
           "RecordLog", "SAFE_STOP", "SkillModes", "StateLayout", "Suggestion",
           "TIME_TOLERANCE", "Transition", "WAIT", "fault_cause", "first_exit",
           "grasp_condition", "grasp_name", "hand_command"]

FREE = "free"
"""The target of an exit that returns to free control (the runner's free mode: MOVE or
MOVE_WITH_OBJECT for the planner, WAIT for the sequencer)."""
MOVE = "MOVE"
"""Free velocity control, hand empty."""
MOVE_WITH_OBJECT = "MOVE_WITH_OBJECT"
"""Free velocity control, holding the object."""
FREE_MODES = (MOVE, MOVE_WITH_OBJECT)
"""The assistive planner's free modes, in mode-index order."""
SAFE_STOP = "SAFE_STOP"
"""The mode a fault of the arm leaves only by an explicit reset."""
WAIT = "WAIT_FOR_GESTURE"
"""The sequencer's free mode: waiting for the trigger (the user's gesture)."""

TIME_TOLERANCE = 1e-9
"""Slack of the ``after_s`` and ``held_s`` comparisons, s: the update times are multiples of
the period in floating point, and the time between two of them k periods apart may fall short
of k periods by a rounding error (0.8 s at 50 Hz from 0.04 s: 0.7999999999999999 s); an exit
due then must not wait a period more."""

GRASP_EXITS = ("grasp_valid", "grasp_invalid")
"""The exit conditions on the friction-cone grasp check."""

FAULT_NAMES = {SENSOR_FAILURE: "sensor failure", ACTUATOR_FAILURE: "actuator failure"}
"""The health monitor's fault codes as a transition's cause names them."""


class Suggestion(enum.IntEnum):
    """The codes of the ``suggestion`` output that name no skill (a skill is its index ≥ 0):
    the user's feedback."""
    NONE = -1
    """A trigger would start nothing."""
    STOPPED = -2
    """Stopped by a fault (``SAFE_STOP``): only a reset continues."""
    HMI_STALE = -3
    """The HMI's link has timed out: the arm stops until it comes back."""


def fault_cause(fault: float) -> str:
    """The recorded cause of a stop by the health monitor's non-zero ``fault`` code."""
    return f"sensor: {FAULT_NAMES.get(int(fault), 'fault')}"


class Transition(typing.NamedTuple):
    """One mode change of a runner: when, from which mode to which, and who caused it."""
    t: float
    source: str
    """The mode left."""
    target: str
    """The mode entered."""
    cause: str
    """``user: trigger …`` / ``user: reset`` or ``sensor: <exit> …`` (grasp check, contact,
    position, timeout, sudden motion, a servo's thresholds, a fault)."""


class RecordLog(tuple):
    """An append-only record of immutable entries, kept in abstract state: Drake clones
    abstract state at every update (``copy.deepcopy`` for Python values), which walked the
    whole growing tuple at every period; immutable, it is its own copy."""

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self

    def __add__(self, other):
        return RecordLog(tuple.__add__(self, other))


class StateLayout:
    """Names for the slots of one flat numeric state vector (one discrete group: ``Linearize``
    needs one group with one period, DESIGN §3).

    Each slot is a scalar (given by its name: ``layout.mode`` is an index) or a vector (given
    as ``(name, size)``: ``layout.hand`` is a slice, whatever its size, so ``x[layout.hand]``
    is always a view), in the order given, without gaps.
    """

    def __init__(self, *slots: str | tuple[str, int]):
        self._slots: dict[str, slice] = {}
        self._scalars: set[str] = set()
        start = 0
        for slot in slots:
            name, size = (slot, 1) if isinstance(slot, str) else slot
            if name in self._slots or name.startswith("_") or hasattr(StateLayout, name):
                raise ValueError(f"StateLayout: slot name {name!r} repeats or is reserved")
            if size < 0:
                raise ValueError(f"StateLayout: slot {name!r}: size {size} < 0")
            if isinstance(slot, str):
                self._scalars.add(name)
            self._slots[name] = slice(start, start + size)
            start += size
        self._size = start

    def __getattr__(self, name: str) -> int | slice:
        slots = self.__dict__.get("_slots", {})
        if name not in slots:
            raise AttributeError(f"StateLayout has no slot {name!r}")
        return slots[name].start if name in self._scalars else slots[name]

    def __dir__(self):
        return list(super().__dir__()) + list(self._slots)

    @property
    def size(self) -> int:
        """The length of the state vector."""
        return self._size

    @property
    def slots(self) -> dict[str, slice]:
        """Every slot's range in the vector, by name, in order (a scalar's has length 1)."""
        return dict(self._slots)

    def vector(self, **values) -> np.ndarray:
        """A state vector: zero, but the named slots set to ``values``."""
        x = np.zeros(self._size)
        for name, value in values.items():
            x[getattr(self, name)] = value
        return x


class SkillModes:
    """A runner's modes, index ↔ name: its ``free`` modes, then the library's ``skills`` (skill
    i is mode ``len(free) + i``), then its ``stops`` (modes outside the library and free
    control, e.g. ``SAFE_STOP``). Names are looked up in their own group, so a skill named
    like a stop mode is still its skill."""

    def __init__(self, free: typing.Sequence[str], skills: typing.Sequence[str],
                 stops: typing.Sequence[str] = ()):
        self._free, self._skills, self._stops = list(free), list(skills), list(stops)
        self._names = self._free + self._skills + self._stops

    @property
    def names(self) -> list[str]:
        """Mode index → name."""
        return list(self._names)

    def name(self, mode: int) -> str:
        return self._names[mode]

    def free(self, name: str) -> int:
        """The free mode ``name``."""
        return self._free.index(name)

    def stop(self, name: str) -> int:
        """The stop mode ``name``."""
        return len(self._free) + len(self._skills) + self._stops.index(name)

    def is_free(self, mode: int) -> bool:
        """Whether ``mode`` is free control (no skill runs; the trigger may start one)."""
        return mode < len(self._free)

    def skill(self, mode: int) -> int | None:
        """The library's index of the skill ``mode`` runs (None: a free or stop mode)."""
        i = mode - len(self._free)
        return i if 0 <= i < len(self._skills) else None

    def of_skill(self, index: int) -> int:
        """The mode that runs the library's skill ``index``."""
        return len(self._free) + index

    def target(self, name: str, free: int) -> int:
        """The mode an exit to ``name`` (a skill, or :data:`FREE`) enters; ``free`` is the
        free mode to return to."""
        return free if name == FREE else self.of_skill(self._skills.index(name))


def grasp_name(value: float) -> str:
    """The grasp check's state ``value`` by name (its number if it names none)."""
    try:
        return GraspState(int(round(value))).name
    except (ValueError, OverflowError):
        return str(value)


def grasp_condition(kind: str, grasp_state: float) -> tuple[bool, str]:
    """Whether the grasp exit ``kind`` (``grasp_valid``: the check says VALID;
    ``grasp_invalid``: anything else, NaN included) holds for ``grasp_state``, and the
    cause's detail."""
    valid = bool(np.isfinite(grasp_state)) and int(round(grasp_state)) == GraspState.VALID
    return valid == (kind == "grasp_valid"), f"({grasp_name(grasp_state)})"


def first_exit(skill, t: float, t_enter: float,
               sensed: typing.Callable[[str], tuple[bool, str]],
               grasp_state: typing.Callable[[], float],
               held: np.ndarray | None = None) -> tuple[typing.Any, str] | None:
    """The first exit of ``skill`` (entered at ``t_enter``) taken at ``t``, with its recorded
    cause; None if none is.

    Exits are checked in order. Each is checked only once the skill has run its ``after_s``;
    ``timeout`` then holds, the grasp exits ask :func:`grasp_condition` (``grasp_state()`` is
    evaluated only for them) and every other condition asks the runner's ``sensed(kind)``
    (whether it holds, the cause's detail). An exit with ``held_s`` is taken once its
    condition has held that long without a break: ``held[k]`` is since when exit k's has
    held (−1: it does not), updated in place; a runner without ``held`` refuses ``held_s``.
    """
    elapsed = t - t_enter
    for k, e in enumerate(skill.exits):
        holds, detail = False, ""
        if elapsed >= e.after_s - TIME_TOLERANCE:
            if e.condition == "timeout":
                holds, detail = True, f"after {elapsed:.2f} s"
            elif e.condition in GRASP_EXITS:
                holds, detail = grasp_condition(e.condition, grasp_state())
            else:
                holds, detail = sensed(e.condition)
        if e.held_s > 0:
            if not holds:
                held[k] = -1.0
                continue
            if held[k] < 0:
                held[k] = t
            if t - held[k] < e.held_s - TIME_TOLERANCE:
                continue
            detail = f"{detail} for {e.held_s:g} s"
        if holds:
            return e, skill.cause(e, detail)
    return None


def hand_command(skill) -> list[float] | None:
    """The hand command ``[HandMode, force]`` ``skill`` gives at its start (None: the hand
    keeps its command)."""
    if skill.hand == "grasp":
        return [float(HandMode.GRASP), skill.grasp_force]
    if skill.hand == "open":
        return [float(HandMode.OPEN), 0.0]
    return None
