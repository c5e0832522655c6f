"""Perception: the stereo face tracker (ISAC), face detection, object pose by virtual visual
servoing, the visual servo laws of a mobile manipulator (Mobi) and the gesture trigger."""

from .arm_visual_servo import ArmServoParams, ArmVisualServo, ArmVisualServo_
from .base_visual_servo import BaseServoParams, BaseVisualServo, BaseVisualServo_
from .camera import CameraParams, PinholeCamera, StereoRigParams, add_rgb_camera
from .diff_drive_base import DiffDriveBase, DiffDriveBase_, DiffDriveParams
from .face_offset_servo import FaceOffsetServo, FaceOffsetServo_, FaceOffsetServoParams
from .fetch_sequencer import FetchMode, FetchParams, FetchSequencer
from .frame_position import FramePosition
from .gesture_trigger import GESTURES, GestureParams, GestureTrigger
from .haar_face_detector import HaarFaceDetector, HaarParams, detect_faces
from .simulated_pose_estimator import PoseEstimatorParams, SimulatedPoseEstimator
from .stereo_face_tracker import StereoFaceTracker, StereoFaceTrackerParams
from .virtual_visual_servo_pose import VirtualVisualServoPose, VvsParams

__all__ = [
    "ArmServoParams", "ArmVisualServo", "ArmVisualServo_", "BaseServoParams",
    "BaseVisualServo", "BaseVisualServo_", "CameraParams", "DiffDriveBase", "DiffDriveBase_",
    "DiffDriveParams", "FaceOffsetServo", "FaceOffsetServo_", "FaceOffsetServoParams",
    "FetchMode", "FetchParams", "FetchSequencer", "FramePosition", "GESTURES", "GestureParams",
    "GestureTrigger", "HaarFaceDetector", "HaarParams", "PinholeCamera", "PoseEstimatorParams",
    "SimulatedPoseEstimator", "StereoFaceTracker", "StereoFaceTrackerParams", "StereoRigParams",
    "VirtualVisualServoPose", "VvsParams", "add_rgb_camera", "detect_faces",
]
