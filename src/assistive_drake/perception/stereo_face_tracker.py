"""Stereo face tracking by two one-dimensional searches (ISAC paper §III.C)."""

# No `from __future__ import annotations`: yaml_load_typed reads the params' real types.

import dataclasses
import typing

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from ..validation import ScenarioError, check_choice, check_number, check_numbers
from .camera import PinholeCamera
from .haar_face_detector import HaarParams, detect_faces, frontal_face_cascade

__all__ = ["FaceTrackerConfig", "StereoFaceTracker", "StereoFaceTrackerParams",
           "hairline_search", "column_search", "track_point"]

_GRAY = np.array([0.299, 0.587, 0.114])


@dataclasses.dataclass(frozen=True)
class StereoFaceTrackerParams:
    """Parameters of :class:`StereoFaceTracker`."""
    mode: str = "isac"
    """``isac``: the two 1-D searches on the thresholded image; ``haar``: OpenCV's frontal
    face cascade in each image (for real images; much slower)."""
    threshold: float = 60.0
    """Grey level (0–255) below which a pixel is foreground (the dark hair)."""
    search_half_window: int = 16
    """Half length (px) of the vertical 1-D search around the previous row."""
    row_offsets: typing.List[int] = dataclasses.field(
        default_factory=lambda: list(range(1, 13)))
    """Rows above the hairline (px) searched horizontally for the head's centre column;
    their mean is taken (ISAC: several tracking points per image against noise)."""
    min_disparity: float = 2.0
    """A smaller disparity (px) is no stereo match."""
    forehead_depth: float = 0.095
    """How much nearer the cameras the hairline point is than the centre line of the head's
    outline (m): the disparity of the outline's centre column gives the depth of the head's
    axis, the tracked point lies on the front of the head (about one head radius nearer)."""
    velocity_window: int = 4
    """Frames of the least-squares line whose slope is the head velocity."""
    sudden_speed: float = 0.15
    """Head speed toward the arm (m/s) above which the sudden-motion flag rises."""
    toward_arm: typing.List[float] = dataclasses.field(default_factory=lambda: [-1.0, 0.0, 0.0])
    """Direction from the user's head toward the arm, world frame (normalised)."""
    hold_time: float = 0.5
    """The flag stays up this long (s) after the last frame above the threshold."""
    max_step: float = 0.1
    """A forehead jump larger than this (m) in one frame is a tracking failure."""
    period: float = 1.0 / 30.0
    """Camera frame period, s."""
    haar: HaarParams = dataclasses.field(default_factory=HaarParams)

    def check(self, where: str, key: str) -> None:
        check_choice(where, f"{key}.mode", self.mode, ("isac", "haar"))
        check_number(where, f"{key}.threshold", self.threshold, low=0.0, high=255.0)
        check_number(where, f"{key}.search_half_window", self.search_half_window, low=2,
                     high=200)
        if not self.row_offsets:
            raise ScenarioError(f"{where}: {key}.row_offsets: expected at least one row")
        for i, r in enumerate(self.row_offsets):
            check_number(where, f"{key}.row_offsets[{i}]", r, low=1, high=200)
        check_number(where, f"{key}.min_disparity", self.min_disparity, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.forehead_depth", self.forehead_depth, low=0.0, high=0.5)
        check_number(where, f"{key}.velocity_window", self.velocity_window, low=2, high=60)
        check_number(where, f"{key}.sudden_speed", self.sudden_speed, low=0.0, low_open=True)
        check_numbers(where, f"{key}.toward_arm", self.toward_arm, 3)
        if not np.linalg.norm(self.toward_arm) > 0:
            raise ScenarioError(f"{where}: {key}.toward_arm: expected a non-zero direction")
        check_number(where, f"{key}.hold_time", self.hold_time, low=0.0)
        check_number(where, f"{key}.max_step", self.max_step, low=0.0, low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True, high=1.0)
        self.haar.check(where, f"{key}.haar")


@dataclasses.dataclass(frozen=True)
class FaceTrackerConfig:
    """The face tracker part (:func:`~assistive_drake.parts.add_face_tracker`): which of the
    station's cameras form the stereo rig, whose face it tracks, and the tracker itself."""
    cameras: typing.List[str] = dataclasses.field(
        default_factory=lambda: ["left_camera", "right_camera"])
    """The rig: the names of two of the station's ``drivers.cameras`` (left, right), fixed
    in the world and rectified (same aim, ``x_offset`` ∓ baseline/2)."""
    user_model: str = "seated_user"
    """Model instance of the user (its ``forehead`` and ``mouth`` frames at t = 0 calibrate
    the tracker's offsets, as ISAC's operator picks the point)."""
    tracker: StereoFaceTrackerParams = dataclasses.field(
        default_factory=StereoFaceTrackerParams)

    def check(self, where: str, key: str) -> None:
        if len(self.cameras) != 2 or len(set(self.cameras)) != 2:
            raise ScenarioError(f"{where}: {key}.cameras: expected two different camera "
                                f"names (left, right), got {list(self.cameras)}")
        self.tracker.check(where, f"{key}.tracker")


def _dark(pixels: np.ndarray, threshold: float) -> np.ndarray:
    """Foreground mask of a run of RGB(A) pixels (n, ≥3)."""
    return pixels[:, :3] @ _GRAY < threshold


def hairline_search(image: np.ndarray, u: float, v: float, half_window: int,
                    threshold: float) -> float | None:
    """The vertical 1-D search: in column ``u``, the dark→light edge (going down) nearest to
    row ``v`` within ±half_window: the lower boundary of the hair, the forehead's top.
    Returns the boundary's row (between the last dark and the first light pixel) or None."""
    h, w = image.shape[:2]
    c = int(round(u))
    if not (0 <= c < w and np.isfinite(v)):
        return None
    r0, r1 = max(0, int(round(v)) - half_window), min(h, int(round(v)) + half_window + 1)
    if r1 - r0 < 2:
        return None
    dark = _dark(image[r0:r1, c], threshold)
    edges = np.flatnonzero(dark[:-1] & ~dark[1:])
    if edges.size == 0:
        return None
    rows = r0 + edges + 0.5
    return float(rows[np.argmin(np.abs(rows - v))])


def column_search(image: np.ndarray, u: float, row: int, threshold: float) -> float | None:
    """The horizontal 1-D search: in ``row``, the run of dark pixels through column ``u``;
    returns the run's centre column, or None if ``(row, u)`` is not dark."""
    h, w = image.shape[:2]
    c = int(round(u))
    if not (0 <= row < h and 0 <= c < w):
        return None
    dark = _dark(image[row], threshold)
    if not dark[c]:
        return None
    light = np.flatnonzero(~dark)
    left = light[light < c]
    right = light[light > c]
    first = left[-1] + 1 if left.size else 0
    last = right[0] - 1 if right.size else w - 1
    return (first + last) / 2.0


def track_point(image, u: float, v: float, params: StereoFaceTrackerParams,
                half_window: int | None = None) -> tuple[float, float] | None:
    """One frame of ISAC's tracking in one image: the row from the vertical search in the
    previous column, then the column from horizontal searches in rows just above it.
    Returns the new (u, v) of the tracked forehead point, or None when it is lost."""
    data = np.asarray(getattr(image, "data", image))
    if data.ndim != 3 or data.shape[2] < 3 or not (np.isfinite(u) and np.isfinite(v)):
        return None
    row = hairline_search(data, u, v, half_window or params.search_half_window,
                          params.threshold)
    if row is None:
        return None
    columns = [column_search(data, u, int(row - 0.5 - k), params.threshold)
               for k in params.row_offsets]
    columns = [c for c in columns if c is not None]
    if not columns:
        return None
    return float(np.mean(columns)), row


class StereoFaceTracker(LeafSystem):
    """Tracks the user's forehead in two rectified colour images; depth by stereo disparity.

    .. pydrake_system::

        name: StereoFaceTracker
        input_ports:
        - left_image
        - right_image
        output_ports:
        - p_WForehead
        - p_WMouth
        - v_WHead
        - sudden_motion
        - valid
        - pixels

    ISAC (Kawamura et al., §III.C): the head has dark hair before a light background, so
    thresholding (grey < ``threshold``) segments it. The tracked point is where the hair
    meets the forehead on the head's centre line. Each frame k, in each image:

        v_k = hairline row found by a vertical 1-D search in column u_{k−1} near v_{k−1}
        u_k = centre of the dark run found by horizontal 1-D searches in rows v_k − δ_j

    (the mean over the rows δ_j of ``row_offsets``). The pair is rectified (same intrinsics
    f, c_x, c_y; the right camera at baseline b along the left camera's x axis), so the
    disparity d = u_L − u_R gives the depth z_a = f b / d of the head's axis (the centre line
    of its outline, where the columns come from), and the hairline point on the front of the
    head, ``forehead_depth`` (δ) nearer (where the rows come from), is in the left camera's
    frame

        x = (u_L − c_x) z_a / f,   y = ((v_L + v_R)/2 − c_y)(z_a − δ) / f,   z = z_a − δ.

    Its world position plus fixed offsets gives ``p_WForehead`` and ``p_WMouth`` (the head is
    taken as translating). ISAC selects the tracking point by hand at the start; here the
    initialization event does that selection from ``initial_forehead`` (the first search
    starts at its projection, with a three times longer window) and, if given
    ``initial_forehead`` and ``initial_mouth`` (the model's frames at t = 0), sets the two
    offsets so that frame 0 is exact. ``v_WHead`` is the slope of the least-squares line
    through the last ``velocity_window`` forehead positions; ``sudden_motion`` is 1 while
    its component toward the arm exceeds ``sudden_speed`` and for ``hold_time`` after.
    When the point is lost in either image, or the stereo match or the step is implausible,
    ``valid`` is 0 and the positions hold their last values; the velocity is then zero
    (nothing non-finite is ever output). ``pixels`` is [u_L, v_L, u_R, v_R].

    In ``mode: haar`` the tracked pixel is instead the top-centre of the face box that
    OpenCV's Haar cascade finds nearest the previous pixel (x + w/2, y + h/4).
    """

    # State layout (one discrete group).
    _PIX, _FH, _MO, _VEL, _FLAG, _VALID, _UNTIL, _OFF_F, _OFF_M, _COUNT = (
        slice(0, 4), slice(4, 7), slice(7, 10), slice(10, 13), 13, 14, 15, slice(16, 19),
        slice(19, 22), 22)
    _HIST = 23

    def __init__(self, left: PinholeCamera, right: PinholeCamera,
                 params: StereoFaceTrackerParams | None = None,
                 initial_forehead=None, initial_mouth=None):
        super().__init__()
        self._params = params = params or StereoFaceTrackerParams()
        params.check("StereoFaceTracker", "params")
        _check_rectified(left, right)
        self._left, self._right = left, right
        self._baseline = float(np.linalg.norm(
            right.X_PC.translation() - left.X_PC.translation()))
        self._toward = np.asarray(params.toward_arm, dtype=float)
        self._toward /= np.linalg.norm(self._toward)
        self._initial_forehead = (None if initial_forehead is None
                                  else np.asarray(initial_forehead, dtype=float).reshape(3))
        self._initial_mouth = (None if initial_mouth is None
                               else np.asarray(initial_mouth, dtype=float).reshape(3))
        self._cascade = frontal_face_cascade() if params.mode == "haar" else None
        n = params.velocity_window
        self._n = n
        self._left_image = self.DeclareAbstractInputPort(
            name="left_image", model_value=Value(ImageRgba8U()))
        self._right_image = self.DeclareAbstractInputPort(
            name="right_image", model_value=Value(ImageRgba8U()))
        state = np.zeros(self._HIST + 4 * n)
        if self._initial_forehead is not None:
            state[self._FH] = self._initial_forehead
            state[self._PIX] = np.r_[left.project(self._initial_forehead),
                                     right.project(self._initial_forehead)]
        if self._initial_mouth is not None:
            state[self._MO] = self._initial_mouth
        self._index = self.DeclareDiscreteState(vector=state)
        outputs = (("p_WForehead", self._FH), ("p_WMouth", self._MO), ("v_WHead", self._VEL),
                   ("sudden_motion", slice(self._FLAG, self._FLAG + 1)),
                   ("valid", slice(self._VALID, self._VALID + 1)), ("pixels", self._PIX))
        self._outputs = {}
        for name, part in outputs:
            self._outputs[name] = self.DeclareVectorOutputPort(
                name=name, size=part.stop - part.start, calc=self._make_calc(part),
                prerequisites_of_calc={self.xd_ticket()})
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)

    # Ports -------------------------------------------------------------------------------
    def get_input_port_left_image(self):
        return self._left_image

    def get_input_port_right_image(self):
        return self._right_image

    def get_output_port_p_WForehead(self):
        return self._outputs["p_WForehead"]

    def get_output_port_p_WMouth(self):
        return self._outputs["p_WMouth"]

    def get_output_port_v_WHead(self):
        return self._outputs["v_WHead"]

    def get_output_port_sudden_motion(self):
        return self._outputs["sudden_motion"]

    def get_output_port_valid(self):
        return self._outputs["valid"]

    def get_output_port_pixels(self):
        return self._outputs["pixels"]

    @property
    def cameras(self) -> tuple[PinholeCamera, PinholeCamera]:
        return self._left, self._right

    def _make_calc(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._index).value()[part])
        return calc

    # The tracking --------------------------------------------------------------------------
    def measure(self, left_image, right_image, pixels, half_window=None):
        """One stereo measurement from the previous ``pixels`` [u_L, v_L, u_R, v_R]:
        (new pixels, feature point in the world) or None when lost."""
        if self._params.mode == "haar":
            found = [self._haar_point(image, pixels[2 * k:2 * k + 2])
                     for k, image in enumerate((left_image, right_image))]
        else:
            found = [track_point(image, pixels[2 * k], pixels[2 * k + 1], self._params,
                                 half_window)
                     for k, image in enumerate((left_image, right_image))]
        if found[0] is None or found[1] is None:
            return None
        (uL, vL), (uR, vR) = found
        point = self.triangulate(uL, vL, uR, vR)
        if point is None:
            return None
        return np.array([uL, vL, uR, vR]), point

    def triangulate(self, uL, vL, uR, vR) -> np.ndarray | None:
        """World point of a rectified stereo match, or None for a too small disparity."""
        d = uL - uR
        if not (np.isfinite(d) and d >= self._params.min_disparity):
            return None
        cam = self._left
        z_axis = cam.f * self._baseline / d
        z = z_axis - self._params.forehead_depth
        if not z > 0:
            return None
        v = 0.5 * (vL + vR)
        p_C = np.array([(uL - cam.cx) * z_axis / cam.f, (v - cam.cy) * z / cam.f, z])
        return cam.X_PC.multiply(p_C)

    def _haar_point(self, image, previous):
        boxes = detect_faces(image, self._cascade, self._params.haar)
        if not len(boxes):
            return None
        points = np.column_stack([boxes[:, 0] + boxes[:, 2] / 2, boxes[:, 1] + boxes[:, 3] / 4])
        if np.all(np.isfinite(previous)):
            k = int(np.argmin(np.linalg.norm(points - previous, axis=1)))
        else:
            k = 0
        return tuple(points[k])

    def _initialize(self, context, discrete_state):
        state = context.get_discrete_state(self._index).value().copy()
        if self._initial_forehead is not None:
            found = self.measure(self._left_image.Eval(context), self._right_image.Eval(context),
                                 state[self._PIX], 3 * self._params.search_half_window)
            if found is not None:
                pixels, point = found
                state[self._PIX] = pixels
                state[self._OFF_F] = self._initial_forehead - point
                state[self._FH] = self._initial_forehead
                if self._initial_mouth is not None:
                    state[self._OFF_M] = self._initial_mouth - point
                    state[self._MO] = self._initial_mouth
                state[self._VALID] = 1.0
                self._push(state, point + state[self._OFF_F], context.get_time())
        discrete_state.get_mutable_vector(self._index).SetFromVector(state)

    def _push(self, state, p, t):
        n, h = self._n, self._HIST
        positions = state[h:h + 3 * n].reshape(n, 3)
        times = state[h + 3 * n:h + 4 * n]
        positions[1:] = positions[:-1].copy()
        times[1:] = times[:-1].copy()
        positions[0], times[0] = p, t
        state[self._COUNT] = min(n, state[self._COUNT] + 1)

    def _velocity(self, state) -> np.ndarray:
        n, h = int(state[self._COUNT]), self._HIST
        if n < 2:
            return np.zeros(3)
        positions = state[h:h + 3 * self._n].reshape(self._n, 3)[:n]
        times = state[h + 3 * self._n:h + 4 * self._n][:n]
        dt = times - times.mean()
        denominator = dt @ dt
        if not denominator > 0:
            return np.zeros(3)
        return dt @ (positions - positions.mean(axis=0)) / denominator

    def _update(self, context, discrete_state):
        p = self._params
        t = context.get_time()
        state = context.get_discrete_state(self._index).value().copy()
        found = self.measure(self._left_image.Eval(context), self._right_image.Eval(context),
                             state[self._PIX])
        ok = found is not None
        if ok:
            pixels, point = found
            forehead = point + state[self._OFF_F]
            if (state[self._COUNT] > 0 and np.linalg.norm(
                    forehead - state[self._FH]) > p.max_step):
                ok = False
        if ok:
            state[self._PIX] = pixels
            state[self._FH] = forehead
            state[self._MO] = point + state[self._OFF_M]
            if not (state[self._COUNT] > 0 and t <= state[self._HIST + 3 * self._n]):
                self._push(state, forehead, t)
            state[self._VEL] = self._velocity(state)
        else:
            state[self._VEL] = 0.0
            state[self._COUNT] = 0.0  # the velocity restarts from fresh frames
        state[self._VALID] = 1.0 if ok else 0.0
        if ok and state[self._VEL] @ self._toward > p.sudden_speed:
            state[self._UNTIL] = t + p.hold_time
            state[self._FLAG] = 1.0
        else:
            state[self._FLAG] = 1.0 if t < state[self._UNTIL] else 0.0
        discrete_state.get_mutable_vector(self._index).SetFromVector(state)


def _check_rectified(left: PinholeCamera, right: PinholeCamera) -> None:
    if (left.width, left.height, left.fov_y) != (right.width, right.height, right.fov_y):
        raise ValueError("StereoFaceTracker: the two cameras must have the same intrinsics")
    R_L, R_R = left.X_PC.rotation(), right.X_PC.rotation()
    if not np.allclose(R_L.matrix(), R_R.matrix(), atol=1e-9):
        raise ValueError("StereoFaceTracker: the cameras are not rectified (their "
                         "orientations differ)")
    offset = R_L.inverse().multiply(right.X_PC.translation() - left.X_PC.translation())
    if not (offset[0] > 0 and np.allclose(offset[1:], 0.0, atol=1e-9)):
        raise ValueError("StereoFaceTracker: the right camera must sit on the left camera's "
                         f"+x axis, got offset {offset.round(4).tolist()} in its frame")
