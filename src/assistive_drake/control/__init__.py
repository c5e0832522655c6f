"""Arm control: the soft-robotics control kernel and simple holds."""

from .joint_hold_controller import JointHoldController, JointHoldController_

__all__ = ["JointHoldController", "JointHoldController_"]
