"""Perception: the stereo face tracker (ISAC), face detection, object pose by virtual visual
servoing, the visual servo laws of a mobile manipulator (Mobi) and the simulated pose
estimator whose keypoints the gesture trigger (:mod:`assistive_drake.hmi`) reads."""

from .arm_visual_servo import ArmServoParams, ArmVisualServo, ArmVisualServo_
from .base_visual_servo import BaseServoParams, BaseVisualServo, BaseVisualServo_
from .camera import CameraParams, PinholeCamera, StereoRigParams, add_rgb_camera
from .frame_position import FramePosition
from .haar_face_detector import HaarFaceDetector, HaarParams, detect_faces
from .simulated_pose_estimator import KEYPOINTS, PoseEstimatorParams, SimulatedPoseEstimator
from .stereo_face_tracker import (FaceTrackerConfig, StereoFaceTracker,
                                  StereoFaceTrackerParams)
from .virtual_visual_servo_pose import VirtualVisualServoPose, VvsParams

__all__ = [
    "ArmServoParams", "ArmVisualServo", "ArmVisualServo_", "BaseServoParams",
    "BaseVisualServo", "BaseVisualServo_", "CameraParams", "FaceTrackerConfig",
    "FramePosition", "HaarFaceDetector", "HaarParams", "KEYPOINTS", "PinholeCamera",
    "PoseEstimatorParams", "SimulatedPoseEstimator", "StereoFaceTracker",
    "StereoFaceTrackerParams", "StereoRigParams", "VirtualVisualServoPose", "VvsParams",
    "add_rgb_camera", "detect_faces",
]
