"""The face-tracker part: :func:`add_face_tracker` on the station's stereo cameras."""

from __future__ import annotations

import dataclasses
from typing import Any

from pydrake.systems.framework import DiagramBuilder, OutputPort

from ..perception import StereoFaceTracker
from ..station import Station
from ..validation import ScenarioError

__all__ = ["FaceTrackerPart", "add_face_tracker"]


@dataclasses.dataclass
class FaceTrackerPart:
    """The stereo face tracker (ISAC, DESIGN §5.5) on two of the station's cameras."""
    tracker: Any
    """The :class:`~assistive_drake.perception.StereoFaceTracker` (named ``face_tracker``)."""
    cameras: tuple
    """(left, right) :class:`~assistive_drake.perception.PinholeCamera` models, world frame."""
    camera_names: tuple[str, str]
    """The station's cameras the images come from (``<name>.rgb_image``)."""
    p_WMouth: OutputPort
    p_WForehead: OutputPort
    v_WHead: OutputPort
    sudden_motion: OutputPort
    """1.0 while the head moves toward the arm faster than ``sudden_speed`` (and the hold)."""
    valid: OutputPort
    pixels: OutputPort
    period: float
    """The tracker's frame period, s."""


def add_face_tracker(builder: DiagramBuilder, station: Station, config) -> FaceTrackerPart:
    """Adds the stereo face tracker (``face_tracker``) that ``config``
    (:class:`~assistive_drake.perception.FaceTrackerConfig`) describes, fed by the images of
    the station's cameras ``config.cameras`` (its ``drivers.cameras``, fixed in the world);
    the offsets from the tracked point to the forehead and mouth come from the user's frames
    in the default context."""
    scenario, plant = station.scenario, station.plant
    where = scenario.source or scenario.name
    config.check(where, "perception")
    cameras = []
    for name in config.cameras:
        camera = scenario.drivers.cameras.get(name)
        if camera is None:
            raise ScenarioError(f"{where}: perception.cameras: no camera {name!r} in "
                                f"drivers.cameras (it has: "
                                f"{', '.join(scenario.drivers.cameras) or 'none'})")
        if camera.parent != "world":
            raise ScenarioError(f"{where}: drivers.cameras.{name}.parent: the face tracker's "
                                f"cameras must be fixed in the world, got {camera.parent!r}")
        cameras.append(camera.camera())
    if not plant.HasModelInstanceNamed(config.user_model):
        raise ScenarioError(f"{where}: perception.user_model: no model instance named "
                            f"{config.user_model!r} in the directives")
    user = plant.GetModelInstanceByName(config.user_model)
    context = plant.CreateDefaultContext()
    try:
        frames = [plant.GetFrameByName(f, user).CalcPoseInWorld(context).translation()
                  for f in ("forehead", "mouth")]
    except RuntimeError:
        raise ScenarioError(f"{where}: perception.user_model: {config.user_model!r} has no "
                            f"'forehead' and 'mouth' frames (seated_user_articulated.sdf)") \
            from None
    try:
        tracker = StereoFaceTracker(*cameras, config.tracker, initial_forehead=frames[0],
                                    initial_mouth=frames[1])
    except ValueError as e:
        raise ScenarioError(f"{where}: drivers.cameras: {e}") from None
    tracker = builder.AddNamedSystem("face_tracker", tracker)
    left, right = config.cameras
    builder.Connect(station.output(f"{left}.rgb_image"), tracker.get_input_port_left_image())
    builder.Connect(station.output(f"{right}.rgb_image"), tracker.get_input_port_right_image())
    return FaceTrackerPart(
        tracker=tracker, cameras=tuple(cameras), camera_names=(left, right),
        p_WMouth=tracker.get_output_port_p_WMouth(),
        p_WForehead=tracker.get_output_port_p_WForehead(),
        v_WHead=tracker.get_output_port_v_WHead(),
        sudden_motion=tracker.get_output_port_sudden_motion(),
        valid=tracker.get_output_port_valid(), pixels=tracker.get_output_port_pixels(),
        period=config.tracker.period)
