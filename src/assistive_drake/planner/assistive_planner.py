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

from ..hand.friction_cone_grasp_check import GraspState
from ..hand.hand_driver import HandMode
from ..safety.fuzzy_fault_identifier import ACTUATOR_FAILURE, SENSOR_FAILURE
from ..validation import ScenarioError, check_number
from .skills import FREE, Skill, SkillLibrary

__all__ = ["AssistivePlanner", "FREE_MODES", "PlannerEvent", "PlannerParams",
           "PlannerTransition", "SAFE_STOP"]

_log = logging.getLogger(__name__)

FREE_MODES = ("MOVE", "MOVE_WITH_OBJECT")
SAFE_STOP = "SAFE_STOP"
"""The mode a fault of the arm leaves only by an explicit reset."""
"""Mode 0: free velocity control, hand empty; mode 1: free control holding the object."""


class PlannerTransition(typing.NamedTuple):
    """One mode change: when, from which mode to which, and who caused it."""
    t: float
    source: str
    target: str
    cause: str
    """``user: trigger …`` or ``sensor: <exit> …`` (grasp check, contact, position, timeout,
    sudden motion)."""


class _Log(tuple):
    """An append-only record of immutable entries, kept in abstract state: Drake clones
    abstract state at every update (``copy.deepcopy`` for Python values), which walked the
    whole growing tuple at 50 Hz; immutable, it is its own copy."""

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self

    def __add__(self, other):
        return _Log(tuple.__add__(self, other))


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
            if len(value) != 3:
                raise ScenarioError(f"{where}: {key}.{name}: expected 3 numbers, got "
                                    f"{len(value)}")
            for i, x in enumerate(value):
                check_number(where, f"{key}.{name}[{i}]", x, low=-3.0, high=3.0)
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
      payload stays, and ``suggestion`` is −2 (the user's feedback: stopped). Only a rising
      ``reset`` while ``fault`` is 0 (the monitor reset first) leaves it, to free control;
      triggers and the decoded velocity are ignored.

    * In a free mode the decoded ``velocity`` (``dims`` components, world; non-finite: zero,
      counted) passes to ``V_WT_commanded``; a rising ``trigger`` starts the first skill of
      the library whose ``when`` holds — holding or not, hand closed or not, the TCP within
      ``radius`` (horizontally) of the object's grasp point ``p_WObject``, the drink pose
      (``p_WMouth`` + ``drink_offset``) or the place target. A trigger where no skill
      applies does nothing; it is recorded as a :class:`PlannerEvent` and logged.
    * In a skill the decoded velocity is not passed: ``V_WT_commanded`` is the skill's motion
      — its velocity (world, or the hand's axes at the skill's start) and, for an orientation
      goal, ω = min(k‖e‖, ω_max) e/‖e‖ with e the rotation vector of R_goal Rᵀ (R_goal the
      hand's orientation at the last grasp, ``upright``, or that turned ``tilt_deg`` about
      ``tilt_axis``). Its exits are checked in order (each once the skill has run
      ``after_s``); the first that holds starts its ``next`` skill or returns to free control.
      ``position`` holds when the TCP has moved ``distance`` (within ``position_tolerance``)
      and the orientation goal is reached within ``tolerance_deg``.
    * A skill's hand command (``[HandMode, force]``) and payload change (``set``: holding,
      ``clear``) apply when it starts. ``payload_kg`` ramps between 0 and the object's mass
      (a numeric parameter: the fill is a run-time choice) over ``payload_ramp_s``, in
      steps of the planner's period (its value for the period ahead, held: the kernel's
      model changes only at the planner's updates).
      ``release_block`` is 1 while a skill with ``release_block`` runs (the kernel forgets
      the direction an earlier contact blocked: the lift after a valid grasp).

    ``suggestion`` is the index of the skill a trigger would start now (−1: none; −3 in
    free control while ``hmi_stale`` says the HMI's link has timed out: the arm stops, the
    user is told), the user's feedback; ``mode`` the mode's index; ``targets`` [object, drink pose, place]
    (9, NaN where unknown). Mode, skill start (time, pose), hand command, holding, the
    counters and the records of transitions (:class:`PlannerTransition`) and ignored
    triggers (:class:`PlannerEvent`) are all state in the context (DESIGN §3).
    """

    def __init__(self, library: SkillLibrary, params: PlannerParams | None = None,
                 object_mass: float = 0.0):
        super().__init__()
        self._params = params = params if params is not None else PlannerParams()
        params.check()
        library.check("AssistivePlanner", "skills")
        # Servos (and their exits), held exits and final skills are the fetch sequencer's.
        library.refuse("AssistivePlanner", fields=("servo", "outcome", "exits.held_s"))
        check_number("AssistivePlanner", "object_mass", object_mass, low=0.0, high=10.0)
        self._library = library
        self._skills: list[Skill] = list(library.skills)
        self._names = list(FREE_MODES) + [s.name for s in self._skills] + [SAFE_STOP]
        self._safe = len(self._names) - 1
        self._inputs = {}
        for name, size in (("velocity", params.dims), ("trigger", 1), ("X_WT", 7),
                           ("contact", 1), ("grasp_state", 1), ("p_WObject", 3),
                           ("p_WMouth", 3), ("sudden_motion", 1), ("fault", 1),
                           ("reset", 1), ("hmi_stale", 1)):
            self._inputs[name] = self.DeclareVectorInputPort(name=name, size=size)
        # [mode, t_mode, p_start (3), q_start (4), q_upright (4), hand (2), holding,
        #  t_payload, hand_closed, trigger_last, ignored, rejected, suggestion, V_skill (6),
        #  payload fraction, reset_last]
        self._S = S = dict(mode=0, t_mode=1, p_start=slice(2, 5), q_start=slice(5, 9),
                           q_up=slice(9, 13), hand=slice(13, 15), holding=15, t_payload=16,
                           closed=17, trig=18, ignored=19, rejected=20, suggestion=21,
                           V=slice(22, 28), fraction=28, reset=29)
        x0 = np.zeros(30)
        x0[S["q_start"]] = x0[S["q_up"]] = [1.0, 0.0, 0.0, 0.0]
        x0[S["hand"]] = [float(HandMode.OPEN), 0.0]
        x0[S["t_payload"]] = -1e9
        x0[S["suggestion"]] = -1.0
        self._state = self.DeclareDiscreteState(x0)
        self._records = self.DeclareAbstractState(model_value=Value[object](_Log()))
        self._events = self.DeclareAbstractState(model_value=Value[object](_Log()))
        self._mass = self.DeclareNumericParameter(BasicVector([float(object_mass)]))
        xd = {self.xd_ticket()}
        self._outputs = {
            "V_WT_commanded": self.DeclareVectorOutputPort(
                "V_WT_commanded", 6, self._calc_V,
                prerequisites_of_calc={self.xd_ticket(),
                                       self._inputs["velocity"].ticket()}),
            "hand_command": self.DeclareVectorOutputPort(
                "hand_command", 2, self._slice_calc(S["hand"]), prerequisites_of_calc=xd),
            "payload_kg": self.DeclareVectorOutputPort(
                "payload_kg", 1, self._calc_payload,
                prerequisites_of_calc={self.xd_ticket(), self.numeric_parameter_ticket(
                    NumericParameterIndex(self._mass))}),
            "release_block": self.DeclareVectorOutputPort(
                "release_block", 1, self._calc_release, prerequisites_of_calc=xd),
            "suggestion": self.DeclareVectorOutputPort(
                "suggestion", 1, self._slice_calc(slice(S["suggestion"], S["suggestion"] + 1)),
                prerequisites_of_calc=xd),
            "mode": self.DeclareVectorOutputPort(
                "mode", 1, self._slice_calc(slice(0, 1)), prerequisites_of_calc=xd),
            "targets": self.DeclareVectorOutputPort(
                "targets", 9, self._calc_targets,
                prerequisites_of_calc={self._inputs["p_WObject"].ticket(),
                                       self._inputs["p_WMouth"].ticket()}),
        }
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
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
        """Mode index → name: ``MOVE``, ``MOVE_WITH_OBJECT``, then the skills."""
        return list(self._names)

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
        """The object's mass (kg), a parameter of this system's context."""
        return context.get_mutable_numeric_parameter(self._mass)

    def mode(self, context) -> str:
        """The name of the mode in ``context`` (this system's context)."""
        return self._names[int(self._x(context)[self._S["mode"]])]

    def transitions(self, context) -> tuple:
        """Every :class:`PlannerTransition` so far, oldest first."""
        return context.get_abstract_state(self._records).get_value()

    def events(self, context) -> tuple:
        """Every :class:`PlannerEvent` (ignored trigger) so far."""
        return context.get_abstract_state(self._events).get_value()

    def counters(self, context) -> dict:
        x = self._x(context)
        return {"ignored_triggers": int(x[self._S["ignored"]]),
                "rejected_velocities": int(x[self._S["rejected"]])}

    def suggestion(self, context) -> str | None:
        """The skill a trigger would start now (None: none)."""
        k = int(self._x(context)[self._S["suggestion"]])
        return self._skills[k].name if k >= 0 else None

    # Outputs --------------------------------------------------------------------------------
    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _slice_calc(self, part):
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
        if x[0] < 2:  # a free mode: the decoded velocity (evaluated only here)
            V = self._free_velocity(context)
            output.SetFromVector(V if V is not None else np.zeros(6))
        else:
            output.SetFromVector(x[self._S["V"]])

    def _calc_release(self, context, output):
        mode = int(self._x(context)[0])
        output.SetAtIndex(0, 1.0 if 2 <= mode < self._safe
                          and self._skills[mode - 2].release_block else 0.0)

    def _calc_payload(self, context, output):
        mass = context.get_numeric_parameter(self._mass).GetAtIndex(0)
        output.SetAtIndex(0, mass * self._x(context)[self._S["fraction"]])

    def _payload_fraction(self, x, t) -> float:
        """The held fraction of the object's mass at t: a ramp of ``payload_ramp_s``."""
        ramp = self._params.payload_ramp_s
        s = 1.0 if ramp <= 0 else min(1.0, max(0.0, (t - x[self._S["t_payload"]]) / ramp))
        return s if x[self._S["holding"]] > 0.5 else 1.0 - s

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
        x = self._x(context).copy()
        q = self._inputs["X_WT"].Eval(context)[:4]
        x[self._S["q_up"]] = x[self._S["q_start"]] = q
        x[self._S["suggestion"]] = self._applicable(context, x)
        next_state.get_mutable_discrete_state(self._state).SetFromVector(x)

    def _applicable(self, context, x) -> int:
        """The first skill whose ``when`` holds now (−1: none)."""
        S = self._S
        p = self._inputs["X_WT"].Eval(context)[4:7]
        targets = None
        for i, skill in enumerate(self._skills):
            w = skill.when
            if w is None:
                continue
            if w.holding is not None and (x[S["holding"]] > 0.5) != w.holding:
                continue
            if w.hand_closed is not None and (x[S["closed"]] > 0.5) != w.hand_closed:
                continue
            if w.near:
                targets = targets if targets is not None else self._targets(context)
                goal = targets[w.near]
                if not np.all(np.isfinite(goal)) or np.hypot(*(p[:2] - goal[:2])) > w.radius:
                    continue
            return i
        return -1

    def _motion(self, skill: Skill, x, X_WT) -> tuple[np.ndarray, float]:
        """The skill's commanded twist [ω; v] and its orientation error (rad)."""
        S = self._S
        v = np.asarray(skill.velocity, dtype=float)
        if skill.frame == "tcp":
            v = _rotation(x[S["q_start"]]).matrix() @ v
        w, error = np.zeros(3), 0.0
        if skill.orientation != "keep":
            R_goal = _rotation(x[S["q_up"]])
            if skill.orientation == "tilt":
                axis = np.asarray(skill.tilt_axis, dtype=float)
                aa = axis / np.linalg.norm(axis) * math.radians(skill.tilt_deg)
                R_goal = RotationMatrix(_rotvec_matrix(aa)).multiply(R_goal)
            e = _rotation_vector(R_goal.multiply(_rotation(X_WT[:4]).inverse()))
            error = float(np.linalg.norm(e))
            if error > 1e-9:
                w = e / error * min(self._params.orientation_gain * error, skill.angular_speed)
        return np.r_[w, v], error

    def _exit(self, context, skill: Skill, x, t, trigger: bool, X_WT, error) -> tuple | None:
        """(next, cause) of the first exit of ``skill`` that holds, else None."""
        S = self._S
        elapsed = t - x[S["t_mode"]]
        inputs = self._inputs
        for e in skill.exits:
            if elapsed < e.after_s - 1e-9:
                continue
            kind, detail = e.condition, ""
            if kind == "timeout":
                held, detail = True, f"after {elapsed:.2f} s"
            elif kind == "trigger":
                held = trigger
            elif kind == "contact":
                held = inputs["contact"].Eval(context)[0] >= 0.5
            elif kind in ("grasp_valid", "grasp_invalid"):
                g = inputs["grasp_state"].Eval(context)[0]
                valid = bool(np.isfinite(g)) and int(round(g)) == GraspState.VALID
                held = valid == (kind == "grasp_valid")
                detail = f"({_grasp_name(g)})"
            elif kind == "sudden_motion":
                port = inputs["sudden_motion"]
                held = port.HasValue(context) and port.Eval(context)[0] >= 0.5
            else:  # position
                moved = float(np.linalg.norm(X_WT[4:7] - x[S["p_start"]]))
                held = (moved >= skill.distance - self._params.position_tolerance
                        and error <= math.radians(skill.tolerance_deg))
                detail = f"({moved:.3f} m, {math.degrees(error):.1f}°)"
            if held:
                return e.next, skill.cause(e, detail)
        return None

    def _start(self, x, index: int, t, X_WT) -> None:
        """Enters skill ``index`` (−1: free control) in ``x``."""
        S = self._S
        x[S["t_mode"]] = t
        x[S["p_start"]] = X_WT[4:7]
        x[S["q_start"]] = X_WT[:4]
        if index < 0 or index == self._safe:  # free control, or stopped: no motion
            x[S["mode"]] = float(index) if index == self._safe else (
                1.0 if x[S["holding"]] > 0.5 else 0.0)
            x[S["V"]] = 0.0
            return
        x[S["mode"]] = 2.0 + index
        skill = self._skills[index]
        if skill.hand == "grasp":
            x[S["hand"]] = [float(HandMode.GRASP), skill.grasp_force]
            x[S["closed"]] = 1.0
            x[S["q_up"]] = X_WT[:4]  # "upright" is the orientation the object was grasped in
        elif skill.hand == "open":
            x[S["hand"]] = [float(HandMode.OPEN), 0.0]
            x[S["closed"]] = 0.0
        if skill.payload != "keep":
            holding = 1.0 if skill.payload == "set" else 0.0
            if x[S["holding"]] != holding:
                x[S["holding"]] = holding
                x[S["t_payload"]] = t

    def _update(self, context, next_state):
        S = self._S
        t = context.get_time()
        x = self._x(context).copy()
        X_WT = self._inputs["X_WT"].Eval(context)
        level = self._inputs["trigger"].Eval(context)[0]
        level = level if np.isfinite(level) else 0.0
        trigger = level >= 0.5 and x[S["trig"]] < 0.5
        x[S["trig"]] = level
        mode = int(x[S["mode"]])
        source = self._names[mode]
        change = None
        fault = self._optional(context, "fault")
        reset = self._optional(context, "reset") >= 0.5
        if mode == self._safe:
            if reset and x[S["reset"]] < 0.5 and fault == 0:
                change = (-1, "user: reset")
        elif fault != 0:
            kind = {SENSOR_FAILURE: "sensor failure",
                    ACTUATOR_FAILURE: "actuator failure"}.get(int(fault), "fault")
            change = (self._safe, f"sensor: {kind}")
        elif mode < 2:
            if self._free_velocity(context) is None:
                x[S["rejected"]] += 1
            if trigger:
                k = self._applicable(context, x)
                if k >= 0:
                    change = (k, "user: trigger")
                else:
                    x[S["ignored"]] += 1
                    message = f"trigger ignored: no skill applies in {source}"
                    next_state.get_mutable_abstract_state(self._events).set_value(
                        self.events(context) + (PlannerEvent(t, source, message),))
                    _log.info("planner: %.2f s %s", t, message)
        else:
            skill = self._skills[mode - 2]
            V, error = self._motion(skill, x, X_WT)
            found = self._exit(context, skill, x, t, trigger, X_WT, error)
            if found is None:
                x[S["V"]] = V
            else:
                target, cause = found
                change = (-1 if target == FREE else self._library.index(target), cause)
        x[S["reset"]] = 1.0 if reset else 0.0
        if change is not None:
            index, cause = change
            self._start(x, index, t, X_WT)
            if 0 <= index < len(self._skills):
                x[S["V"]] = self._motion(self._skills[index], x, X_WT)[0]
            target = self._names[int(x[S["mode"]])]
            next_state.get_mutable_abstract_state(self._records).set_value(
                self.transitions(context) + (PlannerTransition(t, source, target, cause),))
            _log.info("planner: %.2f s %s → %s (%s)", t, source, target, cause)
        # The payload is the planner's (50 Hz) output: sampled at its updates, it changes the
        # kernel's model (and invalidates its kinematics) only then.
        x[S["fraction"]] = self._payload_fraction(x, t + self._params.period)
        if x[S["mode"]] == self._safe:
            x[S["suggestion"]] = -2.0
        elif x[S["mode"]] < 2:
            x[S["suggestion"]] = (-3.0 if self._optional(context, "hmi_stale") >= 0.5
                                  else self._applicable(context, x))
        else:
            skill = self._skills[int(x[S["mode"]]) - 2]
            nxt = [e.next for e in skill.exits if e.condition == "trigger"]
            x[S["suggestion"]] = (self._library.index(nxt[0]) if nxt and nxt[0] != FREE
                                  else -1.0)
        next_state.get_mutable_discrete_state(self._state).SetFromVector(x)


def _rotvec_matrix(aa) -> np.ndarray:
    angle = float(np.linalg.norm(aa))
    if angle < 1e-12:
        return np.eye(3)
    k = aa / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _grasp_name(value) -> str:
    try:
        return GraspState(int(round(value))).name
    except (ValueError, OverflowError):
        return str(value)
