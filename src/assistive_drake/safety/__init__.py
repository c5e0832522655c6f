"""Safety and health: the joint health monitor (fuzzy fault identification) and fault
injection (Vanderbilt report §4, DESIGN §5.6)."""

from .actuator_faults import ActuatorFaults
from .camera_blackout import CameraBlackout
from .encoder_faults import EncoderFaults
from .fault_config import FAULT_KINDS, SYSTEM_OF_KIND, FaultConfig, check_applied, check_faults
from .hmi_link_faults import HmiLinkFaults
from .torque_sensor_faults import TorqueSensorFaults
from .fuzzy_fault_identifier import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE, FaultRule,
                                     FuzzyFaultParams, fault_code, identify, strengths,
                                     verdict)
from .joint_brakes import SAFE_STATES, JointBrakes, lock_joints
from .joint_health_monitor import JointHealthMonitor, JointHealthParams
from .safe_state_torque import SafeStateTorque

__all__ = ["ACTUATOR_FAILURE", "ActuatorFaults", "CameraBlackout", "EncoderFaults", "FAULT_KINDS",
           "FaultConfig", "HmiLinkFaults", "SYSTEM_OF_KIND", "TorqueSensorFaults", "check_applied",
           "FaultRule", "FuzzyFaultParams", "HEALTHY", "JointBrakes", "JointHealthMonitor",
           "SAFE_STATES", "lock_joints",
           "JointHealthParams", "SENSOR_FAILURE", "SafeStateTorque", "check_faults", "fault_code",
           "identify", "strengths", "verdict"]
