"""UCF-MANUS move suggestion: a finite-state machine over axis groups that proposes the next
single-axis motion toward the pre-approach pose while keeping the object in the gripper camera's
view (Ding, Jabalameli, Al-Mohammed, Behal, Machines 13:275, 2025, §4.2, Figs. 13 and 16)."""

# No `from __future__ import annotations`: load_typed reads MoveSuggestionParams' real types.
import dataclasses
import enum
import logging
import math
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from ..perception.camera import PinholeCamera
from ..pose import pose_from_vector
from ..validation import ScenarioError, check_number, check_numbers
from .skill_machine import TIME_TOLERANCE, RecordLog, StateLayout

__all__ = ["AXES", "MoveSuggestion", "MoveSuggestionParams", "SuggestionRecord",
           "SuggestionState", "in_image", "moved_camera", "project_pixel", "tcp_yaw",
           "wrap_angle"]

_log = logging.getLogger(__name__)

AXES = ("x", "y", "z", "yaw", "pitch", "roll")
"""The paper's axes, N = diag{x, y, z, yaw, pitch, roll}, in the order of the ``suggestion``
output's axis index: x, y, z world translations, yaw the rotation about world z (pan)."""
SUGGESTED_AXES = AXES[:4]
"""The axes this system suggests: the participant drives translation and one rotation (pan);
pitch and roll keep their indices (4, 5) for a desired orientation with them."""
YAW = AXES.index("yaw")
PAN_SAMPLES = 8
"""A pan is checked at this many equally spaced angles up to its end (a rotation's image path
is not monotone in general; a translation's is, see :meth:`MoveSuggestion._keeps_in_view`)."""


class SuggestionState(enum.IntEnum):
    """The state code of the ``suggestion`` output (its third entry)."""
    WAITING = 0
    """No suggestion: the object is not detected, or the programmed delay is running."""
    SUGGESTING = 1
    """A single-axis motion is suggested (the output's axis and direction)."""
    DONE = 2
    """Every grouped axis is within tolerance of the desired pose: approach and grasp."""
    FAILED = 3
    """``max_cycles`` passes over the groups did not reach the desired pose: approach
    manually."""


class SuggestionRecord(typing.NamedTuple):
    """One change of the suggestion: when, the state entered, the suggested motion, why."""
    t: float
    state: str
    """The :class:`SuggestionState` entered, by name."""
    axis: str
    """The suggested axis (an :data:`AXES` name), ``""`` for none."""
    direction: int
    """+1 / −1 (0 for none); for ``yaw`` +1 is a pan to the left (counter-clockwise seen from
    above)."""
    step: float
    """The suggested displacement N e_X,i / k_c^n along the axis (m, rad; 0 for none)."""
    shrinks: int
    """n: how many times the step was divided by k_c to keep the object in view."""
    group: int
    cycle: int
    """Completed passes over the groups before this record."""
    cause: str
    """``sensor: ...`` (detection, position reached, object lost) or ``delay: ...``."""


def wrap_angle(a: float) -> float:
    """``a`` wrapped to [−π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def project_pixel(p_WQ, R_WC: np.ndarray, p_WC, f_x: float, f_y: float, o_r: float,
                  o_c: float) -> np.ndarray:
    """The pixel position (r, c) of point Q in a camera at (R_WC, p_WC) (UCF §4.2)::

        r = f_x x/z + o_r,   c = f_y y/z + o_c,   [x, y, z] = p_CQ = R_WCᵀ (p_WQ − p_WC)

    with Drake's camera frame (z the optical axis, x to the image's right, y down), so r is
    the horizontal pixel coordinate (0 … width − 1) and c the vertical one. NaN where Q is not
    in front of the camera (z ≤ 0) or not finite."""
    x, y, z = np.asarray(R_WC, dtype=float).T @ (np.asarray(p_WQ, float) - np.asarray(p_WC,
                                                                                       float))
    if not z > 0.0:
        return np.full(2, np.nan)
    return np.array([f_x * x / z + o_r, f_y * y / z + o_c])


def in_image(rc, width: int, height: int, margin: float) -> bool:
    """Whether the pixel position ``rc`` lies in the image, at least ``margin`` px inside its
    edges (pixel-centre coordinates: the image spans [−0.5, width − 0.5] × [−0.5, height −
    0.5]). False for NaN."""
    r, c = rc
    return bool(-0.5 + margin <= r <= width - 0.5 - margin
                and -0.5 + margin <= c <= height - 0.5 - margin)


def tcp_yaw(R_WT: np.ndarray, heading_T) -> float:
    """The heading of the TCP about world z: the angle atan2(h_y, h_x) of its axis
    ``heading_T`` (TCP frame) in the world, h = R_WT heading_T. NaN where h is vertical
    (within 1e-6)."""
    h = np.asarray(R_WT, dtype=float) @ np.asarray(heading_T, dtype=float)
    if math.hypot(h[0], h[1]) < 1e-6:
        return math.nan
    return math.atan2(h[1], h[0])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def moved_camera(p_WT, R_WC: np.ndarray, p_WC, axis: int,
                 step: float) -> tuple[np.ndarray, np.ndarray]:
    """The camera pose (R_WC', p_WC') after the TCP moves ``step`` along ``axis`` (an
    :data:`AXES` index) and the camera moves with it rigidly: a translation (0–2) moves both
    by ``step`` along the world axis; a yaw (3) turns both by ``step`` about the world z axis
    through the TCP's origin (R' = R_z(step) R, p_C' = p_T + R_z(step)(p_C − p_T))."""
    R_WC = np.asarray(R_WC, dtype=float)
    p_WC = np.asarray(p_WC, dtype=float)
    if axis < 3:
        p = p_WC.copy()
        p[axis] += step
        return R_WC, p
    if axis != YAW:
        raise ValueError(f"moved_camera: axis {AXES[axis]!r} is not suggested")
    Rz = _rot_z(step)
    p_WT = np.asarray(p_WT, dtype=float)
    return Rz @ R_WC, p_WT + Rz @ (p_WC - p_WT)


def _check_int(where: str, key: str, value, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ScenarioError(f"{where}: {key}: expected an integer >= {low} and <= {high}, "
                            f"got {value!r}")


@dataclasses.dataclass(frozen=True)
class MoveSuggestionParams:
    """Parameters of :class:`MoveSuggestion`. Where the paper gives no number the default is
    ours, with its reason."""
    groups: typing.List[typing.List[str]] = dataclasses.field(
        default_factory=lambda: [["z"], ["y", "yaw"], ["x"]])
    """The axis groups in FSM order, each the names of its axes (``x``, ``y``, ``z``: world
    translations; ``yaw``: the pan about world z) in the order they are tried within the
    group. Default: the order of UCF Fig. 16 — up, then left with the pan, then forward
    (world x forward, y left, z up). An axis in no group is neither suggested nor checked
    (a 2-D participant: ``[[y], [x]]``). (Nested lists: read with
    :func:`~assistive_drake.typed_yaml.load_typed`; Drake's ``yaml_load_typed`` does not
    build them.)"""
    delay_s: float = 2.5
    """The programmed delay before a suggestion comes on, s: after the previous one was
    reached, and after the object was detected (UCF §5, Table 2: 2.5 s; 0 turns it off, as
    the paper allows)."""
    k_c: int = 2
    """The shrink coefficient k_c ∈ ℕ of X_ud,i = X_i + N e_X,i / k_c (the paper gives no
    value: ours, 2 — the smallest integer that shrinks, so each shrink keeps as much of the
    step as one can)."""
    max_shrinks: int = 3
    """At most this many shrinks of one step (ours: down to 1/8 of the error — a smaller step
    mostly adds delays; the axis waits for another axis of its group or the next pass)."""
    max_pieces: int = 4
    """At most this many suggestions per axis in one pass: a motion broken down by shrinks
    into more pieces waits for the next pass (ours: Fig. 16 breaks the left motion into two;
    the bound keeps a pass finite whatever the user does, so ``max_cycles`` can end it)."""
    max_cycles: int = 3
    """Passes over the groups before the failure state (the paper gives none: ours — one pass
    reaches the pose when the suggestions are followed, a second corrects a follower's
    drift, a third its drift again; beyond that the user is better off approaching
    manually)."""
    position_tolerance: float = 0.01
    """A translation axis is reached (its temporary waypoint, and the desired position at
    the end) within this, m (ours: 1 cm, the residual error UCF's tactile envelopment, §3.4,
    is built to absorb)."""
    yaw_tolerance_deg: float = 5.0
    """The pan is reached within this, degrees (ours: 5°, a 0.2 m pre-approach then points
    within 2 cm of the object)."""
    width: int = 640
    """Gripper camera image width, px. Default: the PrimeSense RGB-D camera on UCF-MANUS's
    gripper (§2.2, Fig. 2), 640 × 480, 45° vertical field of view (58° horizontal)."""
    height: int = 480
    fov_y_deg: float = 45.0
    """Vertical field of view, degrees (square pixels: f_x = f_y)."""
    margin_px: float = 40.0
    """The object's projected centre must stay this far inside the image edges, px (ours:
    about half the image width of a 7.2 cm bottle at 0.5 m, f ≈ 580 px: the bottle stays
    mostly visible)."""
    heading_axis: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 1.0])
    """The TCP-frame axis whose horizontal heading is the TCP's yaw (default z: the hand's
    approach axis)."""
    period: float = 0.02
    """Update period, s (the planner's 50 Hz, DESIGN §3)."""

    def check(self, where: str = "MoveSuggestionParams", key: str = "") -> None:
        p = f"{key}." if key else ""
        if not isinstance(self.groups, (list, tuple)) or not self.groups:
            raise ScenarioError(f"{where}: {p}groups: expected a non-empty list of axis "
                                f"groups (e.g. [[z], [y, yaw], [x]]), got {self.groups!r}")
        seen = set()
        for i, group in enumerate(self.groups):
            names = list(group) if isinstance(group, (list, tuple)) else []
            if not names or not all(isinstance(name, str) for name in names):
                raise ScenarioError(f"{where}: {p}groups[{i}]: expected axis names among "
                                    f"{', '.join(SUGGESTED_AXES)}, got {group!r}")
            for name in names:
                if name in ("pitch", "roll"):
                    raise ScenarioError(f"{where}: {p}groups[{i}]: {name} is not suggested "
                                        f"(the desired pose has a position and a yaw only)")
                if name not in SUGGESTED_AXES:
                    raise ScenarioError(f"{where}: {p}groups[{i}]: expected axis names among "
                                        f"{', '.join(SUGGESTED_AXES)}, got {name!r}")
                if name in seen:
                    raise ScenarioError(f"{where}: {p}groups[{i}]: axis {name} is already "
                                        f"in an earlier group")
                seen.add(name)
        check_number(where, f"{p}delay_s", self.delay_s, low=0.0, high=60.0)
        _check_int(where, f"{p}k_c", self.k_c, 2, 100)
        _check_int(where, f"{p}max_shrinks", self.max_shrinks, 0, 20)
        _check_int(where, f"{p}max_pieces", self.max_pieces, 1, 100)
        _check_int(where, f"{p}max_cycles", self.max_cycles, 1, 100)
        check_number(where, f"{p}position_tolerance", self.position_tolerance, low=0.0,
                     low_open=True, high=0.5)
        check_number(where, f"{p}yaw_tolerance_deg", self.yaw_tolerance_deg, low=0.0,
                     low_open=True, high=90.0)
        _check_int(where, f"{p}width", self.width, 16, 4096)
        _check_int(where, f"{p}height", self.height, 16, 4096)
        check_number(where, f"{p}fov_y_deg", self.fov_y_deg, low=1.0, high=170.0)
        check_number(where, f"{p}margin_px", self.margin_px, low=0.0,
                     high=min(self.width, self.height) / 2.0 - 1.0)
        check_numbers(where, f"{p}heading_axis", self.heading_axis, 3)
        if not np.linalg.norm(self.heading_axis) > 1e-9:
            raise ScenarioError(f"{where}: {p}heading_axis: expected a non-zero vector, got "
                                f"{list(self.heading_axis)!r}")
        check_number(where, f"{p}period", self.period, low=0.0, low_open=True, high=1.0)


class MoveSuggestion(LeafSystem):
    """UCF-MANUS's move-suggestion mode: one single-axis motion at a time toward the desired
    pre-approach pose, chosen so that the object stays in the gripper camera's view.

    .. pydrake_system::

        name: MoveSuggestion
        input_ports:
        - X_WT
        - X_WC
        - p_WObject
        - p_WDesired
        - yaw_desired (optional)
        output_ports:
        - suggestion
        - suggested_velocity
        - in_view

    Inputs: ``X_WT`` the TCP's pose in world and ``X_WC`` the gripper camera's (7-vectors
    ``[qw, qx, qy, qz, x, y, z]``; the camera frame is Drake's ``RgbdSensor``'s: +z the
    optical axis, +x to the image's right, +y down), ``p_WObject`` the object's estimated
    position (perception's; NaN: not detected), ``p_WDesired`` the desired pre-approach TCP
    position and ``yaw_desired`` its heading about world z (rad, of the TCP's
    ``heading_axis``; unconnected or NaN: the heading from ``p_WDesired`` to the object, as
    UCF's autonomous approach points the hand at the object, §3.3 θ_yd = atan2(e_o,y, e_o,x)).

    **The configuration and its error** (§4.2): X = [x, y, z, yaw] of the TCP (yaw
    :func:`tcp_yaw`), e_X = X_d − X (yaw wrapped to [−π, π)). The printed equations lost
    their signs; with this e_X the temporary waypoint of the i-th suggestion and its shrink are

        X_d,i  = X_i + N e_X,i            N: 1 on the suggested axis, 0 elsewhere
        X_ud,i = X_i + N e_X,i / k_c      (repeated: k_c^n, n ≤ ``max_shrinks``)

    (the step goes toward X_d; with the paper's other reading e_X = X − X_d both would have a
    minus sign — the same waypoint). Before a step is suggested the object is projected into
    the camera moved rigidly with the TCP to the waypoint (:func:`moved_camera`), r = f_x x/z
    + o_r, c = f_y y/z + o_c (:func:`project_pixel`; intrinsics of the rendered
    :class:`~assistive_drake.perception.camera.PinholeCamera` of ``width``, ``height``,
    ``fov_y_deg``); it must lie ``margin_px`` inside the image (:func:`in_image`), else the
    step is divided by k_c.

    **The FSM** (Fig. 13), every ``period``, its state in the context:

    * ``WAITING`` → ``SUGGESTING``: the object is detected and ``delay_s`` has passed since
      it was detected or the previous suggestion was reached. The suggestion is chosen in
      the current group among its *open* axes — error above the tolerance, not yet closed in
      this pass — in the group's order, except that after a shrunk step the group's other
      axes come first (Fig. 16: the left motion broken down by a pan right, then left
      again). The first of them with a step (the full error, else shrunk, never below the
      tolerance) that keeps the object in view is suggested: ``direction`` its sign, the
      temporary target the waypoint's value on that axis. A full step closes its axis for
      the pass (its waypoint is the desired value: what the user leaves of it is the next
      pass's), a shrunk one leaves it open, up to ``max_pieces`` suggestions. A group with
      no open axis that can move without losing the object is over (the paper's "change to
      the next state") and the next group is tried at once.
    * ``SUGGESTING`` → ``WAITING``: the suggested axis has reached its temporary target
      (within tolerance, or passed it: an overshoot is corrected by a later suggestion).
    * After the last group: ``DONE`` if every grouped axis is within tolerance of the desired
      pose (the user approaches and grasps); otherwise back to the first group, one pass
      more; after ``max_cycles`` passes ``FAILED`` (the user is told to approach manually).
      ``DONE`` and ``FAILED`` are final. (The printed §4.2 says "If not, the suggestion will
      switch to the first state. Otherwise, a failure state is generated": read here as a
      failure once the passes are used up; the paper gives no count.)
    * The object not detected (``p_WObject`` or ``p_WDesired`` not finite, or a pose input
      not finite): ``WAITING``, no suggestion; a suggestion in progress is withdrawn, and
      the delay starts again when the object is detected again (group and pass are kept).

    Outputs (state, sampled at the updates): ``suggestion`` = [axis index (:data:`AXES`; −1
    none), direction ±1 (0 none), :class:`SuggestionState` code]; ``suggested_velocity`` the
    unit world direction of a suggested translation (zeros for none or a pan);
    ``in_view`` 1 when the object projects inside the image (with the margin) now.
    Every change of the suggestion is a :class:`SuggestionRecord` in abstract state
    (:meth:`records`).

    Not modelled: the paper's collision exception (a waypoint that would make the arm hit the
    camera skips to the next state) — this system has no geometry of the arm.
    """

    def __init__(self, params: MoveSuggestionParams | None = None):
        super().__init__()
        self._params = params = params if params is not None else MoveSuggestionParams()
        params.check()
        self._camera = PinholeCamera(int(params.width), int(params.height),
                                     math.radians(params.fov_y_deg))
        self._intrinsics = (self._camera.f, self._camera.f, self._camera.cx, self._camera.cy)
        self._groups = tuple(tuple(AXES.index(name) for name in g)
                             for g in params.groups)
        self._grouped = tuple(a for g in self._groups for a in g)
        heading = np.asarray(params.heading_axis, dtype=float)
        self._heading = heading / np.linalg.norm(heading)
        self._tolerance = np.array([params.position_tolerance] * 3
                                   + [math.radians(params.yaw_tolerance_deg)])
        self._inputs = {}
        for name, size in (("X_WT", 7), ("X_WC", 7), ("p_WObject", 3), ("p_WDesired", 3),
                           ("yaw_desired", 1)):
            self._inputs[name] = self.DeclareVectorInputPort(name=name, size=size)
        # The state code, the suggestion (axis, direction, the axis's value at the waypoint,
        # the step and its shrinks), the group and pass, when the next suggestion may come,
        # whether the object is detected, the last axis suggested in this group and whether
        # its step was shrunk, per axis its suggestions in this pass and whether it is
        # closed for the pass, and whether the object is in view.
        self._layout = L = StateLayout(
            "state", "axis", "direction", "target", "step", "shrinks", "group", "cycle",
            "t_ready", "detected", "last_axis", "last_shrunk", ("pieces", len(SUGGESTED_AXES)),
            ("closed", len(SUGGESTED_AXES)), "in_view")
        self._state = self.DeclareDiscreteState(vector=L.vector(
            state=float(SuggestionState.WAITING), axis=-1.0, last_axis=-1.0))
        self._records = self.DeclareAbstractState(model_value=Value[object](RecordLog()))
        xd = {self.xd_ticket()}
        self._outputs = {
            "suggestion": self.DeclareVectorOutputPort(
                name="suggestion", size=3, calc=self._calc_suggestion,
                prerequisites_of_calc=xd),
            "suggested_velocity": self.DeclareVectorOutputPort(
                name="suggested_velocity", size=3, calc=self._calc_velocity,
                prerequisites_of_calc=xd),
            "in_view": self.DeclareVectorOutputPort(
                name="in_view", size=1, calc=self._calc_in_view, prerequisites_of_calc=xd),
        }
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                    update=self._update)

    # Accessors ------------------------------------------------------------------------------
    @property
    def params(self) -> MoveSuggestionParams:
        return self._params

    @property
    def camera(self) -> PinholeCamera:
        """The camera model whose intrinsics the projection uses (its ``X_PC`` is unused: the
        pose comes from ``X_WC``)."""
        return self._camera

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """(f_x, f_y, o_r, o_c) of the projection, px."""
        return self._intrinsics

    @property
    def groups(self) -> tuple[tuple[str, ...], ...]:
        """The axis groups by name, in FSM order."""
        return tuple(tuple(AXES[a] for a in g) for g in self._groups)

    @property
    def state_layout(self) -> StateLayout:
        return self._layout

    def get_input_port_X_WT(self):
        return self._inputs["X_WT"]

    def get_input_port_X_WC(self):
        return self._inputs["X_WC"]

    def get_input_port_p_WObject(self):
        return self._inputs["p_WObject"]

    def get_input_port_p_WDesired(self):
        return self._inputs["p_WDesired"]

    def get_input_port_yaw_desired(self):
        return self._inputs["yaw_desired"]

    def get_output_port_suggestion(self):
        return self._outputs["suggestion"]

    def get_output_port_suggested_velocity(self):
        return self._outputs["suggested_velocity"]

    def get_output_port_in_view(self):
        return self._outputs["in_view"]

    def state(self, context) -> SuggestionState:
        """The FSM's state code in ``context`` (this system's context)."""
        return SuggestionState(int(self._x(context)[self._layout.state]))

    def cycles(self, context) -> int:
        """Completed passes over the groups."""
        return int(self._x(context)[self._layout.cycle])

    def records(self, context) -> tuple:
        """Every :class:`SuggestionRecord` so far, oldest first."""
        return context.get_abstract_state(self._records).get_value()

    def project(self, p_WQ, X_WC_vector) -> np.ndarray:
        """(r, c) of the world point ``p_WQ`` in the camera at pose vector ``X_WC_vector``."""
        X = pose_from_vector(np.asarray(X_WC_vector, dtype=float))
        return project_pixel(p_WQ, X.rotation().matrix(), X.translation(), *self._intrinsics)

    # Outputs --------------------------------------------------------------------------------
    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _calc_suggestion(self, context, output):
        L = self._layout
        x = self._x(context)
        output.SetFromVector([x[L.axis], x[L.direction], x[L.state]])

    def _calc_velocity(self, context, output):
        L = self._layout
        x = self._x(context)
        v = np.zeros(3)
        axis = int(x[L.axis])
        if int(x[L.state]) == SuggestionState.SUGGESTING and 0 <= axis < 3:
            v[axis] = x[L.direction]
        output.SetFromVector(v)

    def _calc_in_view(self, context, output):
        output.SetAtIndex(0, self._x(context)[self._layout.in_view])

    # The law --------------------------------------------------------------------------------
    def _inputs_now(self, context):
        """(p_WT, R_WT, p_WC, R_WC, p_WObject, X_desired [x, y, z, yaw]) or None where the
        object or the goal is unknown."""
        values = {name: np.asarray(self._inputs[name].Eval(context), dtype=float)
                  for name in ("X_WT", "X_WC", "p_WObject", "p_WDesired")}
        if not all(np.all(np.isfinite(v)) for v in values.values()):
            return None
        if min(np.linalg.norm(values["X_WT"][:4]), np.linalg.norm(values["X_WC"][:4])) < 1e-9:
            return None
        X_WT = pose_from_vector(values["X_WT"])
        X_WC = pose_from_vector(values["X_WC"])
        p_obj, p_des = values["p_WObject"], values["p_WDesired"]
        port = self._inputs["yaw_desired"]
        yaw_d = float(port.Eval(context)[0]) if port.HasValue(context) else math.nan
        if not math.isfinite(yaw_d):
            d = p_obj[:2] - p_des[:2]
            yaw_d = math.atan2(d[1], d[0]) if math.hypot(*d) > 1e-6 else math.nan
        return (X_WT.translation(), X_WT.rotation().matrix(), X_WC.translation(),
                X_WC.rotation().matrix(), p_obj, np.r_[p_des, yaw_d])

    def _configuration(self, p_WT, R_WT) -> np.ndarray:
        return np.r_[p_WT, tcp_yaw(R_WT, self._heading)]

    def _error(self, q, X_d) -> np.ndarray:
        """e_X = X_d − X (yaw wrapped; 0 where the yaw or its goal is undefined)."""
        e = X_d - q
        e[YAW] = wrap_angle(e[YAW]) if math.isfinite(e[YAW]) else 0.0
        return e

    def _keeps_in_view(self, p_WT, R_WC, p_WC, p_obj, axis: int, step: float) -> bool:
        """Whether the object projects inside the image with the camera moved by ``step``
        along ``axis``. A translation is checked at its end: along a straight camera path
        each pixel coordinate is a ratio of affine functions of the distance travelled (depth
        affine too), so it is monotone while the depth stays positive — both ends in view
        means the whole step is. A pan is checked at :data:`PAN_SAMPLES` angles."""
        p = self._params
        fractions = ((1.0,) if axis < 3 else
                     tuple((k + 1) / PAN_SAMPLES for k in range(PAN_SAMPLES)))
        for s in fractions:
            R, pc = moved_camera(p_WT, R_WC, p_WC, axis, s * step)
            if not in_image(project_pixel(p_obj, R, pc, *self._intrinsics), p.width,
                            p.height, p.margin_px):
                return False
        return True

    def _choose(self, x, g: int, e, p_WT, R_WC, p_WC, p_obj):
        """(axis, step, shrinks) to suggest in group ``g``, or None: the group is over."""
        L, p = self._layout, self._params
        closed = x[L.closed]
        pending = [a for a in self._groups[g]
                   if abs(e[a]) > self._tolerance[a] and closed[a] < 0.5]
        last = int(x[L.last_axis])
        if last in pending and x[L.last_shrunk] > 0.5 and len(pending) > 1:
            i = pending.index(last)
            pending = pending[i + 1:] + pending[:i + 1]  # the others before the shrunk axis
        for a in pending:
            step = float(e[a])
            for n in range(p.max_shrinks + 1):
                if abs(step) < self._tolerance[a]:
                    break
                if self._keeps_in_view(p_WT, R_WC, p_WC, p_obj, a, step):
                    return a, step, n
                step /= p.k_c
        return None

    def _update(self, context, next_state):
        L, p = self._layout, self._params
        t = context.get_time()
        x = self._x(context).copy()
        records = []

        def record(cause: str, step: float = 0.0, shrinks: int = 0) -> None:
            axis = int(x[L.axis])
            entry = SuggestionRecord(
                t, SuggestionState(int(x[L.state])).name, AXES[axis] if axis >= 0 else "",
                int(x[L.direction]), step, shrinks, int(x[L.group]), int(x[L.cycle]), cause)
            records.append(entry)
            _log.info("move suggestion: %.2f s %s %s%s (%s)", t, entry.state, entry.axis,
                      f" {entry.direction:+d}" if entry.axis else "", cause)

        def clear(state: SuggestionState) -> None:
            x[L.state] = float(state)
            x[L.axis], x[L.direction] = -1.0, 0.0

        now = self._inputs_now(context)
        if now is None:
            x[L.in_view] = 0.0
        else:
            p_WT, R_WT, p_WC, R_WC, p_obj, X_d = now
            x[L.in_view] = float(in_image(project_pixel(p_obj, R_WC, p_WC, *self._intrinsics),
                                          p.width, p.height, p.margin_px))
        state = SuggestionState(int(x[L.state]))
        if state in (SuggestionState.DONE, SuggestionState.FAILED):
            pass
        elif now is None:
            if x[L.detected] > 0.5:
                x[L.detected] = 0.0
                clear(SuggestionState.WAITING)
                record("sensor: object lost")
        else:
            if x[L.detected] < 0.5:
                x[L.detected] = 1.0
                x[L.t_ready] = t + p.delay_s
                clear(SuggestionState.WAITING)
                record("sensor: object detected")
            q = self._configuration(p_WT, R_WT)
            if state == SuggestionState.SUGGESTING and self._reached(x, q):
                clear(SuggestionState.WAITING)
                x[L.t_ready] = t + p.delay_s
                record("sensor: position reached")
            if (SuggestionState(int(x[L.state])) == SuggestionState.WAITING
                    and t >= x[L.t_ready] - TIME_TOLERANCE):
                self._plan(x, q, self._error(q, X_d), p_WT, R_WC, p_WC, p_obj, record, clear)
        if records:
            next_state.get_mutable_abstract_state(self._records).set_value(
                self.records(context) + tuple(records))
        next_state.get_mutable_discrete_state(self._state).SetFromVector(x)

    def _reached(self, x, q) -> bool:
        """The suggested axis is at its temporary target, or past it."""
        L = self._layout
        a = int(x[L.axis])
        if not math.isfinite(q[a]):
            return False
        diff = q[a] - x[L.target]
        if a == YAW:
            diff = wrap_angle(diff)
        return x[L.direction] * diff >= -self._tolerance[a]

    def _plan(self, x, q, e, p_WT, R_WC, p_WC, p_obj, record, clear) -> None:
        """The next suggestion, or the end of the group(s) and pass(es): DONE or FAILED."""
        L, p = self._layout, self._params
        delay = f"delay: {p.delay_s:g} s over"
        g = int(x[L.group])
        while True:  # each pass without a suggestion ends in DONE or counts a cycle
            choice = self._choose(x, g, e, p_WT, R_WC, p_WC, p_obj)
            if choice is not None:
                a, step, n = choice
                x[L.state] = float(SuggestionState.SUGGESTING)
                x[L.axis], x[L.direction] = float(a), math.copysign(1.0, step)
                x[L.target] = q[a] + step if a != YAW else wrap_angle(q[a] + step)
                x[L.step], x[L.shrinks] = step, float(n)
                x[L.last_axis], x[L.last_shrunk] = float(a), 1.0 if n > 0 else 0.0
                pieces, closed = x[L.pieces], x[L.closed]
                pieces[a] += 1.0
                if n == 0 or pieces[a] >= p.max_pieces:
                    closed[a] = 1.0
                record(delay + (f"; step / {p.k_c}^{n}: the full step loses the object"
                                if n else ""), step, n)
                return
            g += 1
            x[L.last_axis], x[L.last_shrunk] = -1.0, 0.0
            if g < len(self._groups):
                x[L.group] = float(g)
                continue
            g = 0
            x[L.group] = 0.0
            x[L.pieces], x[L.closed] = 0.0, 0.0
            off = [AXES[a] for a in self._grouped if abs(e[a]) > self._tolerance[a]]
            if not off:
                clear(SuggestionState.DONE)
                record("sensor: desired pose reached")
                return
            x[L.cycle] += 1.0
            if x[L.cycle] >= p.max_cycles:
                clear(SuggestionState.FAILED)
                record(f"sensor: {', '.join(off)} not reached after {p.max_cycles} passes")
                return
