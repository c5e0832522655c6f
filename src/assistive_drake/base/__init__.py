"""Mobile bases: the differential drive of the Mobi mobile manipulator (paper eq. 11) and the
torque its motion asks of the arm riding on it."""

from .base_motion_torque import BASE_STATE_SIZE, BaseMotionTorque, BaseMotionTorque_
from .diff_drive_base import DiffDriveBase, DiffDriveBase_, DiffDriveParams

__all__ = ["BASE_STATE_SIZE", "BaseMotionTorque", "BaseMotionTorque_", "DiffDriveBase",
           "DiffDriveBase_", "DiffDriveParams"]
