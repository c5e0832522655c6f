"""The station's drivers: what drives each model instance, chosen by the scenario's ``drivers:``.

One dataclass per role (``arm``, ``hand``, ...) with one optional field per driver kind
(``arm: {kernel: ...}`` or ``arm: {hold: ...}``); :func:`apply_drivers` adds every configured
driver inside the station's builder and returns the ports the station exports, named
``<role>.<port>`` (``arm.V_WT_commanded``, ``hand.grasp_state``, ...).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

from .arm import ArmDriver, ControlKernelParams, JointHoldParams, add_arm_driver
from .base import BaseDriver, add_base_driver
from .cameras import CameraDriver, add_camera_driver, check_cameras
from .common import DriverPorts
from .gripper import GripperDriver, add_gripper_driver
from .hand import HandDriver, HandHoldParams, add_hand_driver

__all__ = ["ArmDriver", "BaseDriver", "CameraDriver", "ControlKernelParams", "DriverPorts",
           "Drivers", "GripperDriver", "HandDriver", "HandHoldParams", "JointHoldParams",
           "apply_drivers"]


@dataclasses.dataclass(frozen=True)
class Drivers:
    """``drivers:`` of a scenario file: one entry per driven model instance (role)."""
    arm: typing.Optional[ArmDriver] = None
    hand: typing.Optional[HandDriver] = None
    gripper: typing.Optional[GripperDriver] = None
    base: typing.Optional[BaseDriver] = None
    cameras: typing.Dict[str, CameraDriver] = dataclasses.field(default_factory=dict)
    """Rendered cameras by name (their ports: ``<name>.rgb_image``, ...)."""

    def check(self, where: str) -> None:
        for f in dataclasses.fields(self):
            config = getattr(self, f.name)
            if f.name == "cameras":
                check_cameras(config, where)
            elif config is not None:
                config.check(where, f"drivers.{f.name}")

    def model_instance(self, role: str) -> str:
        """The model instance name a role drives ("" when the role has no driver)."""
        config = getattr(self, role, None)
        return config.model_instance if config is not None else ""


#: role → the function that adds its driver. Order matters: the arm before the hand (the
#: hand's hold needs the arm's instance for its gravity model).
_ADDERS = {"arm": add_arm_driver, "hand": add_hand_driver, "gripper": add_gripper_driver,
           "base": add_base_driver}


def apply_drivers(builder, station) -> dict[str, DriverPorts]:
    """Adds the driver of every configured role; returns their ports by role."""
    drivers = station.scenario.drivers
    ports = {}
    for role, add in _ADDERS.items():
        config = getattr(drivers, role)
        if config is not None:
            ports[role] = add(builder, station, config)
    for name, config in drivers.cameras.items():  # after the roles: a camera may ride one
        ports[name] = add_camera_driver(builder, station, name, config)
    return ports
