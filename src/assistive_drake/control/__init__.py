"""Arm control: the soft-robotics control kernel (DLR paper §3.1) and simple holds."""

from .arm_control_kernel import ArmControlKernel, ArmControlKernel_, ArmControlKernelParams
from .cartesian_impedance_controller import (CartesianImpedanceController,
                                             CartesianImpedanceController_,
                                             CartesianImpedanceParams)
from .collision_detector import CollisionDetector, CollisionDetector_, CollisionDetectorParams
from .event_level_governor import (EventLevelGovernor, EventLevelGovernor_,
                                   EventLevelParams)
from .desired_pose_integrator import (DesiredPoseIntegrator, DesiredPoseIntegrator_,
                                      DesiredPoseIntegratorParams)
from .face_offset_servo import FaceOffsetServo, FaceOffsetServo_, FaceOffsetServoParams
from .joint_hold_controller import JointHoldController, JointHoldController_
from .momentum_observer import MomentumObserver, MomentumObserver_, MomentumObserverParams
from .tcp_kinematics import TcpKinematics, TcpKinematics_
from .velocity_profile_source import VelocityProfileSource
from .virtual_environment import VirtualEnvironment, VirtualEnvironment_, VirtualEnvironmentParams

__all__ = [
    "ArmControlKernel", "ArmControlKernel_", "ArmControlKernelParams",
    "CartesianImpedanceController", "CartesianImpedanceController_", "CartesianImpedanceParams",
    "CollisionDetector", "CollisionDetector_", "CollisionDetectorParams",
    "DesiredPoseIntegrator", "DesiredPoseIntegrator_", "DesiredPoseIntegratorParams",
    "EventLevelGovernor", "EventLevelGovernor_", "EventLevelParams",
    "FaceOffsetServo", "FaceOffsetServo_", "FaceOffsetServoParams",
    "JointHoldController", "JointHoldController_",
    "MomentumObserver", "MomentumObserver_", "MomentumObserverParams",
    "TcpKinematics", "TcpKinematics_", "VelocityProfileSource",
    "VirtualEnvironment", "VirtualEnvironment_", "VirtualEnvironmentParams",
]
