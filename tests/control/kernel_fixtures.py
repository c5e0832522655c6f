"""Shared fixtures of the control-kernel tests: the arm with its hand welded, no scene."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from assistive_drake import load_scenario
from assistive_drake.control.robot_model import pose_vector
from assistive_drake.station import add_station, make_robot_plant

REST_Q = np.array([0.264, 1.084, 0.637, -1.885, -0.182, -1.051, 2.572])  # drinking ready pose


def robot_plant(time_step: float = 0.0):
    """The controller plant of the drinking station: arm7 + hand5 welded + payload body."""
    station = add_station(DiagramBuilder(), load_scenario("drinking"))
    return make_robot_plant(station, hand_joints=False, payload_frame="tcp",
                            time_step=time_step)


def tcp_pose(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.GetFrameByName("tcp").CalcPoseInWorld(context), context


__all__ = ["REST_Q", "robot_plant", "tcp_pose", "pose_vector"]


def kernel_rig(params=None, command=None, wrench=None, log_period=0.001):
    """Arm (hand welded) on a discrete 1 ms plant + the whole control kernel.

    ``command``: a LeafSystem with one 6-vector output (the TCP velocity), default zero.
    ``wrench``: a LeafSystem with an abstract output of ExternallyAppliedSpatialForce lists.
    Returns (diagram, plant, kernel, logs).
    """
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from assistive_drake.drivers.arm import ControlKernelParams, wire_control_kernel
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", robot_plant(time_step=0.001))
    kernel = wire_control_kernel(builder, robot_plant(), plant.get_state_output_port(),
                                 plant.get_actuation_input_port(),
                                 plant.get_net_actuation_output_port(), REST_Q,
                                 params or ControlKernelParams())
    if command is None:
        command = ConstantVectorSource(np.zeros(6))
    command = builder.AddNamedSystem("command", command)
    builder.Connect(command.get_output_port(0), kernel.V_WT_commanded)
    if wrench is not None:
        wrench = builder.AddNamedSystem("wrench", wrench)
        builder.Connect(wrench.get_output_port(0), plant.get_applied_spatial_force_input_port())
    logs = {
        "external": LogVectorOutput(kernel.observer.get_output_port_external_torque(),
                                    builder, log_period),
        "collision": LogVectorOutput(kernel.detector.get_output_port_collision(), builder,
                                     log_period),
        "pose": LogVectorOutput(kernel.tcp.get_output_port_X_WT(), builder, log_period),
        "velocity": LogVectorOutput(kernel.tcp.get_output_port_V_WT(), builder, log_period),
        "state": LogVectorOutput(plant.get_state_output_port(), builder, log_period),
        "actuation": LogVectorOutput(kernel.impedance.get_output_port_actuation(), builder,
                                     log_period),
    }
    diagram = builder.Build()
    return diagram, plant, kernel, logs


def rest_context(diagram, plant):
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), REST_Q)
    return context
