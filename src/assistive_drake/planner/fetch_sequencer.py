"""The fetch task's sequencer: gesture → base visual servo → arm visual servo → grasp."""

# No `from __future__ import annotations`: yaml_load_typed reads FetchParams' real types.

import dataclasses
import enum
import logging
import math
import typing

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, LeafSystem

from ..hand.friction_cone_grasp_check import GraspState
from ..hand.hand_driver import HandMode
from ..validation import ScenarioError, check_number

__all__ = ["FetchMode", "FetchParams", "FetchSequencer", "Transition"]

_log = logging.getLogger(__name__)


class Transition(typing.NamedTuple):
    """One mode change of the sequencer: when, into which mode, and who caused it."""
    t: float
    mode: "FetchMode"
    cause: str
    """``user: ...`` (the gesture) or ``sensor: ...`` (a servo's thresholds, the grasp check)."""


class FetchMode(enum.IntEnum):
    WAIT_FOR_GESTURE = 0
    BASE_SERVO = 1
    ARM_PREGRASP = 2
    ARM_APPROACH = 3
    GRASP = 4
    DONE = 5
    FAILED = 6


@dataclasses.dataclass
class FetchParams:
    """Parameters of :class:`FetchSequencer`."""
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
    pregrasp_distance: float = 0.08
    """The pre-grasp pose is this far back along the approach axis (TCP z), m."""
    grasp_force: float = 2.0
    """Fingertip force of the grasp command, N."""
    grasp_wait: float = 0.8
    """From the grasp command to reading the grasp state, s."""
    settle_time: float = 0.3
    """The hand closes once the arm servo has been done (within Algorithm 3's thresholds of
    the grasp pose) for this long, s: it keeps converging meanwhile."""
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
        for name in ("goal_freeze_distance", "pregrasp_distance", "grasp_force",
                     "grasp_wait", "period"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        check_number(where, f"{key}.settle_time", self.settle_time, low=0.0, high=10.0)


def _pose(x) -> RigidTransform:
    q = np.asarray(x[:4], dtype=float)
    return RigidTransform(Quaternion(q / np.linalg.norm(q)), np.asarray(x[4:7], dtype=float))


def _vector(X: RigidTransform) -> np.ndarray:
    return np.r_[X.rotation().ToQuaternion().wxyz(), X.translation()]


def planar(x, y, theta) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(theta), [x, y, 0.0])


class FetchSequencer(LeafSystem):
    """Sequences the fetch: wait for the gesture, servo the base, servo the arm, grasp.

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

    Modes (:class:`FetchMode`, every ``period``; each transition is recorded with its time
    and cause):

    * WAIT_FOR_GESTURE → BASE_SERVO when the gesture ``trigger`` rises (the user).
    * BASE_SERVO: each valid VVS frame gives the object in the world,
      X_WO = X_WB X_BC X_CO (VVS composes it with the base pose of the frame), and the goal
      m* = (p_O − Rz(θ*) standoff, θ*) — until the base is within ``goal_freeze_distance``
      of it. The base servo's (v, ω) passes through. → ARM_PREGRASP when it is done (a
      sensor: Algorithm 2's thresholds).
    * ARM_PREGRASP: the hand goal in the base frame (the control kernel's world: the arm is
      mounted on the base, which started at the origin) X_BT* = X_BC X_CO X_OT, X_OT the
      grasp (TCP at ``grasp_offset``, x up, z along the base's heading) moved back
      ``pregrasp_distance`` along its z; the arm servo's velocity passes through. → ARM_APPROACH
      when it is done (Algorithm 3's thresholds), with the grasp pose itself as the goal.
    * ARM_APPROACH → GRASP when it has been done for ``settle_time`` (the servo keeps
      converging inside the thresholds meanwhile): ``hand_command`` =
      [HandMode.GRASP, ``grasp_force``].
    * GRASP → DONE if ``grasp_state`` is GraspState.VALID ``grasp_wait`` later, else FAILED.

    Outside their modes the base and arm commands are zero. ``mode`` is the mode's index.

    Everything the sequencer remembers is in the context (DESIGN §3): the mode and the tuple
    of :class:`Transition` records are abstract state, the goals, the hand command, the last
    object pose and the times numeric (discrete) state; one unrestricted periodic event
    updates both. Simulating the same diagram twice gives the same transitions
    (:meth:`transitions`, :meth:`times`).
    """

    def __init__(self, X_BC: RigidTransform, params: FetchParams | None = None,
                 p_OM=(0.0, 0.0, 0.0)):
        super().__init__()
        self._params = params = params or FetchParams()
        params.check("FetchSequencer", "params")
        self._X_BC = X_BC
        self._p_OM = np.asarray(p_OM, dtype=float)
        self._inputs = {}
        for name, size in (("trigger", 1), ("X_CO", 7), ("X_WO", 7), ("vvs_valid", 1),
                           ("base_pose", 3),
                           ("base_v_command", 2), ("base_done", 1), ("arm_V_WT_commanded", 6),
                           ("arm_done", 1), ("grasp_state", 1)):
            self._inputs[name] = self.DeclareVectorInputPort(name=name, size=size)
        # Numeric state: [base goal (3), goal set, X_WT goal (7), hand command (2), t_mode,
        #                 t_trigger, t_base_done, t_arm_done, t_done, last X_BO (7), X_BO set,
        #                 t_inside (since when the arm servo is done; −1: not done)]
        identity = [1.0, 0, 0, 0, 0, 0, 0]
        self._index = self.DeclareDiscreteState(
            vector=np.r_[0.0, 0.0, 0.0, 0.0, identity, float(HandMode.OPEN), 0.0, 0.0,
                         -1, -1, -1, -1, -1, identity, 0.0, -1])
        self._S = dict(goal=slice(0, 3), goal_set=3, arm_goal=slice(4, 11),
                       hand=slice(11, 13), t_mode=13, t_trigger=14, t_base=15, t_arm=16,
                       t_done=17, obj=slice(18, 25), obj_set=25, t_inside=26)
        self._mode_index = self.DeclareAbstractState(
            model_value=Value[object](FetchMode.WAIT_FOR_GESTURE))
        self._transitions_index = self.DeclareAbstractState(model_value=Value[object](()))
        mode_ticket = self.abstract_state_ticket(self._mode_index)
        S = self._S
        self._outputs = {}
        for name, part in (("base_pose_desired", S["goal"]), ("X_WT_goal", S["arm_goal"]),
                           ("hand_command", S["hand"])):
            self._outputs[name] = self.DeclareVectorOutputPort(
                name=name, size=part.stop - part.start, calc=self._make_calc(part),
                prerequisites_of_calc={self.xd_ticket()})
        self._outputs["v_command"] = self.DeclareVectorOutputPort(
            name="v_command", size=2, calc=self._calc_v,
            prerequisites_of_calc={mode_ticket, self._inputs["base_v_command"].ticket()})
        self._outputs["V_WT_commanded"] = self.DeclareVectorOutputPort(
            name="V_WT_commanded", size=6, calc=self._calc_V,
            prerequisites_of_calc={mode_ticket, self._inputs["arm_V_WT_commanded"].ticket()})
        self._outputs["mode"] = self.DeclareVectorOutputPort(
            name="mode", size=1, calc=self._calc_mode, prerequisites_of_calc={mode_ticket})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)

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

    def mode(self, context) -> FetchMode:
        """The mode in ``context`` (this system's context)."""
        return context.get_abstract_state(self._mode_index).get_value()

    def transitions(self, context) -> tuple[Transition, ...]:
        """Every transition so far, oldest first, from the state in ``context``."""
        return context.get_abstract_state(self._transitions_index).get_value()

    def times(self, context) -> dict:
        """When the trigger came, the base and the arm were done and the task ended (s; None
        if not reached), from the state in ``context``."""
        state = context.get_discrete_state(self._index).value()
        return {name: (float(state[self._S[key]]) if state[self._S[key]] >= 0 else None)
                for name, key in (("trigger", "t_trigger"), ("base_done", "t_base"),
                                  ("arm_done", "t_arm"), ("done", "t_done"))}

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

    def _make_calc(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._index).value()[part])
        return calc

    def _calc_mode(self, context, output: BasicVector):
        output.SetFromVector([float(self.mode(context))])

    def _calc_v(self, context, output: BasicVector):
        # (The servo's command is only evaluated when it passes: outside its mode it is not
        # needed, and the kernel samples this output every millisecond.)
        if self.mode(context) == FetchMode.BASE_SERVO:
            v = self._inputs["base_v_command"].Eval(context)
            if np.all(np.isfinite(v)):
                output.SetFromVector(v)
                return
        output.SetFromVector(np.zeros(2))

    def _calc_V(self, context, output: BasicVector):
        if self.mode(context) in (FetchMode.ARM_PREGRASP, FetchMode.ARM_APPROACH):
            V = self._inputs["arm_V_WT_commanded"].Eval(context)
            if np.all(np.isfinite(V)):
                output.SetFromVector(V)
                return
        output.SetFromVector(np.zeros(6))

    def _object_in_base(self, context, state) -> RigidTransform | None:
        """This frame's X_BO if VVS is valid (and remembered in ``state``), else None."""
        x = self._inputs["X_CO"].Eval(context)
        if (self._inputs["vvs_valid"].Eval(context)[0] >= 0.5 and np.all(np.isfinite(x))
                and np.linalg.norm(x[:4]) > 1e-9):
            X_BO = self._X_BC.multiply(_pose(x))
            state[self._S["obj"]] = _vector(X_BO)
            state[self._S["obj_set"]] = 1.0
            return X_BO
        return None

    def _last_object(self, state) -> RigidTransform | None:
        return _pose(state[self._S["obj"]]) if state[self._S["obj_set"]] > 0.5 else None

    def upright_position(self, X_AO: RigidTransform) -> np.ndarray:
        """The object's origin from its estimated pose, taking it upright on the table: the
        marker's position p_AM = X_AO p_OM (what VVS measures best) minus p_OM turned only by
        the estimate's yaw. (A small error of the estimated tilt, times the marker's lever
        arm above the object, would move the origin by centimetres.)"""
        R = X_AO.rotation().matrix()
        yaw = math.atan2(R[1, 0], R[0, 0])
        return X_AO.multiply(self._p_OM) - RotationMatrix.MakeZRotation(yaw).multiply(
            self._p_OM)

    def _arm_goal(self, X_BO: RigidTransform, back: float) -> np.ndarray:
        """The hand goal in the base frame: the grasp at the (upright) object, its approach
        axis along the base's heading (the base has docked facing the object; the bottle is
        round, so its yaw does not matter), ``back`` m behind along that axis."""
        X_BT = RigidTransform(self.upright_position(X_BO)).multiply(
            self.grasp_pose_in_object())
        approach = X_BT.rotation().matrix()[:, 2]
        return _vector(RigidTransform(X_BT.rotation(), X_BT.translation() - back * approach))

    def _next(self, context, state) -> tuple[FetchMode, str] | None:
        """The numeric state's update in place (``state``: a copy), and the transition it
        calls for (None if the mode stays)."""
        p, S = self._params, self._S
        t = context.get_time()
        mode = self.mode(context)
        inputs = {name: port.Eval(context) for name, port in self._inputs.items()}
        if mode == FetchMode.WAIT_FOR_GESTURE:
            if inputs["trigger"][0] >= 0.5:
                state[S["t_trigger"]] = t
                return FetchMode.BASE_SERVO, "user: hand raised"
        elif mode == FetchMode.BASE_SERVO:
            pose = inputs["base_pose"]
            X_BO = self._object_in_base(context, state)
            near = (state[S["goal_set"]] > 0.5
                    and np.linalg.norm(pose[:2] - state[S["goal"]][:2]) < p.goal_freeze_distance)
            x_WO = inputs["X_WO"]
            if X_BO is not None and np.all(np.isfinite(x_WO)) and not near:
                state[S["goal"]] = self.base_goal(self.upright_position(_pose(x_WO)))
                state[S["goal_set"]] = 1.0
            if state[S["goal_set"]] > 0.5 and inputs["base_done"][0] >= 0.5 and near:
                state[S["t_base"]] = t
                state[S["arm_goal"]] = self._arm_goal(self._last_object(state),
                                                      p.pregrasp_distance)
                return FetchMode.ARM_PREGRASP, "sensor: base within Algorithm 2's thresholds"
        elif mode == FetchMode.ARM_PREGRASP:
            if inputs["arm_done"][0] >= 0.5 and t - state[S["t_mode"]] > 2 * p.period:
                self._object_in_base(context, state)
                state[S["arm_goal"]] = self._arm_goal(self._last_object(state), 0.0)
                return (FetchMode.ARM_APPROACH,
                        "sensor: pre-grasp within Algorithm 3's thresholds")
        elif mode == FetchMode.ARM_APPROACH:
            if not (inputs["arm_done"][0] >= 0.5 and t - state[S["t_mode"]] > 2 * p.period):
                state[S["t_inside"]] = -1.0
                return None
            if state[S["t_inside"]] < 0:
                state[S["t_inside"]] = t
            if t - state[S["t_inside"]] >= p.settle_time - 1e-9:
                state[S["t_arm"]] = t
                state[S["hand"]] = [float(HandMode.GRASP), p.grasp_force]
                return (FetchMode.GRASP, f"sensor: grasp pose within Algorithm 3's thresholds "
                                         f"for {p.settle_time:g} s")
        elif mode == FetchMode.GRASP:
            if t - state[S["t_mode"]] >= p.grasp_wait:
                grasp = int(round(inputs["grasp_state"][0]))
                state[S["t_done"]] = t
                done = FetchMode.DONE if grasp == GraspState.VALID else FetchMode.FAILED
                return done, f"sensor: grasp state {_grasp_name(grasp)}"
        return None

    def _update(self, context, next_state):
        state = context.get_discrete_state(self._index).value().copy()
        change = self._next(context, state)
        if change is not None:
            mode, cause = change
            t = context.get_time()
            state[self._S["t_mode"]] = t
            next_state.get_mutable_abstract_state(self._mode_index).set_value(mode)
            next_state.get_mutable_abstract_state(self._transitions_index).set_value(
                self.transitions(context) + (Transition(t, mode, cause),))
            _log.info("fetch: %.3f s → %s (%s)", t, mode.name, cause)
        next_state.get_mutable_discrete_state(self._index).SetFromVector(state)


def _grasp_name(value: int) -> str:
    try:
        return GraspState(value).name
    except ValueError:
        return str(value)
