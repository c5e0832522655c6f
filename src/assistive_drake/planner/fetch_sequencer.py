"""The fetch task's sequencer: the stages of a skill library (the shipped ``fetch``: gesture →
base visual servo → arm visual servo → grasp) around the fetch's geometry."""

# No `from __future__ import annotations`: yaml_load_typed reads FetchParams' real types.

import dataclasses
import logging
import math
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, LeafSystem

from ..hand.hand_driver import HandMode
from ..pose import pose_from_vector, pose_vector
from ..validation import ScenarioError, check_number
from .skill_machine import (WAIT, RecordLog, SkillModes, StateLayout, Transition, first_exit,
                            hand_command)
from .skills import Skill, SkillLibrary, load_library

__all__ = ["FetchParams", "FetchSequencer"]

_log = logging.getLogger(__name__)

_ALGORITHM = {"base_done": 2, "arm_done": 3}
"""The servo exits and the algorithm (Mobi, Weng et al. 2022) whose thresholds they are."""


@dataclasses.dataclass(frozen=True)
class FetchParams:
    """Parameters of :class:`FetchSequencer`: the fetch's geometry (the stages, the hand's
    command and the waits are the skill library's)."""
    standoff: typing.List[float] = dataclasses.field(default_factory=lambda: [0.88, 0.0])
    """Where the object should end up in the base frame (x forward, y left), m: inside the
    arm's workspace."""
    approach_heading: float = 0.0
    """Heading of the base at the goal (world), rad: the base docks facing the table."""
    goal_freeze_distance: float = 0.10
    """The base goal follows the object's estimate until the base is this close (m)."""
    grasp_offset: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.10])
    """Grasp TCP position in the object frame, m (the bottle's centre: 10 cm up its axis)."""
    period: float = 0.01
    """Update period, s (the planner rate)."""

    def check(self, where: str, key: str) -> None:
        for name, size in (("standoff", 2), ("grasp_offset", 3)):
            value = getattr(self, name)
            if len(value) != size:
                raise ScenarioError(f"{where}: {key}.{name}: expected {size} numbers, "
                                    f"got {len(value)}")
            for i, x in enumerate(value):
                check_number(where, f"{key}.{name}[{i}]", x, low=-2.0, high=2.0)
        check_number(where, f"{key}.approach_heading", self.approach_heading, low=-math.pi,
                     high=math.pi)
        for name in ("goal_freeze_distance", "period"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)


def planar(x, y, theta) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(theta), [x, y, 0.0])


class FetchSequencer(LeafSystem):
    """Runs the fetch's stages from a skill library: wait for the gesture, servo the base, servo
    the arm, grasp (the shipped ``fetch`` library; its file says which stages, in which order).

    .. pydrake_system::

        name: FetchSequencer
        input_ports:
        - trigger
        - X_CO
        - X_WO
        - vvs_valid
        - base_pose
        - base_v_command
        - base_done
        - arm_V_WT_commanded
        - arm_done
        - grasp_state
        output_ports:
        - base_pose_desired
        - v_command
        - X_WT_goal
        - V_WT_commanded
        - hand_command
        - mode

    Modes: 0 :data:`~.skill_machine.WAIT` (the library's ``free``), 1 + i the library's skill
    i; ``mode`` is the index, :meth:`mode` the name. Every ``period`` (each transition is
    recorded with its time and cause):

    * Waiting, the ``trigger`` (the user's gesture) starts the first skill with a ``when``.
    * ``servo: base``: each valid VVS frame gives the object in the world,
      X_WO = X_WB X_BC X_CO (VVS composes it with the base pose of the frame), and the goal
      m* = (p_O − Rz(θ*) standoff, θ*) — until the base is within ``goal_freeze_distance``
      of it. The base servo's (v, ω) passes through. Exit ``base_done``: the servo is done
      (Algorithm 2's thresholds) near the goal.
    * ``servo: arm``: at the skill's start, the hand goal in the base frame (the control
      kernel's world: the arm is mounted on the base, which started at the origin)
      X_BT* = X_BC X_CO X_OT, X_OT the grasp (TCP at ``grasp_offset``, x up, z along the
      base's heading) moved back ``standoff_m`` along its z and up ``lift_m``; the arm
      servo's velocity passes through (no estimate yet: the goal waits for the first, the
      arm stays). Exit ``arm_done``: the servo is done (Algorithm 3's thresholds) and has
      seen the goal (two periods).
    * A skill's hand command ([HandMode, ``grasp_force``] or open) applies at its start. Its
      exits (the servos', ``grasp_valid`` / ``grasp_invalid``, ``timeout``) are checked in
      order, each once the skill has run ``after_s`` and its condition has held ``held_s``
      (:func:`~.skill_machine.first_exit`); the first that holds starts its ``next``
      (``free``: waiting). A skill with an ``outcome`` ends the fetch.

    Outside servo skills the base and arm commands are zero. A library with what the
    sequencer cannot run (a velocity, distance, orientation or payload, a ``when``
    condition, a trigger, contact, position or sudden-motion exit) is refused with a
    one-line ScenarioError.

    Everything the sequencer remembers is in the context (DESIGN §3): the mode and the tuple
    of :class:`~.skill_machine.Transition` records are abstract state, the goals, the hand
    command, the last object pose, the held-for timers and the times named slots of one
    discrete vector (:class:`~.skill_machine.StateLayout`); one
    unrestricted periodic event updates both. Simulating the same diagram twice gives the
    same transitions (:meth:`transitions`, :meth:`times`).
    """

    def __init__(self, X_BC: RigidTransform, params: FetchParams | None = None,
                 p_OM=(0.0, 0.0, 0.0), library: SkillLibrary | None = None):
        super().__init__()
        self._params = params = params or FetchParams()
        params.check("FetchSequencer", "params")
        self._library = library = library if library is not None else load_library("fetch")
        self.check_library(library)
        self._skills: list[Skill] = list(library.skills)
        self._modes = SkillModes((WAIT,), library.names)
        self._wait = self._modes.free(WAIT)
        self._first = self._modes.of_skill(
            next(i for i, s in enumerate(self._skills) if s.when is not None))
        self._X_BC = X_BC
        self._p_OM = np.asarray(p_OM, dtype=float)
        self._inputs = {}
        for name, size in (("trigger", 1), ("X_CO", 7), ("X_WO", 7), ("vvs_valid", 1),
                           ("base_pose", 3),
                           ("base_v_command", 2), ("base_done", 1), ("arm_V_WT_commanded", 6),
                           ("arm_done", 1), ("grasp_state", 1)):
            self._inputs[name] = self.DeclareVectorInputPort(name=name, size=size)
        # The base goal (set or not yet), the hand goal (X_WT, set at t_goal; −1: not), the
        # hand command, when the skill started, when the trigger came, the base and the arm
        # were done and the fetch ended (−1: not yet), the object's last pose in the base
        # frame (seen or not yet) and since when each exit of the skill has held (−1: not).
        n = max(len(s.exits) for s in self._skills)
        identity = [1.0, 0, 0, 0, 0, 0, 0]
        self._layout = L = StateLayout(
            ("goal", 3), "goal_set", ("arm_goal", 7), "t_goal", ("hand", 2), "t_enter",
            "t_trigger", "t_base_done", "t_arm_done", "t_done", ("object", 7), "object_set",
            ("held", n))
        self._index = self.DeclareDiscreteState(vector=L.vector(
            arm_goal=identity, t_goal=-1.0, hand=[float(HandMode.OPEN), 0.0], t_trigger=-1.0,
            t_base_done=-1.0, t_arm_done=-1.0, t_done=-1.0, object=identity, held=-1.0))
        self._mode_index = self.DeclareAbstractState(model_value=Value[object](self._wait))
        self._transitions_index = self.DeclareAbstractState(
            model_value=Value[object](RecordLog()))
        mode_ticket = self.abstract_state_ticket(self._mode_index)
        self._outputs = {}
        for name, part in (("base_pose_desired", L.goal), ("X_WT_goal", L.arm_goal),
                           ("hand_command", L.hand)):
            self._outputs[name] = self.DeclareVectorOutputPort(
                name=name, size=part.stop - part.start, calc=self._make_calc(part),
                prerequisites_of_calc={self.xd_ticket()})
        self._outputs["v_command"] = self.DeclareVectorOutputPort(
            name="v_command", size=2, calc=self._calc_v,
            prerequisites_of_calc={mode_ticket, self._inputs["base_v_command"].ticket()})
        self._outputs["V_WT_commanded"] = self.DeclareVectorOutputPort(
            name="V_WT_commanded", size=6, calc=self._calc_V,
            prerequisites_of_calc={mode_ticket, self.xd_ticket(),
                                   self._inputs["arm_V_WT_commanded"].ticket()})
        self._outputs["mode"] = self.DeclareVectorOutputPort(
            name="mode", size=1, calc=self._calc_mode, prerequisites_of_calc={mode_ticket})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)

    @staticmethod
    def check_library(library: SkillLibrary) -> None:
        """One-line ScenarioError if ``library`` is not a valid library the sequencer can run:
        it has no TCP, contact or face input, no place to be near, and its trigger (the
        gesture) latches — a trigger exit would fire at once."""
        library.check("FetchSequencer", "skills")
        library.refuse("FetchSequencer",
                       fields=("velocity", "distance", "orientation", "payload",
                               "release_block", "when.holding", "when.hand_closed",
                               "when.near"),
                       conditions=("trigger", "contact", "position", "sudden_motion"))
        if WAIT in library.names:
            raise ScenarioError(f"FetchSequencer: skills[{library.index(WAIT)}] ({WAIT}).name: "
                                f"expected a name other than the waiting mode's")

    # Accessors: get_input_port_<name>() / get_output_port_<name>() for every port.
    def get_input_port_trigger(self):
        return self._inputs["trigger"]

    def get_input_port_X_CO(self):
        return self._inputs["X_CO"]

    def get_input_port_X_WO(self):
        return self._inputs["X_WO"]

    def get_input_port_vvs_valid(self):
        return self._inputs["vvs_valid"]

    def get_input_port_base_pose(self):
        return self._inputs["base_pose"]

    def get_input_port_base_v_command(self):
        return self._inputs["base_v_command"]

    def get_input_port_base_done(self):
        return self._inputs["base_done"]

    def get_input_port_arm_V_WT_commanded(self):
        return self._inputs["arm_V_WT_commanded"]

    def get_input_port_arm_done(self):
        return self._inputs["arm_done"]

    def get_input_port_grasp_state(self):
        return self._inputs["grasp_state"]

    def get_output_port_base_pose_desired(self):
        return self._outputs["base_pose_desired"]

    def get_output_port_v_command(self):
        return self._outputs["v_command"]

    def get_output_port_X_WT_goal(self):
        return self._outputs["X_WT_goal"]

    def get_output_port_V_WT_commanded(self):
        return self._outputs["V_WT_commanded"]

    def get_output_port_hand_command(self):
        return self._outputs["hand_command"]

    def get_output_port_mode(self):
        return self._outputs["mode"]

    @property
    def library(self) -> SkillLibrary:
        return self._library

    @property
    def mode_names(self) -> list[str]:
        """Mode index → name: :data:`~.skill_machine.WAIT`, then the library's skills."""
        return self._modes.names

    @property
    def modes(self) -> SkillModes:
        """The modes table (which mode index runs which skill)."""
        return self._modes

    @property
    def state_layout(self) -> StateLayout:
        """The named slots of the discrete state (what a log of it holds where)."""
        return self._layout

    def mode(self, context) -> str:
        """The name of the mode in ``context`` (this system's context)."""
        return self._modes.name(self._mode(context))

    def outcome(self, context) -> str:
        """``success`` or ``failure`` once the fetch has ended in a final skill, else
        ``none``."""
        skill = self._skill(context)
        return skill.outcome if skill is not None else "none"

    def transitions(self, context) -> tuple[Transition, ...]:
        """Every transition so far, oldest first, from the state in ``context``."""
        return context.get_abstract_state(self._transitions_index).get_value()

    def times(self, context) -> dict:
        """When the trigger came, the base servo ended done, the hand closed (the arm was
        done) and the fetch ended (s; None if not reached), from the state in ``context``."""
        state, L = context.get_discrete_state(self._index).value(), self._layout
        return {name: (float(state[slot]) if state[slot] >= 0 else None)
                for name, slot in (("trigger", L.t_trigger), ("base_done", L.t_base_done),
                                   ("arm_done", L.t_arm_done), ("done", L.t_done))}

    def grasp_pose_in_object(self) -> RigidTransform:
        """The grasp relative to the upright object, in axes parallel to the base's: TCP at
        ``grasp_offset``, hand x up, hand z (approach) along the base's x."""
        return RigidTransform(RotationMatrix(np.column_stack([[0, 0, 1], [0, -1, 0],
                                                             [1, 0, 0]])),
                              self._params.grasp_offset)

    def base_goal(self, p_WO) -> np.ndarray:
        """The base's goal m* = [x, y, θ*] for the object at ``p_WO`` (world): the object at
        ``standoff`` in the docked base's frame, heading θ* = ``approach_heading``."""
        th = self._params.approach_heading
        c, s = math.cos(th), math.sin(th)
        dx, dy = self._params.standoff
        return np.array([p_WO[0] - (c * dx - s * dy), p_WO[1] - (s * dx + c * dy), th])

    def docked_grasp_pose(self, p_WO) -> RigidTransform:
        """The grasp pose X_WT* in the world for the object at ``p_WO``, in the axes of the
        base docked at :meth:`base_goal`."""
        at = RigidTransform(RotationMatrix.MakeZRotation(self._params.approach_heading), p_WO)
        return at.multiply(self.grasp_pose_in_object())

    def upright_position(self, X_AO: RigidTransform) -> np.ndarray:
        """The object's origin from its estimated pose, taking it upright on the table: the
        marker's position p_AM = X_AO p_OM (what VVS measures best) minus p_OM turned only by
        the estimate's yaw. (A small error of the estimated tilt, times the marker's lever
        arm above the object, would move the origin by centimetres.)"""
        R = X_AO.rotation().matrix()
        yaw = math.atan2(R[1, 0], R[0, 0])
        return X_AO.multiply(self._p_OM) - RotationMatrix.MakeZRotation(yaw).multiply(
            self._p_OM)

    # Outputs --------------------------------------------------------------------------------
    def _mode(self, context) -> int:
        return context.get_abstract_state(self._mode_index).get_value()

    def _skill(self, context) -> Skill | None:
        i = self._modes.skill(self._mode(context))
        return self._skills[i] if i is not None else None

    def _make_calc(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._index).value()[part])
        return calc

    def _calc_mode(self, context, output: BasicVector):
        output.SetFromVector([float(self._mode(context))])

    def _calc_v(self, context, output: BasicVector):
        # (The servo's command is only evaluated when it passes: outside its skill it is not
        # needed, and the kernel samples this output every millisecond.)
        skill = self._skill(context)
        if skill is not None and skill.servo == "base":
            v = self._inputs["base_v_command"].Eval(context)
            if np.all(np.isfinite(v)):
                output.SetFromVector(v)
                return
        output.SetFromVector(np.zeros(2))

    def _calc_V(self, context, output: BasicVector):
        skill = self._skill(context)
        if (skill is not None and skill.servo == "arm"
                and context.get_discrete_state(self._index).value()[self._layout.t_goal] >= 0):
            V = self._inputs["arm_V_WT_commanded"].Eval(context)
            if np.all(np.isfinite(V)):
                output.SetFromVector(V)
                return
        output.SetFromVector(np.zeros(6))

    # Updates --------------------------------------------------------------------------------
    def _object_in_base(self, context, state) -> RigidTransform | None:
        """This frame's X_BO if VVS is valid (and remembered in ``state``), else None."""
        x = self._inputs["X_CO"].Eval(context)
        if (self._inputs["vvs_valid"].Eval(context)[0] >= 0.5 and np.all(np.isfinite(x))
                and np.linalg.norm(x[:4]) > 1e-9):
            X_BO = self._X_BC.multiply(pose_from_vector(x))
            state[self._layout.object] = pose_vector(X_BO)
            state[self._layout.object_set] = 1.0
            return X_BO
        return None

    def _last_object(self, state) -> RigidTransform | None:
        L = self._layout
        return pose_from_vector(state[L.object]) if state[L.object_set] > 0.5 else None

    def _arm_goal(self, X_BO: RigidTransform, back: float, up: float) -> np.ndarray:
        """The hand goal in the base frame: the grasp at the (upright) object, its approach
        axis along the base's heading (the base has docked facing the object; the bottle is
        round, so its yaw does not matter), ``back`` m behind along that axis, ``up`` m
        above."""
        X_BT = RigidTransform(self.upright_position(X_BO)).multiply(
            self.grasp_pose_in_object())
        approach = X_BT.rotation().matrix()[:, 2]
        return pose_vector(RigidTransform(X_BT.rotation(), X_BT.translation() - back * approach
                                      + [0.0, 0.0, up]))

    def _set_arm_goal(self, skill: Skill, context, state, t) -> None:
        """The arm servo's goal for ``skill`` from the object's latest estimate (none seen
        yet: not set, the arm stays)."""
        self._object_in_base(context, state)
        X_BO = self._last_object(state)
        if X_BO is not None:
            state[self._layout.arm_goal] = self._arm_goal(X_BO, skill.standoff_m, skill.lift_m)
            state[self._layout.t_goal] = t

    def _servo(self, skill: Skill, context, state, t) -> dict:
        """A period of a servo skill in ``state``; its done flag by exit kind."""
        p, L = self._params, self._layout
        if skill.servo == "base":
            pose = self._inputs["base_pose"].Eval(context)
            X_BO = self._object_in_base(context, state)
            near = (state[L.goal_set] > 0.5
                    and np.linalg.norm(pose[:2] - state[L.goal][:2]) < p.goal_freeze_distance)
            x_WO = self._inputs["X_WO"].Eval(context)
            if X_BO is not None and np.all(np.isfinite(x_WO)) and not near:
                state[L.goal] = self.base_goal(self.upright_position(pose_from_vector(x_WO)))
                state[L.goal_set] = 1.0
            return {"base_done": near and self._inputs["base_done"].Eval(context)[0] >= 0.5}
        if skill.servo == "arm":
            if state[L.t_goal] < 0:
                self._set_arm_goal(skill, context, state, t)
            # (The servo's done flag answers the goal of two periods ago.)
            seen = state[L.t_goal] >= 0 and t - state[L.t_goal] > 2 * p.period
            return {"arm_done": seen and self._inputs["arm_done"].Eval(context)[0] >= 0.5}
        return {}

    def _exit(self, skill: Skill, context, state, t, flags) -> tuple[int, str] | None:
        """(next mode, cause) of the first exit of ``skill`` that holds, else None; updates
        the held-for timers (since when each exit's condition holds) in ``state``."""
        L = self._layout

        def sensed(kind: str) -> tuple[bool, str]:
            return flags.get(kind, False), f"(Algorithm {_ALGORITHM[kind]}'s thresholds)"

        found = first_exit(skill, t, state[L.t_enter], sensed,
                           lambda: self._inputs["grasp_state"].Eval(context)[0],
                           held=state[L.held])  # a view: the timers are written into state
        if found is None:
            return None
        e, cause = found
        if e.condition == "base_done":
            state[L.t_base_done] = t
        return self._modes.target(e.next, self._wait), cause

    def _start(self, mode: int, context, state, t) -> None:
        """Enters ``mode`` in ``state``: the skill's hand command, its arm goal."""
        L = self._layout
        if self._modes.is_free(self._mode(context)):
            state[L.t_trigger] = t
        state[L.t_enter] = t
        state[L.held] = -1.0
        i = self._modes.skill(mode)
        if i is None:
            return
        skill = self._skills[i]
        hand = hand_command(skill)
        if hand is not None:
            state[L.hand] = hand
        if skill.hand == "grasp":
            state[L.t_arm_done] = t  # the arm is done: the hand closes
        if skill.servo == "arm":
            state[L.t_goal] = -1.0
            self._set_arm_goal(skill, context, state, t)
        if skill.outcome != "none":
            state[L.t_done] = t

    def _update(self, context, next_state):
        t = context.get_time()
        state = context.get_discrete_state(self._index).value().copy()
        skill = self._skill(context)
        change = None
        if skill is None:  # waiting
            if self._inputs["trigger"].Eval(context)[0] >= 0.5:
                change = self._first, "user: trigger"
        elif skill.outcome == "none":
            flags = self._servo(skill, context, state, t)
            change = self._exit(skill, context, state, t, flags)
        if change is not None:
            mode, cause = change
            source = self.mode(context)
            self._start(mode, context, state, t)
            name = self._modes.name(mode)
            next_state.get_mutable_abstract_state(self._mode_index).set_value(mode)
            next_state.get_mutable_abstract_state(self._transitions_index).set_value(
                self.transitions(context) + (Transition(t, source, name, cause),))
            _log.info("fetch: %.3f s → %s (%s)", t, name, cause)
        next_state.get_mutable_discrete_state(self._index).SetFromVector(state)

