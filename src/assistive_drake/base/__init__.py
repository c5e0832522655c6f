"""Mobile bases: the differential drive of the Mobi mobile manipulator (paper eq. 11)."""

from .diff_drive_base import DiffDriveBase, DiffDriveBase_, DiffDriveParams

__all__ = ["DiffDriveBase", "DiffDriveBase_", "DiffDriveParams"]
