"""Mobile-base driver: the differential drive (Mobi paper eq. 11) of a planar base.

``drivers: {base: {model_instance: mobile_base, diff_drive: {...}}}``::

    base.command (v, ω) ─▶ DiffDriveBase ─desired_state─▶ plant (the base's PD slides)
                              │ pose [x, y, θ], velocity [v, ω]   (odometry)
    plant body poses ─▶ FramePosition (the base body) ─▶ X_WB

The base model is ``mobile_base_planar.sdf``: its chassis rides on PD-actuated slides
(x, y, θ) and its wheels on PD-actuated joints, whose desired state the drive integrates.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from ..base import DiffDriveBase, DiffDriveParams
from ..perception.frame_position import FramePosition
from ..validation import ScenarioError
from .common import DriverPorts, one_kind

__all__ = ["BaseDriver", "DiffDriveParams", "add_base_driver"]

#: The base's joints the drive's desired state is for, in its order.
_JOINTS = ("base_x", "base_y", "base_theta", "left_wheel", "right_wheel")


@dataclasses.dataclass(frozen=True)
class BaseDriver:
    """``drivers.base``: which model instance is the base, and its driver (one kind)."""
    model_instance: str = "mobile_base"
    body: str = "chassis"
    """The base's body whose world pose is ``base.X_WB`` (what a camera on it is mounted on)."""
    diff_drive: typing.Optional[DiffDriveParams] = None

    def check(self, where: str, key: str) -> None:
        kind = one_kind(self, ("diff_drive",), where, key)
        getattr(self, kind).check(where, f"{key}.{kind}")


def add_base_driver(builder: DiagramBuilder, station, config: BaseDriver) -> DriverPorts:
    """Adds the base's drive inside the station (``diff_drive_base``, ``base_pose_truth``).
    Exports: input ``command`` ([v, ω], m/s and rad/s); outputs ``pose`` (odometry
    [x, y, θ]), ``velocity`` ([v, ω]), ``X_WB`` (the base body's pose from the plant,
    [qw, qx, qy, qz, x, y, z]) and ``state`` (the base instance's [q; v])."""
    plant, where = station.plant, station.scenario.source
    base = station.roles["base"]
    joints = sorted((plant.get_joint(j) for j in plant.GetJointIndices(base)
                     if plant.get_joint(j).num_positions() > 0),
                    key=lambda joint: joint.position_start())
    names = tuple(joint.name() for joint in joints)
    if names != _JOINTS or any(joint.num_positions() != 1 for joint in joints):
        raise ScenarioError(f"{where}: drivers.base.model_instance: the base must have the "
                            f"joints {', '.join(_JOINTS)} (mobile_base_planar.sdf), got "
                            f"{', '.join(names) or 'none'}")
    desired = plant.get_desired_state_input_port(base)
    if desired.size() != 2 * len(_JOINTS):
        raise ScenarioError(f"{where}: drivers.base: the base's joints must all be "
                            f"PD-controlled actuators (drake:controller_gains)")
    if not plant.HasBodyNamed(config.body, base):
        raise ScenarioError(f"{where}: drivers.base.body: no body {config.body!r} in "
                            f"{plant.GetModelInstanceName(base)!r}")
    params = config.diff_drive
    q0 = plant.GetPositions(plant.CreateDefaultContext(), base)[:3]
    if not np.allclose(q0, params.initial_pose, atol=1e-9):
        raise ScenarioError(f"{where}: drivers.base.diff_drive.initial_pose: "
                            f"{list(params.initial_pose)} is not where the base starts in the "
                            f"directives ({q0.round(6).tolist()})")
    drive = builder.AddNamedSystem("diff_drive_base", DiffDriveBase(params))
    builder.Connect(drive.get_output_port_desired_state(), desired)
    truth = builder.AddNamedSystem("base_pose_truth", FramePosition(
        plant, plant.GetBodyByName(config.body, base).body_frame()))
    builder.Connect(plant.get_body_poses_output_port(), truth.get_input_port_body_poses())
    return DriverPorts(
        inputs={"command": drive.get_input_port_v_command()},
        outputs={"pose": drive.get_output_port_base_pose(),
                 "velocity": drive.get_output_port_velocity(),
                 "X_WB": truth.get_output_port_X_WF(),
                 "state": plant.get_state_output_port(base)},
        systems={"diff_drive_base": drive, "base_pose_truth": truth})

