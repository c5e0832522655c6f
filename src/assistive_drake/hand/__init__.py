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

# The parallel gripper's slip-adaptive grasp (UCF-MANUS; scenarios/slip.py).
from .finger_force_sensor import FingerForceSensor, FingerForceSensorParams
from .gripper_drive import GripperDrive, GripperDrive_, GripperDriveParams
from .gripper_force_controller import (GripperForceController, GripperForceController_,
                                       GripperForceParams)
from .slip_adaptive_grasp_controller import (SlipAdaptiveGraspController,
                                             SlipAdaptiveGraspController_,
                                             SlipAdaptiveGraspParams)
from .slip_ideal_object import SlipIdealObject, SlipIdealObject_, SlipIdealObjectParams
from .slip_sensor import SlipSensor, SlipSensorParams

__all__ += [
    "FingerForceSensor", "FingerForceSensorParams", "GripperDrive", "GripperDriveParams",
    "GripperDrive_", "GripperForceController", "GripperForceController_", "GripperForceParams",
    "SlipAdaptiveGraspController", "SlipAdaptiveGraspController_", "SlipAdaptiveGraspParams",
    "SlipIdealObject", "SlipIdealObjectParams", "SlipIdealObject_", "SlipSensor",
    "SlipSensorParams",
]

# The five-finger hand's planned grasp (hand_driver.py) and its object scene.
from .hand_driver import GraspPlan
from .hand_kinematics import ObjectScene

__all__ += ["GraspPlan", "ObjectScene"]

# The hand's linear loop's noise source, the payload from the grasp verdict, and the grasp's
# ground truth (hand/grasp_truth.py: a pure function of the plant's contacts).
from .finger_torque_noise import FingerTorqueNoise
from .grasp_payload import GraspPayload, GraspPayloadParams
from .grasp_truth import GraspTruth, grasp_truth

__all__ += ["FingerTorqueNoise", "GraspPayload", "GraspPayloadParams", "GraspTruth",
            "grasp_truth"]
