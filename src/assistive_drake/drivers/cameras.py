"""Camera drivers: rendered colour (and optionally depth, label) cameras inside the station.

``drivers: {cameras: {<name>: {parent: world, position: [...], look_at: [...], ...}}}``: one
``RgbdSensor`` per name (named ``<name>``) rendering with ``RenderEngineVtk`` (headless), its
images exported as ``<name>.rgb_image`` (``ImageRgba8U``), ``<name>.depth_image``
(``ImageDepth32F``, with ``depth: true``) and ``<name>.label_image`` (with ``label: true``).
The camera model a consumer needs (intrinsics of the rendered images, pose in the parent
frame) is :meth:`~assistive_drake.perception.camera.CameraParams.camera`.
"""

from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import RgbdSensorDiscrete

from ..perception.camera import CameraParams, ensure_vtk_renderer, rgbd_sensor
from ..safety import CameraBlackout
from ..validation import ScenarioError
from .common import DriverPorts

__all__ = ["CameraDriver", "add_camera_driver", "check_cameras"]

_ROLES = ("arm", "hand", "gripper", "base")


#: ``drivers.cameras.<name>``: the camera's own parameters (one camera config for the
#: station and for perception); named like every driver's config (ArmDriver, BaseDriver, ...).
CameraDriver = CameraParams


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
        blackout = builder.AddNamedSystem(f"{name}_blackout", CameraBlackout(blackouts))
        builder.Connect(outputs["rgb_image"], blackout.get_input_port_image())
        outputs["rgb_image"] = blackout.get_output_port_image()
    if config.depth:
        outputs["depth_image"] = sensor.depth_image_32F_output_port()
    if config.label:
        outputs["label_image"] = sensor.label_image_output_port()
    return DriverPorts(outputs=outputs, systems={"sensor": sensor})
