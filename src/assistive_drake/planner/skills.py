"""Skill libraries: skills as data (DESIGN §5.4, paper Figs. 6, 7).

A skill is a small motion generator (a TCP velocity, an orientation goal, a visual servo, a
hand command), the situation in which a user trigger starts it (``when``), and its exits, each
a condition and the next skill (``free``: back to free velocity control, or to waiting). Adding
a skill is adding an entry to a library file (``planner/*.skills.yaml``); the runner's code
does not change. Two runners read libraries: the assistive planner (``assisted``, ``manual``)
and the fetch's sequencer (``fetch``: servos, final skills); each refuses, with
:meth:`SkillLibrary.refuse`, what it cannot run.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import math
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load

from ..typed_yaml import load_typed
from ..validation import ScenarioError, check_choice, check_number, check_schema
from .skill_machine import FREE, FREE_MODES, MOVE, MOVE_WITH_OBJECT, SAFE_STOP

__all__ = ["EXIT_KINDS", "SERVO_EXITS", "Skill", "SkillExit", "SkillLibrary", "SkillWhen",
           "library_path", "load_library"]

#: Exit conditions and the cause a transition by each is recorded with.
EXIT_KINDS = {
    "trigger": "user",              # the decoded trigger fired
    "grasp_valid": "sensor",        # the friction-cone grasp check says VALID
    "grasp_invalid": "sensor",      # … anything but VALID
    "contact": "sensor",            # the collision detector reports contact
    "position": "sensor",           # the motion reached its distance and orientation goal
    "timeout": "sensor",            # the skill has run after_s
    "sudden_motion": "sensor",      # the face tracker saw the head move toward the arm
    "base_done": "sensor",          # the base servo is within Algorithm 2's thresholds
    "arm_done": "sensor",           # the arm servo is within Algorithm 3's thresholds
}
#: The exits of a servo skill: the servo's done flag.
SERVO_EXITS = {"base_done": "base", "arm_done": "arm"}

_TARGETS = ("", "object", "mouth", "place")


@dataclasses.dataclass(frozen=True)
class SkillWhen:
    """The situation in which a user trigger starts the skill (all given conditions hold)."""
    holding: typing.Optional[bool] = None
    """The planner holds the object (a valid grasp was lifted, not yet released)."""
    hand_closed: typing.Optional[bool] = None
    """The hand's last command was a grasp."""
    near: str = ""
    """``object`` (the grasp point), ``mouth`` (the drink pose), ``place`` (above the place
    target) or empty (anywhere)."""
    radius: float = 0.05
    """How near, m (horizontal distance: the participant controls the plane)."""


@dataclasses.dataclass(frozen=True)
class SkillExit:
    condition: str = "timeout"
    """One of :data:`EXIT_KINDS`."""
    next: str = FREE
    """The skill to start, or ``free``."""
    after_s: float = 0.0
    """The condition is checked only once the skill has run this long, s."""
    held_s: float = 0.0
    """The condition must have held this long without a break, s (0: at once)."""


@dataclasses.dataclass(frozen=True)
class Skill:
    name: str = ""
    description: str = ""
    when: typing.Optional[SkillWhen] = None
    """A user trigger starts the skill in this situation; None: only another skill's exit."""
    velocity: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """TCP velocity, m/s, in ``frame``."""
    frame: str = "world"
    """``world``, or ``tcp`` (the hand's axes at the skill's start: x up, z the approach)."""
    distance: float = 0.0
    """The ``position`` exit needs the TCP to have moved this far, m (0: no distance goal)."""
    orientation: str = "keep"
    """``keep`` (no rotation), ``upright`` (back to the hand's orientation at the grasp) or
    ``tilt`` (the upright orientation turned ``tilt_deg`` about ``tilt_axis``)."""
    tilt_deg: float = 0.0
    tilt_axis: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0, 0.0])
    """World axis of the tilt (+y: the bottle's top toward the user at +x)."""
    angular_speed: float = 0.6
    """Largest turning rate toward the orientation goal, rad/s."""
    tolerance_deg: float = 2.0
    """The orientation goal is reached within this angle."""
    hand: str = "keep"
    """``keep``, ``open`` or ``grasp`` (commanded when the skill starts)."""
    grasp_force: float = 2.0
    """Fingertip force of a ``grasp`` hand command, N."""
    payload: str = "keep"
    """``set`` (the object's mass becomes the arm's payload: holding), ``clear`` or ``keep``,
    when the skill starts."""
    release_block: bool = False
    """While the skill runs, the kernel forgets the direction a past contact blocked
    (``arm.release_block``): the contact is resolved, e.g. the bottle the hand pushed while
    aligning is held by a valid grasp now. A contact during the skill still stops the arm."""
    servo: str = "none"
    """``base`` or ``arm``: the motion is a visual servo to a goal its runner computes (the
    fetch: the base goal from the object's pose, the hand goal at the grasp); ``none``."""
    standoff_m: float = 0.0
    """``servo: arm``: the hand goal this far back along the approach from the grasp, m."""
    lift_m: float = 0.0
    """``servo: arm``: the hand goal this far above the grasp, m."""
    outcome: str = "none"
    """``success`` or ``failure``: the sequence ends in this skill (it has no exits)."""
    exits: typing.List[SkillExit] = dataclasses.field(default_factory=list)
    """Checked in order every planner period; the first that holds is taken."""

    def check(self, where: str, key: str, names: set) -> None:
        # The planners' own modes: a skill named like one would read as it in every log and
        # figure (the timeline draws SAFE_STOP as the stop after a fault, not as a skill).
        # The fetch's waiting mode is refused by the fetch sequencer, which has it.
        if not self.name or self.name in (FREE, *FREE_MODES, SAFE_STOP):
            raise ScenarioError(f"{where}: {key}.name: expected a skill name other than "
                                f"{FREE!r}, MOVE, MOVE_WITH_OBJECT and {SAFE_STOP}, "
                                f"got {self.name!r}")
        if len(self.velocity) != 3 or len(self.tilt_axis) != 3:
            raise ScenarioError(f"{where}: {key}: velocity and tilt_axis need 3 numbers")
        for i, v in enumerate(self.velocity):
            check_number(where, f"{key}.velocity[{i}]", v, low=-0.25, high=0.25)
        if self.orientation == "tilt" and math.hypot(*self.tilt_axis) < 1e-9:
            raise ScenarioError(f"{where}: {key}.tilt_axis: expected a non-zero axis")
        check_choice(where, f"{key}.frame", self.frame, ("world", "tcp"))
        check_choice(where, f"{key}.orientation", self.orientation, ("keep", "upright", "tilt"))
        check_choice(where, f"{key}.hand", self.hand, ("keep", "open", "grasp"))
        check_choice(where, f"{key}.payload", self.payload, ("keep", "set", "clear"))
        check_number(where, f"{key}.distance", self.distance, low=0.0, high=1.0)
        check_number(where, f"{key}.tilt_deg", self.tilt_deg, low=-120.0, high=120.0)
        check_number(where, f"{key}.angular_speed", self.angular_speed, low=0.0,
                     low_open=True, high=3.0)
        check_number(where, f"{key}.tolerance_deg", self.tolerance_deg, low=0.0,
                     low_open=True, high=30.0)
        check_number(where, f"{key}.grasp_force", self.grasp_force, low=0.0, high=20.0)
        if self.when is not None:
            check_choice(where, f"{key}.when.near", self.when.near, _TARGETS)
            check_number(where, f"{key}.when.radius", self.when.radius, low=0.0,
                         low_open=True, high=1.0)
        check_choice(where, f"{key}.servo", self.servo, ("none", "base", "arm"))
        for name in ("standoff_m", "lift_m"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, high=0.5)
            if getattr(self, name) and self.servo != "arm":
                raise ScenarioError(f"{where}: {key}.{name}: only for servo: arm")
        check_choice(where, f"{key}.outcome", self.outcome, ("none", "success", "failure"))
        if self.outcome != "none" and self.exits:
            raise ScenarioError(f"{where}: {key}.exits: a skill with an outcome is final: "
                                f"no exits")
        if self.outcome == "none" and not self.exits:
            raise ScenarioError(f"{where}: {key}.exits: a skill needs at least one exit")
        for i, e in enumerate(self.exits):
            check_choice(where, f"{key}.exits[{i}].condition", e.condition, tuple(EXIT_KINDS))
            check_number(where, f"{key}.exits[{i}].after_s", e.after_s, low=0.0, high=600.0)
            check_number(where, f"{key}.exits[{i}].held_s", e.held_s, low=0.0, high=600.0)
            servo = SERVO_EXITS.get(e.condition)
            if servo is not None and self.servo != servo:
                raise ScenarioError(f"{where}: {key}.exits[{i}].condition: {e.condition} "
                                    f"needs servo: {servo}")
            if e.next != FREE and e.next not in names:
                raise ScenarioError(f"{where}: {key}.exits[{i}].next: no skill named "
                                    f"{e.next!r} (skills: {', '.join(sorted(names))}, {FREE})")

    def cause(self, exit_: SkillExit, detail: str = "") -> str:
        """The cause recorded for a transition by ``exit_``: ``user: …`` or ``sensor: …``."""
        text = f"{EXIT_KINDS[exit_.condition]}: {exit_.condition}"
        return f"{text} {detail}" if detail else text


@dataclasses.dataclass(frozen=True)
class SkillLibrary:
    """The skills a planner knows, in the order a trigger's candidates are tried."""
    description: str = ""
    skills: typing.List[Skill] = dataclasses.field(default_factory=list)

    def check(self, where: str, key: str = "skills") -> None:
        names = [s.name for s in self.skills]
        if not names:
            raise ScenarioError(f"{where}: {key}: expected at least one skill")
        duplicate = sorted({n for n in names if names.count(n) > 1})
        if duplicate:
            raise ScenarioError(f"{where}: {key}: skill names repeat: {', '.join(duplicate)}")
        for i, skill in enumerate(self.skills):
            skill.check(where, f"{key}[{i}] ({skill.name or '?'})", set(names))
        if not any(s.when is not None for s in self.skills):
            raise ScenarioError(f"{where}: {key}: no skill has a 'when': no trigger could "
                                f"start anything")

    def refuse(self, runner: str, fields=(), conditions=(), key: str = "skills") -> None:
        """One-line ScenarioError naming the first skill and field that ``runner`` cannot
        run: one of ``fields`` set away from its default (``when.near``, ``exits.held_s``:
        of the skill's ``when``, of each exit) or an exit on one of ``conditions``."""
        for i, skill in enumerate(self.skills):
            at = f"{runner}: {key}[{i}] ({skill.name})"
            for name in fields:
                part, _, attr = name.rpartition(".")
                owners = {"": [("", skill)],
                          "when": [("when.", skill.when)] if skill.when else [],
                          "exits": [(f"exits[{j}].", e) for j, e in enumerate(skill.exits)]}
                for prefix, owner in owners[part]:
                    value = getattr(owner, attr)
                    if value != _default(type(owner), attr):
                        raise ScenarioError(f"{at}.{prefix}{attr}: not supported by {runner} "
                                            f"(got {value!r})")
            for j, e in enumerate(skill.exits):
                if e.condition in conditions:
                    raise ScenarioError(f"{at}.exits[{j}].condition: not supported by "
                                        f"{runner} (got {e.condition!r})")

    def index(self, name: str) -> int:
        for i, s in enumerate(self.skills):
            if s.name == name:
                return i
        raise KeyError(f"no skill named {name!r}")

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.skills]

    def edges(self) -> list[tuple[str, str, str]]:
        """(from, to, label) of the state machine: triggers from the free modes and exits."""
        edges = []
        for s in self.skills:
            if s.when is not None:
                source = {True: MOVE_WITH_OBJECT, False: MOVE}.get(s.when.holding, FREE)
                near = f" near {s.when.near}" if s.when.near else ""
                edges.append((source, s.name, f"trigger{near}"))
            for e in s.exits:
                edges.append((s.name, e.next, e.condition))
        return edges


def _default(cls, name: str):
    field = {f.name: f for f in dataclasses.fields(cls)}[name]
    return field.default if field.default is not dataclasses.MISSING else field.default_factory()


def library_path(name: str) -> Path:
    """A library shipped with the package (``assisted``, ``fetch``, ``manual``) or a path to a
    ``*.skills.yaml`` file."""
    path = Path(name)
    if path.suffix in (".yaml", ".yml"):
        return path
    return Path(__file__).parent / f"{name}.skills.yaml"


def load_library(name: str, where: str = "") -> SkillLibrary:
    """Loads and checks a skill library (one-line ScenarioError on any mistake)."""
    path = library_path(name)
    where = where or str(path)
    if not path.is_file():
        shipped = sorted(p.name.removesuffix(".skills.yaml")
                         for p in Path(__file__).parent.glob("*.skills.yaml"))
        raise ScenarioError(f"{where}: planner.skills: no skill library {name!r} (shipped: "
                            f"{', '.join(shipped)}; or a path to a .skills.yaml file)")
    text = path.read_text()
    try:
        raw = yaml_load(data=text)
        check_schema(SkillLibrary, raw, str(path), path="")
        library = load_typed(SkillLibrary, raw)
    except RuntimeError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ScenarioError(f"{path}: {first}") from None
    library.check(str(path))
    return library
