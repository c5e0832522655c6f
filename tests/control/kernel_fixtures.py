"""Shared fixtures of the control-kernel tests: the arm with its hand welded, no scene."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from assistive_drake import load_scenario
from assistive_drake.pose import pose_vector
from assistive_drake.station import add_station
from assistive_drake.robot_plant import make_robot_plant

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


__all__ = ["REST_Q", "FusedKernel", "ModularKernel", "kernel_rig", "live_robot_plant",
           "pose_vector", "rest_context", "robot_plant", "tcp_pose"]


class ModularKernel:
    """The six systems of the modular kernel, wired as the arm driver's modular option
    (here, so the control tests depend on control/ only). ``outputs``: the ports by the
    names of :class:`ArmControlKernel`'s outputs; ``payload``: the two payload inputs."""

    def __init__(self, builder, robot, state, actuation, applied, q_nominal, params):
        from assistive_drake.control import (CartesianImpedanceController, CollisionDetector,
                                             DesiredPoseIntegrator, MomentumObserver,
                                             TcpKinematics, VirtualEnvironment)
        add = builder.AddNamedSystem
        self.tcp = tcp = add("tcp_kinematics", TcpKinematics(robot))
        self.walls = walls = add("virtual_environment", VirtualEnvironment(robot, params.walls))
        self.integrator = integrator = add("desired_pose_integrator",
                                           DesiredPoseIntegrator(params.integrator))
        self.impedance = impedance = add(
            "cartesian_impedance", CartesianImpedanceController(robot, params.impedance,
                                                                q_nominal))
        self.observer = observer = add("momentum_observer",
                                       MomentumObserver(robot, params.observer))
        self.detector = detector = add("collision_detector",
                                       CollisionDetector(robot, params.detector))
        self.systems = [tcp, walls, integrator, impedance, observer, detector]
        self.state_inputs = [s.get_input_port_estimated_state()
                             for s in (tcp, walls, impedance, observer, detector)]
        for port in self.state_inputs:
            if state is not None:
                builder.Connect(state, port)
        connect = builder.Connect
        connect(tcp.get_output_port_X_WT(), integrator.get_input_port_X_WT())
        connect(walls.get_output_port_wall_wrench(), integrator.get_input_port_wall_wrench())
        connect(detector.get_output_port_collision(), integrator.get_input_port_collision())
        connect(integrator.get_output_port_X_WT_desired(),
                impedance.get_input_port_X_WT_desired())
        connect(walls.get_output_port_wall_torque(),
                impedance.get_input_port_feedforward_torque())
        if actuation is not None:
            connect(impedance.get_output_port_actuation(), actuation)
        if applied is not None:
            connect(applied, observer.get_input_port_actuation())
        connect(observer.get_output_port_external_torque(),
                detector.get_input_port_external_torque())
        self.V_WT_commanded = integrator.get_input_port_V_WT_commanded()
        self.applied_actuation = observer.get_input_port_actuation()
        self.payload = [impedance.get_input_port_payload_kg(),
                        observer.get_input_port_payload_kg()]
        self.base_motion_torque = [impedance.get_input_port_base_motion_torque(),
                                   observer.get_input_port_base_motion_torque()]
        self.outputs = {
            "actuation": impedance.get_output_port_actuation(),
            "X_WT": tcp.get_output_port_X_WT(), "V_WT": tcp.get_output_port_V_WT(),
            "X_WT_desired": integrator.get_output_port_X_WT_desired(),
            "wall_wrench": walls.get_output_port_wall_wrench(),
            "wall_torque": walls.get_output_port_wall_torque(),
            "active_walls": walls.get_output_port_active_walls(),
            "external_torque": observer.get_output_port_external_torque(),
            "collision": detector.get_output_port_collision(),
            "contact": detector.get_output_port_contact(),
            "rejected_inputs": integrator.get_output_port_rejected_inputs(),
            "torque_limited": impedance.get_output_port_torque_limited(),
        }


class FusedKernel:
    """:class:`ArmControlKernel` with the same attributes as :class:`ModularKernel`."""

    def __init__(self, builder, robot, state, actuation, applied, q_nominal, params,
                 use_jit=None):
        from assistive_drake.control import ArmControlKernel
        self.kernel = k = builder.AddNamedSystem(
            "arm_control_kernel", ArmControlKernel(robot, params, q_nominal, use_jit=use_jit))
        self.systems = [k]
        self.state_inputs = [k.get_input_port_estimated_state()]
        if state is not None:
            builder.Connect(state, k.get_input_port_estimated_state())
        if actuation is not None:
            builder.Connect(k.get_output_port_actuation(), actuation)
        if applied is not None:
            builder.Connect(applied, k.get_input_port_applied_actuation())
        self.V_WT_commanded = k.get_input_port_V_WT_commanded()
        self.applied_actuation = k.get_input_port_applied_actuation()
        self.payload = [k.get_input_port_payload_kg()]
        self.base_motion_torque = [k.get_input_port_base_motion_torque()]
        self.outputs = {k.get_output_port(i).get_name(): k.get_output_port(i)
                        for i in range(k.num_output_ports())}


def live_robot_plant(time_step: float):
    """:func:`robot_plant` whose output ports are live, not sampled: a discrete plant with
    sampled ports has abstract state, which ``Linearize`` refuses. (``make_robot_plant`` has
    no option for it: its ``MultibodyPlant`` is swapped for one that opts in.)"""
    from unittest import mock

    import assistive_drake.robot_plant as robot_plant_module
    real = robot_plant_module.MultibodyPlant

    def live(time_step):
        plant = real(time_step=time_step)
        plant.SetUseSampledOutputPorts(False)
        return plant

    with mock.patch.object(robot_plant_module, "MultibodyPlant", live):
        return robot_plant(time_step=time_step)


def kernel_rig(params=None, command=None, wrench=None, log_period=0.001, fused=False,
               payload=None, plant=None):
    """Arm (hand welded) on a discrete 1 ms plant + the whole control kernel, its observer
    on the plant's net actuation.

    ``command``: a LeafSystem with one 6-vector output (the TCP velocity), default zero.
    ``wrench``: a LeafSystem with an abstract output of ExternallyAppliedSpatialForce lists.
    ``fused``: :class:`ArmControlKernel` instead of the six modular systems.
    ``payload``: a mass (kg) fed to the kernel's ``payload_kg`` inputs (None: unconnected).
    ``plant``: the simulated plant (default ``robot_plant(0.001)``).
    Returns (diagram, plant, kernel, logs).
    """
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from assistive_drake.control import ArmControlKernelParams
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", plant or robot_plant(time_step=0.001))
    kernel = (FusedKernel if fused else ModularKernel)(
        builder, robot_plant(), plant.get_state_output_port(), plant.get_actuation_input_port(),
        plant.get_net_actuation_output_port(), REST_Q, params or ArmControlKernelParams())
    if command is None:
        command = ConstantVectorSource(np.zeros(6))
    command = builder.AddNamedSystem("command", command)
    builder.Connect(command.get_output_port(0), kernel.V_WT_commanded)
    if payload is not None:
        source = builder.AddNamedSystem("payload", ConstantVectorSource([float(payload)]))
        for port in kernel.payload:
            builder.Connect(source.get_output_port(), port)
    if wrench is not None:
        wrench = builder.AddNamedSystem("wrench", wrench)
        builder.Connect(wrench.get_output_port(0), plant.get_applied_spatial_force_input_port())
    out = kernel.outputs
    logs = {name: LogVectorOutput(out[port], builder, log_period) for name, port in (
        ("external", "external_torque"), ("collision", "collision"), ("pose", "X_WT"),
        ("velocity", "V_WT"), ("actuation", "actuation"), ("desired", "X_WT_desired"))}
    logs["state"] = LogVectorOutput(plant.get_state_output_port(), builder, log_period)
    diagram = builder.Build()
    return diagram, plant, kernel, logs


def rest_context(diagram, plant):
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), REST_Q)
    return context
