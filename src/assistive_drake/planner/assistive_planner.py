"""The assistive planner: free velocity control and skills from a library (DESIGN §5.4)."""

# No `from __future__ import annotations`: yaml_load_typed reads PlannerParams' real types.
import dataclasses
import logging
import math
import typing

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import Value
from pydrake.math import RotationMatrix
from pydrake.systems.framework import BasicVector, LeafSystem, NumericParameterIndex

from ..hand.hand_driver import HandMode
from ..validation import ScenarioError, check_number, check_numbers
from .skill_machine import (FREE, FREE_MODES, MOVE, MOVE_WITH_OBJECT, SAFE_STOP, RecordLog,
                            SkillModes, StateLayout, Suggestion, Transition, fault_cause,
                            first_exit, hand_command)
from .skills import Skill, SkillLibrary

__all__ = ["AssistivePlanner", "PlannerEvent", "PlannerParams"]

_log = logging.getLogger(__name__)


class PlannerEvent(typing.NamedTuple):
    """Something the planner did not do, and why (a trigger where no skill applies)."""
    t: float
    mode: str
    message: str


@dataclasses.dataclass(frozen=True)
class PlannerParams:
    """Parameters of :class:`AssistivePlanner` (the skills come from a library)."""
    dims: int = 2
    """Decoded velocity components: 2 (parallel to the table, the skills do the vertical) or
    3."""
    place: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    """The place target (world, m): where the object goes back to (``near: place``)."""
    drink_offset: typing.List[float] = dataclasses.field(
        default_factory=lambda: [-0.14, 0.0, -0.11])
    """The drink pose of the TCP relative to the mouth (world, m): the bottle's top just in
    front of the lips (``near: mouth``)."""
    payload_ramp_s: float = 0.3
    """The object's mass enters (leaves) the arm's payload over this time, s."""
    orientation_gain: float = 2.0
    """Turning rate per radian of orientation error of a skill's orientation goal, 1/s."""
    position_tolerance: float = 0.003
    """A skill's distance goal is reached this close, m."""
    period: float = 0.02
    """Update period, s (50 Hz: the HMI's bins)."""

    def check(self, where: str = "PlannerParams", key: str = "planner") -> None:
        if self.dims not in (2, 3):
            raise ScenarioError(f"{where}: {key}.dims: expected 2 or 3, got {self.dims}")
        for name in ("place", "drink_offset"):
            value = getattr(self, name)
            check_numbers(where, f"{key}.{name}", value, 3, low=-3.0, high=3.0)
        for name in ("orientation_gain", "position_tolerance", "period"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        check_number(where, f"{key}.payload_ramp_s", self.payload_ramp_s, low=0.0, high=5.0)


def _rotation(q) -> RotationMatrix:
    q = np.asarray(q, dtype=float)
    return RotationMatrix(Quaternion(q / np.linalg.norm(q)))


def _rotation_vector(R: RotationMatrix) -> np.ndarray:
    """The axis·angle of R (world)."""
    aa = R.ToAngleAxis()
    return aa.axis() * aa.angle()


class AssistivePlanner(LeafSystem):
    """Free velocity control and skills, as the robot's situation and the user's trigger say.

    .. pydrake_system::

        name: AssistivePlanner
        input_ports:
        - velocity
        - trigger
        - X_WT
        - contact
        - grasp_state
        - p_WObject
        - p_WMouth (optional)
        - sudden_motion (optional)
        - fault (optional)
        - reset (optional)
        - hmi_stale (optional)
        - p_WObjects (optional)
        output_ports:
        - V_WT_commanded
        - hand_command
        - payload_kg
        - release_block
        - suggestion
        - mode
        - targets

    Modes: 0 ``MOVE`` (free control, hand empty), 1 ``MOVE_WITH_OBJECT`` (free control,
    holding), 2 + i the library's skill i, and last ``SAFE_STOP``. Every ``period`` (50 Hz):

    * A non-zero ``fault`` (the arm's health monitor: 2 sensor, 4 actuator failure) enters
      ``SAFE_STOP`` from any mode: no commanded motion (the kernel holds its pose, gravity
      compensated), the hand keeps its command (a grasped object stays grasped), the
      payload stays, and ``suggestion`` is :attr:`~.skill_machine.Suggestion.STOPPED`
      (−2, the user's feedback). Only a rising
      ``reset`` while ``fault`` is 0 (the monitor reset first) leaves it, to free control;
      triggers and the decoded velocity are ignored.

    * In a free mode the decoded ``velocity`` (``dims`` components, world; non-finite: zero,
      counted) passes to ``V_WT_commanded``; a rising ``trigger`` starts the first skill of
      the library whose ``when`` holds — holding or not, hand closed or not, the TCP within
      ``radius`` (horizontally) of the object's grasp point ``p_WObject``, the drink pose
      (``p_WMouth`` + ``drink_offset``) or the place target. A trigger where no skill
      applies does nothing; it is recorded as a :class:`PlannerEvent` and logged.
      With ``candidates`` (several objects on the table, ``p_WObjects`` their grasp points
      in that order) ``near: object`` holds near any of them — the planner does not know
      which one the user wants — and a skill that starts the hand's grasp grasps the nearest
      (:meth:`grasped`; its transition's cause names it), whose mass becomes the payload.
    * In a skill the decoded velocity is not passed: ``V_WT_commanded`` is the skill's motion
      — its velocity (world, or the hand's axes at the skill's start) and, for an orientation
      goal, ω = min(k‖e‖, ω_max) e/‖e‖ with e the rotation vector of R_goal Rᵀ (R_goal the
      hand's orientation at the last grasp, ``upright``, or that turned ``tilt_deg`` about
      ``tilt_axis``). Its exits are checked in order (each once the skill has run
      ``after_s``; :func:`~.skill_machine.first_exit`); the first that holds starts its
      ``next`` skill or returns to free control.
      ``position`` holds when the TCP has moved ``distance`` (within ``position_tolerance``)
      and the orientation goal is reached within ``tolerance_deg``.
    * A skill's hand command (``[HandMode, force]``) and payload change (``set``: holding,
      ``clear``) apply when it starts. ``payload_kg`` ramps between 0 and the object's mass
      (a numeric parameter: the fill is a run-time choice) over ``payload_ramp_s``, in
      steps of the planner's period (its value for the period ahead, held: the kernel's
      model changes only at the planner's updates).
      ``release_block`` is 1 while a skill with ``release_block`` runs (the kernel forgets
      the direction an earlier contact blocked: the lift after a valid grasp).

    ``suggestion`` is the index of the skill a trigger would start now (a
    :class:`~.skill_machine.Suggestion` where none: ``NONE`` −1; ``HMI_STALE`` −3 in free
    control while ``hmi_stale`` says the HMI's link has timed out: the arm stops, the user
    is told), the user's feedback; ``mode`` the mode's index; ``targets`` [object, drink
    pose, place] (9, NaN where unknown). Mode, skill start (time, pose), hand command,
    holding, the counters (named slots of one discrete vector,
    :class:`~.skill_machine.StateLayout`) and the records of transitions
    (:class:`~.skill_machine.Transition`) and ignored triggers (:class:`PlannerEvent`) are
    all state in the context (DESIGN §3).
    """

    def __init__(self, library: SkillLibrary, params: PlannerParams | None = None,
                 object_mass: float | typing.Sequence[float] = 0.0,
                 candidates: typing.Sequence[str] = ()):
        super().__init__()
        self._params = params = params if params is not None else PlannerParams()
        params.check()
        library.check("AssistivePlanner", "skills")
        # Servos (and their exits), held exits and final skills are the fetch sequencer's.
        library.refuse("AssistivePlanner", fields=("servo", "outcome", "exits.held_s"))
        self._candidates = list(candidates)
        masses = np.atleast_1d(np.asarray(object_mass, dtype=float))
        if self._candidates and masses.size == 1:
            masses = np.full(len(self._candidates), masses[0])
        if masses.size != max(len(self._candidates), 1):
            raise ScenarioError(f"AssistivePlanner: object_mass: expected one mass per "
                                f"candidate ({len(self._candidates)}), got {masses.size}")
        for i, m in enumerate(masses):
            check_number("AssistivePlanner", f"object_mass[{i}]", float(m), low=0.0,
                         high=10.0)
        self._library = library
        self._skills: list[Skill] = list(library.skills)
        self._modes = SkillModes(FREE_MODES, library.names, (SAFE_STOP,))
        self._safe = self._modes.stop(SAFE_STOP)
        self._inputs = {}
        for name, size in (("velocity", params.dims), ("trigger", 1), ("X_WT", 7),
                           ("contact", 1), ("grasp_state", 1), ("p_WObject", 3),
                           ("p_WMouth", 3), ("sudden_motion", 1), ("fault", 1),
                           ("reset", 1), ("hmi_stale", 1)):
            self._inputs[name] = self.DeclareVectorInputPort(name=name, size=size)
        if self._candidates:
            self._inputs["p_WObjects"] = self.DeclareVectorInputPort(
                name="p_WObjects", size=3 * len(self._candidates))
        # The skill's start (time, TCP pose), the orientation the object was grasped in, the
        # hand command and whether it closed, holding (since t_payload), the inputs' last
        # levels (for their rising edges), the counters, the suggestion, the skill's twist
        # and the payload's fraction for the period ahead.
        self._layout = L = StateLayout(
            "mode", "t_enter", ("p_start", 3), ("q_start", 4), ("q_upright", 4), ("hand", 2),
            "holding", "t_payload", "hand_closed", "trigger_last", "ignored", "rejected",
            "suggestion", ("V", 6), "payload_fraction", "reset_last", "grasped")
        identity = [1.0, 0.0, 0.0, 0.0]
        self._state = self.DeclareDiscreteState(vector=L.vector(
            q_start=identity, q_upright=identity, hand=[float(HandMode.OPEN), 0.0],
            t_payload=-1e9, suggestion=float(Suggestion.NONE), grasped=-1.0))
        self._records = self.DeclareAbstractState(model_value=Value[object](RecordLog()))
        self._events = self.DeclareAbstractState(model_value=Value[object](RecordLog()))
        self._mass = self.DeclareNumericParameter(model_vector=BasicVector(masses))
        xd = {self.xd_ticket()}
        self._outputs = {
            "V_WT_commanded": self.DeclareVectorOutputPort(
                name="V_WT_commanded", size=6, calc=self._calc_V,
                prerequisites_of_calc={self.xd_ticket(),
                                       self._inputs["velocity"].ticket()}),
            "hand_command": self.DeclareVectorOutputPort(
                name="hand_command", size=2, calc=self._copy_calc(L.hand),
                prerequisites_of_calc=xd),
            "payload_kg": self.DeclareVectorOutputPort(
                name="payload_kg", size=1, calc=self._calc_payload,
                prerequisites_of_calc={self.xd_ticket(), self.numeric_parameter_ticket(
                    NumericParameterIndex(self._mass))}),
            "release_block": self.DeclareVectorOutputPort(
                name="release_block", size=1, calc=self._calc_release,
                prerequisites_of_calc=xd),
            "suggestion": self.DeclareVectorOutputPort(
                name="suggestion", size=1, calc=self._copy_calc(L.slots["suggestion"]),
                prerequisites_of_calc=xd),
            "mode": self.DeclareVectorOutputPort(
                name="mode", size=1, calc=self._copy_calc(L.slots["mode"]),
                prerequisites_of_calc=xd),
            "targets": self.DeclareVectorOutputPort(
                name="targets", size=9, calc=self._calc_targets,
                prerequisites_of_calc={self._inputs["p_WObject"].ticket(),
                                       self._inputs["p_WMouth"].ticket()}),
        }
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)

    # Accessors ------------------------------------------------------------------------------
    @property
    def params(self) -> PlannerParams:
        return self._params

    @property
    def library(self) -> SkillLibrary:
        return self._library

    @property
    def mode_names(self) -> list[str]:
        """Mode index → name: ``MOVE``, ``MOVE_WITH_OBJECT``, the skills, ``SAFE_STOP``."""
        return self._modes.names

    @property
    def state_layout(self) -> StateLayout:
        """The named slots of the discrete state (what a log of it holds where)."""
        return self._layout

    def get_input_port_velocity(self):
        return self._inputs["velocity"]

    def get_input_port_trigger(self):
        return self._inputs["trigger"]

    def get_input_port_X_WT(self):
        return self._inputs["X_WT"]

    def get_input_port_contact(self):
        return self._inputs["contact"]

    def get_input_port_grasp_state(self):
        return self._inputs["grasp_state"]

    def get_input_port_p_WObject(self):
        return self._inputs["p_WObject"]

    def get_input_port_p_WMouth(self):
        return self._inputs["p_WMouth"]

    def get_input_port_sudden_motion(self):
        return self._inputs["sudden_motion"]

    def get_input_port_fault(self):
        return self._inputs["fault"]

    def get_input_port_reset(self):
        return self._inputs["reset"]

    def get_input_port_hmi_stale(self):
        return self._inputs["hmi_stale"]

    def get_input_port_p_WObjects(self):
        """The candidates' grasp points (3 per candidate; only with ``candidates``)."""
        return self._inputs["p_WObjects"]

    @property
    def candidates(self) -> list[str]:
        return list(self._candidates)

    def grasped(self, context) -> str | None:
        """The candidate the hand last closed on (None: none yet, or no candidates)."""
        k = int(self._x(context)[self._layout.grasped])
        return self._candidates[k] if 0 <= k < len(self._candidates) else None

    def get_output_port_V_WT_commanded(self):
        return self._outputs["V_WT_commanded"]

    def get_output_port_hand_command(self):
        return self._outputs["hand_command"]

    def get_output_port_payload_kg(self):
        return self._outputs["payload_kg"]

    def get_output_port_release_block(self):
        return self._outputs["release_block"]

    def get_output_port_suggestion(self):
        return self._outputs["suggestion"]

    def get_output_port_mode(self):
        return self._outputs["mode"]

    def get_output_port_targets(self):
        return self._outputs["targets"]

    def object_mass_parameter(self, context) -> BasicVector:
        """The object's mass (kg; one per candidate), a parameter of this system's
        context."""
        return context.get_mutable_numeric_parameter(self._mass)

    def mode(self, context) -> str:
        """The name of the mode in ``context`` (this system's context)."""
        return self._modes.name(self._mode(self._x(context)))

    def transitions(self, context) -> tuple:
        """Every :class:`~.skill_machine.Transition` so far, oldest first."""
        return context.get_abstract_state(self._records).get_value()

    def events(self, context) -> tuple:
        """Every :class:`PlannerEvent` (ignored trigger) so far."""
        return context.get_abstract_state(self._events).get_value()

    def counters(self, context) -> dict:
        x = self._x(context)
        return {"ignored_triggers": int(x[self._layout.ignored]),
                "rejected_velocities": int(x[self._layout.rejected])}

    def suggestion(self, context) -> str | None:
        """The skill a trigger would start now (None: none)."""
        k = int(self._x(context)[self._layout.suggestion])
        return self._skills[k].name if k >= 0 else None

    # Outputs --------------------------------------------------------------------------------
    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _mode(self, x) -> int:
        return int(x[self._layout.mode])

    def _copy_calc(self, part: slice):
        def calc(context, output):
            output.SetFromVector(self._x(context)[part])
        return calc

    def _optional(self, context, name: str) -> float:
        """An optional scalar input's value (0 while unconnected or non-finite)."""
        port = self._inputs[name]
        if not port.HasValue(context):
            return 0.0
        value = float(port.Eval(context)[0])
        return value if math.isfinite(value) else 0.0

    def _free_velocity(self, context) -> np.ndarray | None:
        v = self._inputs["velocity"].Eval(context)
        if not np.all(np.isfinite(v)):
            return None
        V = np.zeros(6)
        V[3:3 + self._params.dims] = v
        return V

    def _calc_V(self, context, output):
        x = self._x(context)
        if self._modes.is_free(self._mode(x)):  # the decoded velocity (evaluated only here)
            V = self._free_velocity(context)
            output.SetFromVector(V if V is not None else np.zeros(6))
        else:
            output.SetFromVector(x[self._layout.V])

    def _calc_release(self, context, output):
        i = self._modes.skill(self._mode(self._x(context)))
        output.SetAtIndex(0, 1.0 if i is not None and self._skills[i].release_block else 0.0)

    def _calc_payload(self, context, output):
        x = self._x(context)
        k = max(int(x[self._layout.grasped]), 0)
        mass = context.get_numeric_parameter(self._mass).GetAtIndex(k)
        output.SetAtIndex(0, mass * x[self._layout.payload_fraction])

    def _payload_fraction(self, x, t) -> float:
        """The held fraction of the object's mass at t: a ramp of ``payload_ramp_s``."""
        L, ramp = self._layout, self._params.payload_ramp_s
        s = 1.0 if ramp <= 0 else min(1.0, max(0.0, (t - x[L.t_payload]) / ramp))
        return s if x[L.holding] > 0.5 else 1.0 - s

    def _targets(self, context) -> dict[str, np.ndarray]:
        nan = np.full(3, np.nan)
        obj = self._inputs["p_WObject"]
        mouth = self._inputs["p_WMouth"]
        p_obj = obj.Eval(context) if obj.HasValue(context) else nan
        p_mouth = (mouth.Eval(context) + self._params.drink_offset if mouth.HasValue(context)
                   else nan)
        return {"object": p_obj, "mouth": p_mouth, "place": np.asarray(self._params.place)}

    def _calc_targets(self, context, output):
        t = self._targets(context)
        output.SetFromVector(np.concatenate([t["object"], t["mouth"], t["place"]]))

    # Updates --------------------------------------------------------------------------------
    def _initialize(self, context, next_state):
        L = self._layout
        x = self._x(context).copy()
        q = self._inputs["X_WT"].Eval(context)[:4]
        x[L.q_upright] = x[L.q_start] = q
        x[L.suggestion] = self._applicable(context, x)
        next_state.get_mutable_discrete_state(self._state).SetFromVector(x)

    def _free_mode(self, x) -> int:
        """The free mode to return to: holding the object or not."""
        return self._modes.free(MOVE_WITH_OBJECT if x[self._layout.holding] > 0.5 else MOVE)

    def _applicable(self, context, x) -> int:
        """The first skill whose ``when`` holds now (:attr:`Suggestion.NONE`: none)."""
        L = self._layout
        p = self._inputs["X_WT"].Eval(context)[4:7]
        targets = None
        for i, skill in enumerate(self._skills):
            w = skill.when
            if w is None:
                continue
            if w.holding is not None and (x[L.holding] > 0.5) != w.holding:
                continue
            if w.hand_closed is not None and (x[L.hand_closed] > 0.5) != w.hand_closed:
                continue
            if w.near == "object" and self._candidates:
                d = self._candidate_distances(context, p)
                if not np.any(d <= w.radius):
                    continue
            elif w.near:
                targets = targets if targets is not None else self._targets(context)
                goal = targets[w.near]
                if not np.all(np.isfinite(goal)) or np.hypot(*(p[:2] - goal[:2])) > w.radius:
                    continue
            return i
        return Suggestion.NONE

    def _candidate_distances(self, context, p) -> np.ndarray:
        """The TCP's horizontal distance to each candidate (inf: unknown)."""
        goals = self._inputs["p_WObjects"].Eval(context).reshape(-1, 3)
        d = np.hypot(goals[:, 0] - p[0], goals[:, 1] - p[1])
        return np.where(np.isfinite(d), d, np.inf)

    def _motion(self, skill: Skill, x, X_WT) -> tuple[np.ndarray, float]:
        """The skill's commanded twist [ω; v] and its orientation error (rad)."""
        L = self._layout
        v = np.asarray(skill.velocity, dtype=float)
        if skill.frame == "tcp":
            v = _rotation(x[L.q_start]).matrix() @ v
        w, error = np.zeros(3), 0.0
        if skill.orientation != "keep":
            R_goal = _rotation(x[L.q_upright])
            if skill.orientation == "tilt":
                axis = np.asarray(skill.tilt_axis, dtype=float)
                aa = axis / np.linalg.norm(axis) * math.radians(skill.tilt_deg)
                R_goal = RotationMatrix(_rotvec_matrix(aa)).multiply(R_goal)
            e = _rotation_vector(R_goal.multiply(_rotation(X_WT[:4]).inverse()))
            error = float(np.linalg.norm(e))
            if error > 1e-9:
                w = e / error * min(self._params.orientation_gain * error, skill.angular_speed)
        return np.r_[w, v], error

    def _exit(self, context, skill: Skill, x, t, trigger: bool, X_WT,
              error: float) -> tuple[int, str] | None:
        """(next mode, cause) of the first exit of ``skill`` that holds, else None."""
        L = self._layout
        inputs = self._inputs

        def sensed(kind: str) -> tuple[bool, str]:
            if kind == "trigger":
                return trigger, ""
            if kind == "contact":
                return inputs["contact"].Eval(context)[0] >= 0.5, ""
            if kind == "sudden_motion":
                port = inputs["sudden_motion"]
                return port.HasValue(context) and port.Eval(context)[0] >= 0.5, ""
            # position
            moved = float(np.linalg.norm(X_WT[4:7] - x[L.p_start]))
            held = (moved >= skill.distance - self._params.position_tolerance
                    and error <= math.radians(skill.tolerance_deg))
            return held, f"({moved:.3f} m, {math.degrees(error):.1f}°)"

        found = first_exit(skill, t, x[L.t_enter], sensed,
                           lambda: inputs["grasp_state"].Eval(context)[0])
        if found is None:
            return None
        e, cause = found
        return self._modes.target(e.next, self._free_mode(x)), cause

    def _start(self, x, mode: int, t, X_WT, context=None) -> str:
        """Enters ``mode`` in ``x``: a skill's hand command, payload and start; free control and
        the stop command no motion."""
        L = self._layout
        x[L.t_enter] = t
        x[L.p_start] = X_WT[4:7]
        x[L.q_start] = X_WT[:4]
        x[L.mode] = float(mode)
        i = self._modes.skill(mode)
        if i is None:
            x[L.V] = 0.0
            return ""
        skill = self._skills[i]
        detail = ""
        if skill.hand == "grasp" and self._candidates and context is not None:
            d = self._candidate_distances(context, X_WT[4:7])
            k = int(np.argmin(d))
            x[L.grasped] = float(k) if np.isfinite(d[k]) else -1.0
            detail = f" ({self._candidates[k]})" if np.isfinite(d[k]) else ""
        hand = hand_command(skill)
        if hand is not None:
            x[L.hand] = hand
            x[L.hand_closed] = 1.0 if skill.hand == "grasp" else 0.0
        if skill.hand == "grasp":
            x[L.q_upright] = X_WT[:4]  # "upright" is the orientation the object was grasped in
        if skill.payload != "keep":
            holding = 1.0 if skill.payload == "set" else 0.0
            if x[L.holding] != holding:
                x[L.holding] = holding
                x[L.t_payload] = t
        x[L.V] = self._motion(skill, x, X_WT)[0]
        return detail

    def _suggestion(self, context, x) -> int:
        """The ``suggestion`` output's value after the update (see the class docstring)."""
        mode = self._mode(x)
        if mode == self._safe:
            return Suggestion.STOPPED
        if self._modes.is_free(mode):
            return (Suggestion.HMI_STALE if self._optional(context, "hmi_stale") >= 0.5
                    else self._applicable(context, x))
        skill = self._skills[self._modes.skill(mode)]
        nxt = [e.next for e in skill.exits if e.condition == "trigger"]
        return self._library.index(nxt[0]) if nxt and nxt[0] != FREE else Suggestion.NONE

    def _update(self, context, next_state):
        L = self._layout
        t = context.get_time()
        x = self._x(context).copy()
        X_WT = self._inputs["X_WT"].Eval(context)
        level = self._inputs["trigger"].Eval(context)[0]
        level = level if np.isfinite(level) else 0.0
        trigger = level >= 0.5 and x[L.trigger_last] < 0.5
        x[L.trigger_last] = level
        mode = self._mode(x)
        source = self._modes.name(mode)
        change = None
        fault = self._optional(context, "fault")
        reset = self._optional(context, "reset") >= 0.5
        if mode == self._safe:
            if reset and x[L.reset_last] < 0.5 and fault == 0:
                change = (self._free_mode(x), "user: reset")
        elif fault != 0:
            change = (self._safe, fault_cause(fault))
        elif self._modes.is_free(mode):
            if self._free_velocity(context) is None:
                x[L.rejected] += 1
            if trigger:
                k = self._applicable(context, x)
                if k >= 0:
                    change = (self._modes.of_skill(k), "user: trigger")
                else:
                    x[L.ignored] += 1
                    message = f"trigger ignored: no skill applies in {source}"
                    next_state.get_mutable_abstract_state(self._events).set_value(
                        self.events(context) + (PlannerEvent(t, source, message),))
                    _log.info("planner: %.2f s %s", t, message)
        else:
            skill = self._skills[self._modes.skill(mode)]
            V, error = self._motion(skill, x, X_WT)
            change = self._exit(context, skill, x, t, trigger, X_WT, error)
            if change is None:
                x[L.V] = V
        x[L.reset_last] = 1.0 if reset else 0.0
        if change is not None:
            target, cause = change
            cause += self._start(x, target, t, X_WT, context)
            name = self._modes.name(target)
            next_state.get_mutable_abstract_state(self._records).set_value(
                self.transitions(context) + (Transition(t, source, name, cause),))
            _log.info("planner: %.2f s %s → %s (%s)", t, source, name, cause)
        # The payload is the planner's (50 Hz) output: sampled at its updates, it changes the
        # kernel's model (and invalidates its kinematics) only then.
        x[L.payload_fraction] = self._payload_fraction(x, t + self._params.period)
        x[L.suggestion] = self._suggestion(context, x)
        next_state.get_mutable_discrete_state(self._state).SetFromVector(x)


def _rotvec_matrix(aa) -> np.ndarray:
    angle = float(np.linalg.norm(aa))
    if angle < 1e-12:
        return np.eye(3)
    k = aa / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K

