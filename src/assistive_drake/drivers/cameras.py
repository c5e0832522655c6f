"""Camera drivers: rendered colour (and optionally depth, label) cameras inside the station.

``drivers: {cameras: {<name>: {parent: world, position: [...], look_at: [...], ...}}}``: one
``RgbdSensor`` per name (named ``<name>``) rendering with ``RenderEngineVtk`` (headless), its
images exported as ``<name>.rgb_image`` (``ImageRgba8U``), ``<name>.depth_image``
(``ImageDepth32F``, with ``depth: true``) and ``<name>.label_image`` (with ``label: true``).
The camera model a consumer needs (intrinsics of the rendered images, pose in the parent
frame) is :meth:`CameraDriver.camera`.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import math
import typing

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import RgbdSensorDiscrete

from ..perception.camera import (PinholeCamera, ensure_vtk_renderer, look_at_rotation,
                                 rgbd_sensor)
from ..validation import ScenarioError, check_number
from .common import DriverPorts

__all__ = ["CameraDriver", "add_camera_driver", "check_cameras"]

_ROLES = ("arm", "hand", "gripper", "base")


@dataclasses.dataclass(frozen=True)
class CameraDriver:
    """``drivers.cameras.<name>``: one rendered camera, aimed by a point on its optical axis.

    The camera frame C is Drake's (z along the optical axis, x to the image's right, y down);
    R_PC makes z point from ``position`` at ``look_at`` with x horizontal. A rectified stereo
    pair is two cameras with the same ``position`` and ``look_at`` and ``x_offset`` of
    ∓baseline/2: their optical axes are parallel, their centres ``baseline`` apart along x_C.
    """
    parent: str = "world"
    """The frame the camera is mounted on: ``world`` or a plant frame, ``<model
    instance>::<frame>`` (e.g. ``mobile_base::chassis``: the camera moves with that body)."""
    position: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    """Where the camera is aimed from, in the parent frame, m."""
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
            if len(value) != 3:
                raise ScenarioError(f"{where}: {key}.{name}: expected 3 numbers, "
                                    f"got {len(value)}")
            for i, x in enumerate(value):
                check_number(where, f"{key}.{name}[{i}]", x)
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


def check_cameras(cameras: dict, where: str, key: str = "drivers.cameras") -> None:
    """Each camera's values, and names that can prefix the station's ports."""
    for name, config in cameras.items():
        if not name.isidentifier() or name in _ROLES:
            raise ScenarioError(f"{where}: {key}.{name}: a camera's name must be an "
                                f"identifier other than {', '.join(_ROLES)}")
        config.check(where, f"{key}.{name}")


def _parent_frame(station, config: CameraDriver, key: str):
    """(geometry frame id of the parent's body, X_BP)."""
    plant, where = station.plant, station.scenario.source
    if config.parent == "world":
        return station.scene_graph.world_frame_id(), RigidTransform()
    instance_name, sep, frame_name = config.parent.rpartition("::")
    try:
        if sep:
            frame = plant.GetFrameByName(frame_name,
                                         plant.GetModelInstanceByName(instance_name))
        else:
            frame = plant.GetFrameByName(frame_name)
    except RuntimeError:
        raise ScenarioError(f"{where}: {key}.parent: no frame {config.parent!r} in the "
                            f"directives (use 'world' or '<model instance>::<frame>')") \
            from None
    return (plant.GetBodyFrameIdOrThrow(frame.body().index()),
            frame.GetFixedPoseInBodyFrame())


def add_camera_driver(builder: DiagramBuilder, station, name: str,
                      config: CameraDriver) -> DriverPorts:
    """Adds camera ``name`` inside the station; exports ``rgb_image`` (and ``depth_image``,
    ``label_image`` when asked for). Its system is named ``name``."""
    key = f"drivers.cameras.{name}"
    parent, X_BP = _parent_frame(station, config, key)
    ensure_vtk_renderer(station.scene_graph)
    sensor = rgbd_sensor(config.camera(), parent, X_BP, near=config.near, far=config.far)
    if config.period > 0:
        sensor = RgbdSensorDiscrete(sensor, period=config.period,
                                    render_label_image=config.label)
    sensor = builder.AddNamedSystem(name, sensor)
    builder.Connect(station.scene_graph.get_query_output_port(),
                    sensor.query_object_input_port())
    outputs = {"rgb_image": sensor.color_image_output_port()}
    blackouts = [f for f in station.scenario.faults if f.kind == "camera_blackout"
                 and f.camera in ("", name)]
    if blackouts:
        from ..safety import CameraBlackout
        blackout = builder.AddNamedSystem(f"{name}_blackout", CameraBlackout(blackouts))
        builder.Connect(outputs["rgb_image"], blackout.get_input_port_image())
        outputs["rgb_image"] = blackout.get_output_port_image()
    if config.depth:
        outputs["depth_image"] = sensor.depth_image_32F_output_port()
    if config.label:
        outputs["label_image"] = sensor.label_image_output_port()
    return DriverPorts(outputs=outputs, systems={"sensor": sensor})
