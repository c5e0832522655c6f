"""Arm drivers: the soft-robotics control kernel (DLR paper §3.1) or a joint hold.

``drivers: {arm: {model_instance: arm7, kernel: {...}}}`` or ``{arm: {hold: {...}}}``.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ZeroOrderHold

from ..base import BaseMotionTorque
from ..control import (ArmControlKernel, ArmControlKernelParams, CartesianImpedanceController,
                       CollisionDetector, DesiredPoseIntegrator, JointHoldController,
                       MomentumObserver, TcpKinematics, VirtualEnvironment)
from ..robot_plant import make_robot_plant, root_weld
from ..safety import (ActuatorFaults, EncoderFaults, JointBrakes, JointHealthMonitor,
                      SafeStateTorque, TorqueSensorFaults, check_faults, lock_joints)
from ..validation import ScenarioError, check_number
from .common import DriverPorts, one_kind

__all__ = ["ArmDriver", "ControlKernelParams", "JointHoldParams", "add_arm_driver",
           "ControlKernel", "check_explicit_gains", "wire_control_kernel"]


@dataclasses.dataclass(frozen=True)
class ControlKernelParams(ArmControlKernelParams):
    """``drivers.arm.kernel``: the kernel's laws (DLR paper §3.1) and how they are wired."""
    fused: bool = True
    """One fused :class:`~assistive_drake.control.ArmControlKernel` (the hot path, the
    default) or, with false, the six separate systems of :func:`wire_control_kernel` (per-law
    logs and ``Linearize``); both compute the same laws."""


@dataclasses.dataclass(frozen=True)
class JointHoldParams:
    """Gravity compensation + joint damping (:class:`~assistive_drake.control.JointHoldController`)."""
    damping: list[float] = dataclasses.field(
        default_factory=lambda: [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 0.3])
    """Joint damping, N·m·s/rad, one per joint (explicit at 1 ms: kd·dt/M_ii < 0.5)."""

    def check(self, where: str, key: str) -> None:
        for i, value in enumerate(self.damping):
            check_number(where, f"{key}.damping[{i}]", value, low=0.0)


@dataclasses.dataclass(frozen=True)
class ArmDriver:
    """``drivers.arm``: which model instance is the arm, and exactly one driver kind."""
    model_instance: str = "arm7"
    kernel: typing.Optional[ControlKernelParams] = None
    hold: typing.Optional[JointHoldParams] = None

    def check(self, where: str, key: str) -> None:
        kind = one_kind(self, ("kernel", "hold"), where, key)
        getattr(self, kind).check(where, f"{key}.{kind}")


def add_arm_driver(builder: DiagramBuilder, station, config: ArmDriver) -> DriverPorts:
    """Adds the arm's driver inside the station. Exports (kernel): inputs ``V_WT_commanded``,
    ``payload_kg``; outputs ``X_WT``, ``V_WT``, ``X_WT_desired``, ``contact``, ``collision``,
    ``external_torque``, ``wall_wrench``, ``active_walls``, ``rejected_inputs``,
    ``actuation``; (hold): ``X_WT``, ``V_WT``, ``actuation``. Both: ``state``."""
    plant, arm = station.plant, station.arm
    where = station.scenario.source
    robot = make_robot_plant(station, hand_joints=False, payload_frame="tcp")
    q0 = plant.GetPositions(plant.CreateDefaultContext(), arm)
    state = plant.get_state_output_port(arm)
    actuation = plant.get_actuation_input_port(arm)
    if config.kernel is not None:
        params = config.kernel
        if len(params.detector.contact_threshold) != robot.num_positions():
            raise ScenarioError(f"{where}: drivers.arm.kernel.detector.contact_threshold: "
                                f"expected {robot.num_positions()} numbers (one per joint), "
                                f"got {len(params.detector.contact_threshold)}")
        encoder, commanded, applied = _add_faults(builder, station, robot.num_positions(),
                                                  state, actuation,
                                                  _applied_actuation(builder, station))
        health = station.scenario.health
        safety = (_add_health_monitor(builder, health, robot, encoder, commanded, state, where)
                  if health is not None else None)
        estimated, kernel_out = ((safety.estimated_state, safety.kernel_actuation)
                                 if safety else (encoder, commanded))
        if params.fused:
            ports = _add_fused_kernel(builder, robot, estimated, kernel_out, applied, q0,
                                      params)
        else:
            ports = wire_control_kernel(builder, robot, estimated, kernel_out, applied, q0,
                                        params).ports()
        if _rides_on_base(station):
            _add_base_motion(builder, station, ports, estimated, params.integrator.period)
        ports.outputs["encoder_state"] = encoder
        ports.outputs["motor_torque"] = applied
        if safety:
            safety.connect(builder, ports, applied)
            station.step_hooks.append(_brake_hook(station))
    else:
        if any(f.has_joint for f in station.scenario.faults) or \
                station.scenario.health is not None:
            raise ScenarioError(f"{where}: faults, health: the arm's faults and its health "
                                f"monitor need drivers.arm.kernel (this arm is held)")
        n = robot.num_positions()
        if len(config.hold.damping) != n:
            raise ScenarioError(f"{where}: drivers.arm.hold.damping: expected {n} numbers "
                                f"(one per arm joint), got {len(config.hold.damping)}")
        kd = np.asarray(config.hold.damping, float)
        check_explicit_gains(robot, q0, np.zeros(n), kd, station.scenario.plant_config.time_step,
                             where, "drivers.arm.hold")
        hold = builder.AddNamedSystem("arm_hold",
                                      JointHoldController(robot, np.zeros(n), kd, q0))
        builder.Connect(state, hold.get_input_port_estimated_state())
        builder.Connect(hold.get_output_port_actuation(), actuation)
        tcp = builder.AddNamedSystem("tcp_kinematics", TcpKinematics(robot))
        builder.Connect(state, tcp.get_input_port_estimated_state())
        ports = DriverPorts(outputs={"X_WT": tcp.get_output_port_X_WT(),
                                     "V_WT": tcp.get_output_port_V_WT(),
                                     "actuation": hold.get_output_port_actuation()},
                            systems={"arm_hold": hold, "tcp_kinematics": tcp})
    ports.outputs["state"] = state
    ports.systems["controller_plant"] = robot
    return ports


def _rides_on_base(station) -> bool:
    """Whether the arm is mounted on the station's mobile base (the kernel's world is then
    the base's frame, which accelerates and turns)."""
    base = station.roles.get("base")
    return base is not None and root_weld(station.plant, station.arm).parent_body(
    ).model_instance() == base


def _applied_actuation(builder, station):
    """The torque the arm's joints received over the step that just ended: the plant's net
    actuation when its output ports are sampled (what it applied in the step that led to the
    current state); otherwise that port is the torque of the step about to be taken, and a
    one-step ``ZeroOrderHold`` gives the last step's."""
    plant = station.plant
    net = plant.get_net_actuation_output_port(station.arm)
    if plant.has_sampled_output_ports():
        return net
    hold = builder.AddNamedSystem("applied_actuation_hold", ZeroOrderHold(
        plant.time_step(), plant.num_actuated_dofs(station.arm)))
    builder.Connect(net, hold.get_input_port())
    return hold.get_output_port()


def _add_faults(builder, station, n: int, state, actuation, applied):
    """The scenario's arm faults between the plant and the kernel: (what the kernel reads,
    where its torque goes, what the torque sensors read) — the plant's ports themselves
    when there are none."""
    faults = station.scenario.faults
    check_faults(faults, station.scenario.source, n)
    if any(f.kind in ("encoder_freeze", "encoder_offset") for f in faults):
        encoders = builder.AddNamedSystem("encoder_faults", EncoderFaults(
            faults, n, station.scenario.plant_config.time_step))
        builder.Connect(state, encoders.get_input_port_state())
        state = encoders.get_output_port_encoder_state()
    if any(f.kind in ("actuator_limp", "torque_loss") for f in faults):
        motors = builder.AddNamedSystem("actuator_faults", ActuatorFaults(faults, n))
        builder.Connect(motors.get_output_port_applied(), actuation)
        actuation = motors.get_input_port_commanded()
    if any(f.kind == "torque_bias" for f in faults):
        sensors = builder.AddNamedSystem("torque_sensor_faults", TorqueSensorFaults(faults, n))
        builder.Connect(applied, sensors.get_input_port_applied())
        applied = sensors.get_output_port_measured()
    return state, actuation, applied


@dataclasses.dataclass
class _Safety:
    """The health monitor and the safe-state torque between the encoders, the kernel and
    the motors: the kernel reads ``estimated_state`` and commands ``kernel_actuation``."""
    monitor: JointHealthMonitor
    safe: SafeStateTorque
    brakes: JointBrakes

    @property
    def estimated_state(self):
        return self.monitor.get_output_port_estimated_state()

    @property
    def kernel_actuation(self):
        return self.safe.get_input_port_kernel_actuation()

    def connect(self, builder, ports: DriverPorts, applied) -> None:
        """Wires the kernel's outputs in; exports ``fault``, ``faulty_joint``,
        ``joint_status``, ``health_residual``, ``fuzzy_output``, ``actuation`` (what the
        motors are commanded) and the input ``health_reset``."""
        monitor, safe = self.monitor, self.safe
        builder.Connect(safe.get_output_port_actuation(),
                        monitor.get_input_port_commanded_torque())
        builder.Connect(applied, monitor.get_input_port_motor_torque())
        builder.Connect(ports.outputs["external_torque"],
                        monitor.get_input_port_external_torque())
        payload = ports.inputs["payload_kg"]
        ports.inputs["payload_kg"] = (payload if isinstance(payload, list) else [payload]) + [
            monitor.get_input_port_payload_kg(), safe.get_input_port_payload_kg()]
        ports.inputs["health_reset"] = [monitor.get_input_port_reset(),
                                        self.brakes.get_input_port_reset()]
        ports.outputs["brake"] = self.brakes.get_output_port_brake()
        for name, port in (("fault", "fault"), ("faulty_joint", "faulty_joint"),
                           ("joint_status", "joint_status"), ("health_residual", "residual"),
                           ("fault_latched_at", "latched_at"),
                           ("fuzzy_output", "fuzzy_output")):
            ports.outputs[name] = monitor.GetOutputPort(port)
        ports.outputs["actuation"] = safe.get_output_port_actuation()
        ports.systems.update(joint_health_monitor=monitor, safe_state_torque=safe,
                             joint_brakes=self.brakes)


def _add_health_monitor(builder, params, robot, encoder, commanded, state,
                        where: str) -> _Safety:
    """The joint health monitor on the encoders and the safe-state torque into the motors
    (the kernel between them is wired by :meth:`_Safety.connect`)."""
    monitor = builder.AddNamedSystem("joint_health_monitor",
                                     JointHealthMonitor(robot, params))
    for name in ("safe_stiffness", "safe_damping"):
        if len(getattr(params, name)) != robot.num_positions():
            raise ScenarioError(f"{where}: health.{name}: expected {robot.num_positions()} "
                                f"numbers (one per arm joint), got {len(getattr(params, name))}")
    safe = builder.AddNamedSystem("safe_state_torque", SafeStateTorque(
        robot, params.safe_stiffness, params.safe_damping, params.period))
    builder.Connect(encoder, monitor.get_input_port_encoder_state())
    builder.Connect(monitor.get_output_port_estimated_state(),
                    safe.get_input_port_estimated_state())
    builder.Connect(monitor.get_output_port_fault(), safe.get_input_port_fault())
    builder.Connect(monitor.get_output_port_faulty_joint(), safe.get_input_port_faulty_joint())
    builder.Connect(safe.get_output_port_actuation(), commanded)
    brakes = builder.AddNamedSystem("joint_brakes", JointBrakes(
        robot.num_positions(), params.safe_states, params.engage_delay_s, params.period))
    builder.Connect(monitor.get_output_port_fault(), brakes.get_input_port_fault())
    builder.Connect(state, brakes.get_input_port_state())
    return _Safety(monitor, safe, brakes)


def _brake_hook(station):
    """The step hook that puts ``arm.brake`` into the plant: its arm joints locked."""
    plant = station.plant
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(station.arm)
              if plant.get_joint(j).num_velocities() == 1]

    port = []

    def hook(root_context) -> None:
        if not port:
            port.append(station.output("arm.brake"))
        engaged = port[0].Eval(station.diagram.GetMyContextFromRoot(root_context))
        lock_joints(joints, plant.GetMyMutableContextFromRoot(root_context), engaged)

    return hook


def _add_base_motion(builder, station, ports: DriverPorts, arm_state,
                     period: float) -> None:
    """The arm's model on the moving base: :class:`BaseMotionTorque` into the kernel's
    impedance and observer (one system or two), the payload input to it as well."""
    plant = station.plant
    torque = builder.AddNamedSystem("base_motion_torque", BaseMotionTorque(
        make_robot_plant(station, hand_joints=False, payload_frame="tcp", planar_base=True),
        period))
    builder.Connect(arm_state, torque.get_input_port_arm_state())
    builder.Connect(plant.get_state_output_port(station.roles["base"]),
                    torque.get_input_port_base_state())
    for system in ports.systems.values():
        if system.HasInputPort("base_motion_torque"):
            builder.Connect(torque.get_output_port_torque(),
                            system.GetInputPort("base_motion_torque"))
    payload = ports.inputs["payload_kg"]
    ports.inputs["payload_kg"] = (payload if isinstance(payload, list) else [payload]) + [
        torque.get_input_port_payload_kg()]
    ports.systems["base_motion_torque"] = torque


def _add_fused_kernel(builder, robot, state, actuation, applied, q0, params) -> DriverPorts:
    kernel = builder.AddNamedSystem("arm_control_kernel", ArmControlKernel(robot, params, q0))
    builder.Connect(state, kernel.get_input_port_estimated_state())
    builder.Connect(applied, kernel.get_input_port_applied_actuation())
    builder.Connect(kernel.get_output_port_actuation(), actuation)
    outputs = {name: kernel.GetOutputPort(name) for name in (
        "X_WT", "V_WT", "X_WT_desired", "contact", "collision", "external_torque",
        "wall_wrench", "active_walls", "rejected_inputs", "actuation")}
    return DriverPorts(
        inputs={"V_WT_commanded": kernel.get_input_port_V_WT_commanded(),
                "payload_kg": kernel.get_input_port_payload_kg(),
                "release_block": kernel.get_input_port_release_block()},
        outputs=outputs, systems={"arm_control_kernel": kernel})


@dataclasses.dataclass
class ControlKernel:
    """The six systems of the modular kernel (:func:`wire_control_kernel`)."""
    robot_plant: object
    tcp: TcpKinematics
    walls: VirtualEnvironment
    integrator: DesiredPoseIntegrator
    impedance: CartesianImpedanceController
    observer: MomentumObserver
    detector: CollisionDetector

    @property
    def V_WT_commanded(self):
        return self.integrator.get_input_port_V_WT_commanded()

    def ports(self) -> DriverPorts:
        """The kernel's ports as the arm driver exports them."""
        # One exported payload input reaches both: the payload is part of each one's model.
        inputs = {"V_WT_commanded": self.V_WT_commanded,
                  "payload_kg": [self.impedance.get_input_port_payload_kg(),
                                 self.observer.get_input_port_payload_kg()],
                  "release_block": self.integrator.get_input_port_release_block()}
        tcp, walls, detector = self.tcp, self.walls, self.detector
        return DriverPorts(
            inputs=inputs,
            outputs={"X_WT": tcp.get_output_port_X_WT(), "V_WT": tcp.get_output_port_V_WT(),
                     "X_WT_desired": self.integrator.get_output_port_X_WT_desired(),
                     "contact": detector.get_output_port_contact(),
                     "collision": detector.get_output_port_collision(),
                     "external_torque": self.observer.get_output_port_external_torque(),
                     "wall_wrench": walls.get_output_port_wall_wrench(),
                     "active_walls": walls.get_output_port_active_walls(),
                     "rejected_inputs": self.integrator.get_output_port_rejected_inputs(),
                     "actuation": self.impedance.get_output_port_actuation()},
            systems={s.get_name(): s for s in (tcp, walls, self.integrator, self.impedance,
                                               self.observer, detector)})


def wire_control_kernel(builder: DiagramBuilder, robot, state, actuation, applied, q_nominal,
                        params: ControlKernelParams) -> ControlKernel:
    """The kernel as six systems (``tcp_kinematics``, ``virtual_environment``,
    ``desired_pose_integrator``, ``cartesian_impedance``, ``momentum_observer``,
    ``collision_detector``) for any arm: ``robot`` its controller plant, ``state`` the output
    port of its [q; v], ``actuation`` the input port of its joint torques, ``applied`` the
    output port of the torque the plant applied (the observer integrates that, e.g. the
    plant's ``net_actuation``), ``q_nominal`` the posture whose elbow position the null
    space keeps."""
    tcp = builder.AddNamedSystem("tcp_kinematics", TcpKinematics(robot))
    walls = builder.AddNamedSystem("virtual_environment",
                                   VirtualEnvironment(robot, params.walls))
    integrator = builder.AddNamedSystem("desired_pose_integrator",
                                        DesiredPoseIntegrator(params.integrator))
    impedance = builder.AddNamedSystem(
        "cartesian_impedance", CartesianImpedanceController(robot, params.impedance, q_nominal))
    observer = builder.AddNamedSystem("momentum_observer",
                                      MomentumObserver(robot, params.observer))
    detector = builder.AddNamedSystem("collision_detector",
                                      CollisionDetector(robot, params.detector))
    for system in (tcp, walls, impedance, observer, detector):
        builder.Connect(state, system.get_input_port_estimated_state())
    builder.Connect(tcp.get_output_port_X_WT(), integrator.get_input_port_X_WT())
    builder.Connect(walls.get_output_port_wall_wrench(), integrator.get_input_port_wall_wrench())
    builder.Connect(detector.get_output_port_collision(), integrator.get_input_port_collision())
    builder.Connect(integrator.get_output_port_X_WT_desired(),
                    impedance.get_input_port_X_WT_desired())
    builder.Connect(walls.get_output_port_wall_torque(),
                    impedance.get_input_port_feedforward_torque())
    builder.Connect(impedance.get_output_port_actuation(), actuation)
    builder.Connect(applied, observer.get_input_port_actuation())
    builder.Connect(observer.get_output_port_external_torque(),
                    detector.get_input_port_external_torque())
    return ControlKernel(robot, tcp, walls, integrator, impedance, observer, detector)


def check_explicit_gains(robot, q0, kp, kd, dt: float, where: str, key: str) -> None:
    """Refuses gains that an explicit loop at step ``dt`` would make unstable at ``q0``.

    The controller's output is sampled once per plant step, so per joint the damping acts
    explicitly: kd·dt/M_ii must stay well below 2 (we ask < 0.5), and kp·dt²/M_ii < 0.5.
    """
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q0)
    m = np.diag(robot.CalcMassMatrix(context))
    names = robot.GetPositionNames(add_model_instance_prefix=False)
    for i in range(len(m)):
        if kd[i] * dt / m[i] >= 0.5 or kp[i] * dt**2 / m[i] >= 0.5:
            raise ScenarioError(
                f"{where}: {key}: gains kp={kp[i]:g}, kd={kd[i]:g} of joint "
                f"{names[i]} are too stiff for its inertia {m[i]:.3g} kg·m² at a {dt:g} s step "
                f"(need kd·dt/M < 0.5 and kp·dt²/M < 0.5)")
