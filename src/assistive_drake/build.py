"""Wires the whole ``Diagram`` of a scenario: named systems, named ports.

:func:`build_diagram` dispatches on the scenario's ``diagram:`` key to the ``build`` function
of ``assistive_drake/scenarios/<diagram>.py``; this module holds what those builders share.
"""

# No `from __future__ import annotations`: yaml_load_typed reads JointHoldParams' real types.

import dataclasses
import time
from typing import Callable

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from matplotlib.figure import Figure
from pydrake.systems.primitives import Demultiplexer, MatrixGain, Multiplexer
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role

from .control import (CartesianImpedanceController, CartesianImpedanceParams,
                      CollisionDetector, CollisionDetectorParams, DesiredPoseIntegrator,
                      DesiredPoseIntegratorParams, JointHoldController, MomentumObserver,
                      MomentumObserverParams, TcpKinematics, VirtualEnvironment,
                      VirtualEnvironmentParams)
from .scenario import Scenario, ScenarioError
from .validation import check_number
from .station import (Station, add_station, make_robot_plant, robot_instances,
                      robot_state_permutation)

__all__ = ["BuiltDiagram", "ControlKernel", "ControlKernelParams", "JointHoldParams",
           "add_control_kernel", "add_hand_hold", "wire_control_kernel", "add_joint_hold", "add_meshcat",
           "add_robot_ports", "build_diagram"]


@dataclasses.dataclass
class BuiltDiagram:
    """A built diagram and what running and measuring it needs."""
    diagram: Diagram
    station: Station
    scenario: Scenario
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    notes: list[str] = dataclasses.field(default_factory=list)
    """What a user should know about this diagram (printed by the CLI)."""
    metrics: Callable[[Context, Context], dict] | None = None
    """``metrics(initial_context, final_context)`` → scenario-specific numbers."""
    figure: Callable[[Context], Figure] | None = None
    """``figure(final_context)`` → the run's figure, drawn from the diagram's loggers."""
    build_time_s: float = 0.0

    def create_context(self) -> Context:
        """A default context with the scenario's run-time parameters applied."""
        context = self.diagram.CreateDefaultContext()
        plant = self.station.plant
        self.station.set_default_parameters(plant.GetMyMutableContextFromRoot(context))
        return context


def add_robot_ports(builder: DiagramBuilder, station: Station, *, hand_joints: bool = True):
    """Adds the glue between a robot controller and the plant's per-instance ports.

    Returns ``(state_output, actuation_input)``: the robot state ``[q_arm, q_hand, v_arm,
    v_hand]`` (system ``robot_state``) and the robot actuation ``[u_arm, u_hand]`` (system
    ``robot_actuation``), in the order of :func:`~assistive_drake.station.make_robot_plant`.
    With ``hand_joints=False``: the arm's state and actuation only (the hand is driven by
    something else).
    """
    plant = station.plant
    instances = robot_instances(station, hand_joints=hand_joints)
    state_sizes = [plant.num_multibody_states(i) for i in instances]
    mux = builder.AddNamedSystem("robot_state_mux", Multiplexer(state_sizes))
    for k, instance in enumerate(instances):
        builder.Connect(plant.get_state_output_port(instance), mux.get_input_port(k))
    reorder = builder.AddNamedSystem(
        "robot_state", MatrixGain(robot_state_permutation(station, hand_joints=hand_joints)))
    builder.Connect(mux.get_output_port(0), reorder.get_input_port())
    demux = builder.AddNamedSystem(
        "robot_actuation", Demultiplexer([plant.num_actuated_dofs(i) for i in instances]))
    for k, instance in enumerate(instances):
        builder.Connect(demux.get_output_port(k), plant.get_actuation_input_port(instance))
    return reorder.get_output_port(), demux.get_input_port(0)


def add_meshcat(builder: DiagramBuilder, station: Station, meshcat: Meshcat | None,
                publish_period: float) -> MeshcatVisualizer | None:
    """Adds illustration geometry to ``meshcat`` (if any), named ``meshcat_visualizer``."""
    if meshcat is None:
        return None
    params = MeshcatVisualizerParams(publish_period=publish_period, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, station.scene_graph, meshcat, params)
    visualizer.set_name("meshcat_visualizer")
    return visualizer


@dataclasses.dataclass
class JointHoldParams:
    """Parameters of the joint hold (:class:`~assistive_drake.control.JointHoldController`)."""
    arm_damping: list[float] = dataclasses.field(
        default_factory=lambda: [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 0.3])
    """Joint damping of the arm, N·m·s/rad, one per joint (explicit: kd·dt/M_ii < 0.5)."""
    hand_stiffness: float = 0.5
    """Stiffness of the hand's joints toward their held posture, N·m/rad."""
    hand_damping: float = 0.005
    """Damping of the hand's joints, N·m·s/rad."""

    def check(self, where: str, key: str) -> None:
        """One-line ScenarioError for a bad value (``key`` is where these sit in the file)."""
        for i, value in enumerate(self.arm_damping):
            check_number(where, f"{key}.arm_damping[{i}]", value, low=0.0)
        check_number(where, f"{key}.hand_stiffness", self.hand_stiffness, low=0.0)
        check_number(where, f"{key}.hand_damping", self.hand_damping, low=0.0)


def add_joint_hold(builder: DiagramBuilder, station: Station, params: JointHoldParams,
                   key: str = "systems.hold", *, hold_hand: bool = True) -> JointHoldController:
    """Adds ``hold_controller`` wired to the plant: gravity compensation + damping for the
    arm, a weak PD that keeps the hand in its default (open) posture.

    With ``hold_hand=False`` only the arm is held (the hand counts as a rigid payload in the
    gravity compensation) and the hand's actuation input is left for another controller.
    """
    scenario = station.scenario
    robot = make_robot_plant(station, hand_joints=hold_hand)
    n_arm = station.plant.num_positions(station.arm)
    n = robot.num_positions()
    if len(params.arm_damping) != n_arm:
        raise ScenarioError(f"{scenario.source}: {key}.arm_damping: expected {n_arm} "
                            f"numbers (one per arm joint), got {len(params.arm_damping)}")
    kp = np.r_[np.zeros(n_arm), np.full(n - n_arm, params.hand_stiffness)]
    kd = np.r_[params.arm_damping, np.full(n - n_arm, params.hand_damping)]
    context = station.plant.CreateDefaultContext()
    q0 = np.concatenate([station.plant.GetPositions(context, i)
                         for i in robot_instances(station, hand_joints=hold_hand)])
    _check_explicit_gains(robot, q0, kp, kd, scenario, key)
    hold = builder.AddNamedSystem("hold_controller", JointHoldController(robot, kp, kd, q0))
    state, actuation = add_robot_ports(builder, station, hand_joints=hold_hand)
    builder.Connect(state, hold.get_input_port_estimated_state())
    builder.Connect(hold.get_output_port_actuation(), actuation)
    return hold


def _check_explicit_gains(robot, q0, kp, kd, scenario: Scenario, key: str) -> None:
    """Refuses gains that an explicit 1 kHz loop would make unstable at the held pose.

    The controller's output is sampled once per plant step dt, so per joint the damping acts
    explicitly: kd·dt/M_ii must stay well below 2 (we ask < 0.5), and kp·dt²/M_ii < 0.5.
    """
    dt = scenario.plant_config.time_step
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q0)
    m = np.diag(robot.CalcMassMatrix(context))
    names = robot.GetPositionNames(add_model_instance_prefix=False)
    for i in range(len(m)):
        if kd[i] * dt / m[i] >= 0.5 or kp[i] * dt**2 / m[i] >= 0.5:
            raise ScenarioError(
                f"{scenario.source}: {key}: gains kp={kp[i]:g}, kd={kd[i]:g} of joint "
                f"{names[i]} are too stiff for its inertia {m[i]:.3g} kg·m² at a {dt:g} s step "
                f"(need kd·dt/M < 0.5 and kp·dt²/M < 0.5)")


@dataclasses.dataclass
class ControlKernelParams:
    """Parameters of the soft-robotics control kernel (DLR paper §3.1)."""
    impedance: CartesianImpedanceParams = dataclasses.field(
        default_factory=CartesianImpedanceParams)
    walls: VirtualEnvironmentParams = dataclasses.field(default_factory=VirtualEnvironmentParams)
    integrator: DesiredPoseIntegratorParams = dataclasses.field(
        default_factory=DesiredPoseIntegratorParams)
    observer: MomentumObserverParams = dataclasses.field(default_factory=MomentumObserverParams)
    detector: CollisionDetectorParams = dataclasses.field(
        default_factory=CollisionDetectorParams)

    def check(self, where: str, key: str) -> None:
        for f in dataclasses.fields(self):
            getattr(self, f.name).check(where, f"{key}.{f.name}")


@dataclasses.dataclass
class ControlKernel:
    """The kernel's systems; connect ``V_WT_commanded`` (and the hand) yourself."""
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


def add_control_kernel(builder: DiagramBuilder, station: Station,
                       params: ControlKernelParams) -> ControlKernel:
    """Adds the arm's control kernel, wired to the plant's arm ports (DESIGN §4):
    ``tcp_kinematics``, ``virtual_environment``, ``desired_pose_integrator``,
    ``cartesian_impedance``, ``momentum_observer``, ``collision_detector``.

    The controller plant is the arm with the hand welded as one body (the hand's joints are
    left to a hand controller) and a payload body at the TCP.
    """
    plant = station.plant
    robot = make_robot_plant(station, hand_joints=False, payload_frame="tcp")
    q0 = plant.GetPositions(plant.CreateDefaultContext(), station.arm)
    return wire_control_kernel(builder, robot, plant.get_state_output_port(station.arm),
                               plant.get_actuation_input_port(station.arm), q0, params)


def wire_control_kernel(builder: DiagramBuilder, robot, state, actuation, q_nominal,
                        params: ControlKernelParams) -> ControlKernel:
    """The wiring of :func:`add_control_kernel` for any arm: ``robot`` is the controller
    plant, ``state`` the output port of the arm's [q; v], ``actuation`` the input port of its
    joint torques, ``q_nominal`` the posture whose elbow position the null space keeps."""
    q0 = q_nominal
    tcp = builder.AddNamedSystem("tcp_kinematics", TcpKinematics(robot))
    walls = builder.AddNamedSystem("virtual_environment",
                                   VirtualEnvironment(robot, params.walls))
    integrator = builder.AddNamedSystem("desired_pose_integrator",
                                        DesiredPoseIntegrator(params.integrator))
    impedance = builder.AddNamedSystem(
        "cartesian_impedance", CartesianImpedanceController(robot, params.impedance, q0))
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
    builder.Connect(impedance.get_output_port_actuation(), observer.get_input_port_actuation())
    builder.Connect(observer.get_output_port_external_torque(),
                    detector.get_input_port_external_torque())
    return ControlKernel(robot, tcp, walls, integrator, impedance, observer, detector)


def add_hand_hold(builder: DiagramBuilder, station: Station, kp: float = 0.5,
                  kd: float = 0.005) -> JointHoldController:
    """Adds ``hand_hold``: gravity compensation + joint PD keeping the hand in its default
    (open) posture, for diagrams whose arm has another controller and whose hand has none.

    The gravity torques of the fingers depend on the arm's pose, so the law runs on the full
    arm+hand controller plant; only its hand part is connected.
    """
    plant = station.plant
    robot = make_robot_plant(station)
    n_arm = plant.num_positions(station.arm)
    n_hand = plant.num_positions(station.hand)
    q0 = np.concatenate([plant.GetPositions(plant.CreateDefaultContext(), i)
                         for i in (station.arm, station.hand)])
    gains = np.r_[np.zeros(n_arm), np.ones(n_hand)]
    _check_explicit_gains(robot, q0, kp * gains, kd * gains, station.scenario, "hand_hold")
    hold = builder.AddNamedSystem("hand_hold",
                                  JointHoldController(robot, kp * gains, kd * gains, q0))
    mux = builder.AddNamedSystem("hand_hold_state_mux",
                                 Multiplexer([plant.num_multibody_states(station.arm),
                                              plant.num_multibody_states(station.hand)]))
    builder.Connect(plant.get_state_output_port(station.arm), mux.get_input_port(0))
    builder.Connect(plant.get_state_output_port(station.hand), mux.get_input_port(1))
    reorder = builder.AddNamedSystem("hand_hold_state",
                                     MatrixGain(robot_state_permutation(station)))
    builder.Connect(mux.get_output_port(0), reorder.get_input_port())
    builder.Connect(reorder.get_output_port(), hold.get_input_port_estimated_state())
    split = builder.AddNamedSystem("hand_hold_actuation", Demultiplexer([n_arm, n_hand]))
    builder.Connect(hold.get_output_port_actuation(), split.get_input_port(0))
    builder.Connect(split.get_output_port(1), plant.get_actuation_input_port(station.hand))
    return hold


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Builds the diagram a scenario names in its ``diagram:`` key.

    The builder is ``build`` of ``assistive_drake/scenarios/<diagram>.py``.
    """
    from .scenarios import diagram_module
    where = scenario.source or scenario.name
    module = diagram_module(scenario.diagram, where)
    if not isinstance(scenario, module.SCHEMA):
        raise ScenarioError(f"{where}: diagram: diagram {scenario.diagram!r} needs a "
                            f"{module.SCHEMA.__name__}, got a {type(scenario).__name__}")
    start = time.perf_counter()
    built = module.build(scenario, meshcat)
    built.build_time_s = time.perf_counter() - start
    return built
