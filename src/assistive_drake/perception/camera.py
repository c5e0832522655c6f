"""Pinhole cameras: their poses, projections, stereo rigs and the Drake sensors that render them.

Not a system. Camera frames follow Drake's (and OpenCV's) convention: z forward along the
optical axis, x to the right of the image, y down. Pixel coordinates ``(u, v)`` are (column,
row) with integer values at pixel centres, as in :class:`pydrake.systems.sensors.CameraInfo`
(``u = f·x/z + c_x``).
"""

# No `from __future__ import annotations`: yaml_load_typed reads these dataclasses' types.

import dataclasses
import math
import typing

import numpy as np
from pydrake.geometry import (ClippingRange, ColorRenderCamera, DepthRange, DepthRenderCamera,
                              FrameId, MakeRenderEngineVtk, RenderCameraCore,
                              RenderEngineVtkParams, SceneGraph)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from ..validation import ScenarioError, check_number, check_numbers

__all__ = ["CameraParams", "PinholeCamera", "StereoRigParams", "add_rgb_camera",
           "ensure_vtk_renderer", "look_at_rotation", "rgbd_sensor", "RENDERER_NAME",
           "RENDER_PIXEL_OFFSET"]

#: The renderer every camera of this package uses (RenderEngineVtk renders headless).
RENDERER_NAME = "vtk"
#: RenderEngineVtk's images have their principal point half a pixel up and left of
#: CameraInfo's (c_x, c_y) = (w/2 − 0.5, h/2 − 0.5): a square centred on the optical axis
#: renders centred on (w/2 − 1, h/2 − 1) in pixel-centre coordinates (measured; see
#: tests/perception/test_camera.py). Perception's camera model uses the rendered principal
#: point, as a calibration of the rendered camera would.
RENDER_PIXEL_OFFSET = 0.5


def look_at_rotation(position, target, up=(0.0, 0.0, 1.0)) -> RotationMatrix:
    """R_WC of a camera at ``position`` whose optical axis (z) points at ``target``, with the
    image's x axis horizontal (perpendicular to ``up``) and its y axis pointing down."""
    z = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    if not np.linalg.norm(z) > 1e-9:
        raise ValueError(f"look_at_rotation: target {list(target)} is the camera position")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    if not np.linalg.norm(x) > 1e-9:
        raise ValueError("look_at_rotation: the optical axis is parallel to 'up'")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RotationMatrix(np.column_stack([x, y, z]))


@dataclasses.dataclass(frozen=True)
class PinholeCamera:
    """A calibrated camera: intrinsics and its pose ``X_PC`` in a parent frame P (the world,
    or a body the camera is mounted on)."""
    width: int
    height: int
    fov_y: float
    """Vertical field of view, rad (square pixels: f_x = f_y)."""
    X_PC: RigidTransform = dataclasses.field(default_factory=RigidTransform)

    @property
    def info(self) -> CameraInfo:
        return CameraInfo(self.width, self.height, self.fov_y)

    @property
    def f(self) -> float:
        return self.info.focal_x()

    @property
    def cx(self) -> float:
        """Principal point of the rendered images, px (see :data:`RENDER_PIXEL_OFFSET`)."""
        return self.info.center_x() - RENDER_PIXEL_OFFSET

    @property
    def cy(self) -> float:
        return self.info.center_y() - RENDER_PIXEL_OFFSET

    @property
    def K(self) -> np.ndarray:
        """The intrinsic matrix of the rendered images (what a calibration would find)."""
        return np.array([[self.f, 0.0, self.cx], [0.0, self.f, self.cy], [0.0, 0.0, 1.0]])

    def project(self, p_P) -> np.ndarray:
        """Pixel coordinates (u, v) of points in P (shape (3,) or (n, 3)); NaN behind."""
        single = np.ndim(p_P) == 1
        p_P = np.atleast_2d(np.asarray(p_P, dtype=float))
        p_C = (self.X_PC.inverse().multiply(p_P.T)).T
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.column_stack([self.f * p_C[:, 0] / p_C[:, 2] + self.cx,
                                  self.f * p_C[:, 1] / p_C[:, 2] + self.cy])
        uv[p_C[:, 2] <= 0] = np.nan
        return uv[0] if single else uv

    def normalized(self, uv) -> np.ndarray:
        """Normalised image coordinates x = (u − c_x)/f, y = (v − c_y)/f."""
        uv = np.asarray(uv, dtype=float)
        return np.stack([(uv[..., 0] - self.cx) / self.f, (uv[..., 1] - self.cy) / self.f],
                        axis=-1)


@dataclasses.dataclass(frozen=True)
class CameraParams:
    """One rendered camera, aimed by a point on its optical axis; the station's
    ``drivers.cameras.<name>`` entries are these.

    The camera frame C is Drake's (z along the optical axis, x to the image's right, y down);
    R_PC makes z point from ``position`` at ``look_at`` with x horizontal. A rectified stereo
    pair is two cameras with the same ``position`` and ``look_at`` and ``x_offset`` of
    ∓baseline/2: their optical axes are parallel, their centres ``baseline`` apart along x_C.
    """
    parent: str = "world"
    """The frame the camera is mounted on: ``world`` or a plant frame, ``<model
    instance>::<frame>`` (e.g. ``mobile_base::chassis``: the camera moves with that body)."""
    position: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    """Where the camera is aimed from, in the parent frame, m (the optical centre unless
    ``x_offset`` moves it)."""
    look_at: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 1.0])
    """A point on the optical axis, parent frame, m."""
    x_offset: float = 0.0
    """After aiming, the optical centre moves this far along the image's x axis, m."""
    width: int = 320
    height: int = 240
    fov_y_deg: float = 30.0
    """Vertical field of view, degrees (square pixels)."""
    period: float = 0.0
    """0: the image is rendered when a consumer reads it (each samples it at its own rate,
    e.g. the face tracker's frame period); > 0: an ``RgbdSensorDiscrete`` renders every
    ``period`` s and holds the image (consumers then see it up to one period late)."""
    depth: bool = False
    """Also export ``<name>.depth_image`` (metres, ``ImageDepth32F``)."""
    label: bool = False
    """Also export ``<name>.label_image``."""
    near: float = 0.05
    """Clipping range, m."""
    far: float = 10.0

    def check(self, where: str, key: str) -> None:
        if not self.parent:
            raise ScenarioError(f"{where}: {key}.parent: expected 'world' or a frame "
                                f"'<model instance>::<frame>'")
        for name in ("position", "look_at"):
            value = getattr(self, name)
            check_numbers(where, f"{key}.{name}", value, 3)
        axis = np.subtract(self.look_at, self.position)
        if not np.linalg.norm(axis) > 1e-6:
            raise ScenarioError(f"{where}: {key}.look_at: expected a point away from the "
                                f"camera's position")
        if np.linalg.norm(np.cross(axis / np.linalg.norm(axis), [0.0, 0.0, 1.0])) < 1e-6:
            raise ScenarioError(f"{where}: {key}.look_at: the optical axis must not be "
                                f"vertical (the image's x axis is kept horizontal)")
        check_number(where, f"{key}.x_offset", self.x_offset, low=-2.0, high=2.0)
        for name in ("width", "height"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=16, high=4096)
        check_number(where, f"{key}.fov_y_deg", self.fov_y_deg, low=1.0, high=170.0)
        check_number(where, f"{key}.period", self.period, low=0.0, high=10.0)
        check_number(where, f"{key}.near", self.near, low=0.0, low_open=True)
        check_number(where, f"{key}.far", self.far, low=self.near, low_open=True)

    def camera(self) -> PinholeCamera:
        """The camera model: intrinsics of the rendered images and its pose X_PC in the
        parent frame P."""
        R = look_at_rotation(self.position, self.look_at)
        p = np.asarray(self.position, dtype=float) + self.x_offset * R.col(0)
        return PinholeCamera(int(self.width), int(self.height), math.radians(self.fov_y_deg),
                             RigidTransform(R, p))


@dataclasses.dataclass(frozen=True)
class StereoRigParams:
    """A rectified stereo pair: two identical cameras side by side, optical axes parallel.

    The left camera sits at ``centre − baseline/2 · x_C``, the right one at
    ``centre + baseline/2 · x_C`` (x_C: the image's right direction), so a point's disparity
    u_left − u_right is positive and its depth is z = f·b/d.
    """
    center: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    look_at: typing.List[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 1.0])
    baseline: float = 0.2
    """Distance between the optical centres, m."""
    width: int = 320
    height: int = 240
    fov_y_deg: float = 30.0

    def _camera(self, x_offset: float = 0.0) -> CameraParams:
        return CameraParams(position=self.center, look_at=self.look_at, x_offset=x_offset,
                            width=self.width, height=self.height, fov_y_deg=self.fov_y_deg)

    def check(self, where: str, key: str) -> None:
        self._camera().check(where, key)
        check_number(where, f"{key}.baseline", self.baseline, low=0.0, low_open=True, high=2.0)

    def cameras(self) -> tuple[PinholeCamera, PinholeCamera]:
        """(left, right) cameras in the world frame."""
        return tuple(self._camera(side * self.baseline / 2).camera() for side in (-1.0, 1.0))


def ensure_vtk_renderer(scene_graph: SceneGraph, name: str = RENDERER_NAME) -> None:
    """Adds a RenderEngineVtk named ``name`` to the scene graph unless it has one.

    Geometries registered before (the station's models) are added to it too.
    """
    if not scene_graph.HasRenderer(name):
        scene_graph.AddRenderer(name, MakeRenderEngineVtk(RenderEngineVtkParams()))


def rgbd_sensor(camera: PinholeCamera, parent: FrameId, X_BP: RigidTransform | None = None,
                near: float = 0.05, far: float = 10.0) -> RgbdSensor:
    """An ``RgbdSensor`` rendering ``camera`` with :data:`RENDERER_NAME`, mounted on geometry
    frame ``parent`` (a body's frame B) at ``X_BP · camera.X_PC`` (X_BP: the camera's parent
    frame P in B; identity by default). Connect its query input yourself."""
    core = RenderCameraCore(RENDERER_NAME, camera.info, ClippingRange(near, far),
                            RigidTransform())
    X_BC = camera.X_PC if X_BP is None else X_BP.multiply(camera.X_PC)
    return RgbdSensor(parent, X_BC, ColorRenderCamera(core, False),
                      DepthRenderCamera(core, DepthRange(near * 1.01, far * 0.99)))


def add_rgb_camera(builder: DiagramBuilder, scene_graph: SceneGraph, camera: PinholeCamera,
                   name: str, parent: FrameId | None = None, near: float = 0.05,
                   far: float = 10.0) -> RgbdSensor:
    """Adds an ``RgbdSensor`` named ``name`` rendering ``camera`` (mounted at ``X_PC`` on
    geometry frame ``parent``, the world by default); its query input is connected.
    Only the colour image is meant to be used (the depth image is not evaluated).
    (The station's cameras are drivers: :mod:`assistive_drake.drivers.cameras`.)"""
    ensure_vtk_renderer(scene_graph)
    sensor = builder.AddNamedSystem(name, rgbd_sensor(
        camera, parent if parent is not None else scene_graph.world_frame_id(), near=near,
        far=far))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor
