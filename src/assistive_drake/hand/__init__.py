"""The hand: finger control, the hand driver and grasp checks."""

from .finger_joint_drive import FingerJointDrive, FingerJointDrive_, FingerJointDriveParams
from .finger_pd_cascade import FingerPdCascade, FingerPdCascade_, FingerPdCascadeParams
from .finger_torque_sensor import (FingerTorqueSensor, FingerTorqueSensor_,
                                   FingerTorqueSensorParams)
from .friction_cone_grasp_check import (FrictionConeGraspCheck, FrictionConeGraspCheckParams,
                                        GraspState)
from .hand_driver import HandDriver, HandDriverParams, HandMode
from .hand_kinematics import FINGERS, FingerPosture, HandKinematics

__all__ = [
    "FINGERS", "FingerJointDrive", "FingerJointDriveParams", "FingerJointDrive_",
    "FingerPdCascade", "FingerPdCascadeParams", "FingerPdCascade_", "FingerPosture",
    "FingerTorqueSensor", "FingerTorqueSensorParams", "FingerTorqueSensor_",
    "FrictionConeGraspCheck", "FrictionConeGraspCheckParams", "GraspState", "HandDriver",
    "HandDriverParams", "HandKinematics", "HandMode",
]
