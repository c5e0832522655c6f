"""Perception: the stereo face tracker (ISAC), face detection, object pose by virtual visual
servoing, the visual servo laws of a mobile manipulator (Mobi) and the gesture trigger."""

from .camera import CameraParams, PinholeCamera, StereoRigParams, add_rgb_camera
from .face_offset_servo import FaceOffsetServo, FaceOffsetServo_, FaceOffsetServoParams
from .frame_position import FramePosition
from .haar_face_detector import HaarFaceDetector, HaarParams, detect_faces
from .stereo_face_tracker import StereoFaceTracker, StereoFaceTrackerParams
from .virtual_visual_servo_pose import VirtualVisualServoPose, VvsParams

__all__ = [
    "CameraParams", "FaceOffsetServo", "FaceOffsetServo_", "FaceOffsetServoParams",
    "FramePosition", "HaarFaceDetector", "HaarParams", "PinholeCamera", "StereoFaceTracker",
    "StereoFaceTrackerParams", "StereoRigParams", "VirtualVisualServoPose", "VvsParams",
    "add_rgb_camera", "detect_faces",
]
