"""The station: plant, scene graph and drivers of a scenario, as one Diagram (DESIGN §2).

:func:`make_station` builds it from the scenario's ``directives``, ``plant_config`` and
``drivers``; :func:`add_station` adds it to a ``DiagramBuilder``; :func:`make_robot_plant`
builds a controller's own copy of the arm and hand.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import (FlattenModelDirectives, ModelDirectives, Parser,
                                       ProcessModelDirectives)
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, PlanarJoint, FrameIndex, JointIndex,
                                    ModelInstanceIndex, RotationalInertia, SpatialInertia)
from typing import Callable

from pydrake.systems.framework import (Context, Diagram, DiagramBuilder, InputPort,
                                       OutputPort)
from pydrake.geometry import SceneGraph

from .resources import package_xml
from .scenario import BOTTLE_FILL_MASS_KG, Scenario, ScenarioError, package_map

__all__ = ["Station", "add_station", "make_station", "bottle_spatial_inertia", "make_parser",
           "make_robot_plant", "robot_instances", "robot_state_permutation"]

#: Geometry of the 0.5 L bottle model (models/bottle.sdf): radius, height, shell mass.
BOTTLE_RADIUS_M = 0.036
BOTTLE_HEIGHT_M = 0.20
_BOTTLE_SHELL_KG = BOTTLE_FILL_MASS_KG["empty"]


@dataclasses.dataclass
class Station:
    """The station: plant, scene graph and the drivers the scenario's ``drivers:`` selects,
    as one Diagram (named ``station``) whose exported ports are the only way in and out.

    Built by :func:`make_station` / :func:`add_station`. Read a port with :meth:`input` /
    :meth:`output` (a one-line error names the ports that exist); the plant and the drivers'
    systems stay reachable for measurements (``station.plant``, :meth:`system`).
    """
    scenario: Scenario
    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex | None
    """The arm's model instance (``drivers.arm.model_instance``), None without an arm."""
    hand: ModelInstanceIndex | None
    bottle: ModelInstanceIndex | None
    diagram: Diagram | None = None
    """The station Diagram (None while its drivers are being added)."""
    drivers: dict = dataclasses.field(default_factory=dict)
    """role → :class:`~assistive_drake.drivers.DriverPorts` of the drivers inside."""
    roles: dict = dataclasses.field(default_factory=dict)
    """role (``arm``, ``hand``, ``gripper``, ``base``) → its model instance."""
    step_hooks: list = dataclasses.field(default_factory=list)
    """``hook(root_context)`` after every simulator step: what the drivers do to the plant
    that no port can (the arm's brakes lock its joints in the plant's context). A simulator
    made by :meth:`~assistive_drake.parts.BuiltDiagram.make_simulator` calls them."""

    def set_default_parameters(self, plant_context: Context, fill: str | None = None) -> None:
        """Applies what the scenario sets at run time to a plant context: the bottle's fill
        (``fill``: another of ``empty``, ``half``, ``full`` for this context; default the
        scenario's). A context parameter: the scenario is not changed."""
        if self.bottle is None:
            return
        (body_index,) = self.plant.GetBodyIndices(self.bottle)
        body = self.plant.get_body(body_index)
        body.SetSpatialInertiaInBodyFrame(
            plant_context, bottle_spatial_inertia(fill or self.scenario.bottle.fill))

    def input(self, name: str) -> InputPort:
        """The station's exported input port ``name`` (e.g. ``arm.V_WT_commanded``)."""
        if not self.diagram.HasInputPort(name):
            raise ScenarioError(self._missing("input", name, self.input_names()))
        return self.diagram.GetInputPort(name)

    def output(self, name: str) -> OutputPort:
        """The station's exported output port ``name`` (e.g. ``arm.X_WT``)."""
        if not self.diagram.HasOutputPort(name):
            raise ScenarioError(self._missing("output", name, self.output_names()))
        return self.diagram.GetOutputPort(name)

    def input_names(self) -> list[str]:
        return [self.diagram.get_input_port(i).get_name()
                for i in range(self.diagram.num_input_ports())]

    def output_names(self) -> list[str]:
        return [self.diagram.get_output_port(i).get_name()
                for i in range(self.diagram.num_output_ports())]

    def system(self, name: str):
        """A system inside the station by name (``grasp_check``, ``arm_control_kernel``)."""
        if not self.diagram.HasSubsystemNamed(name):
            names = ", ".join(s.get_name() for s in self.diagram.GetSystems())
            raise ScenarioError(f"{self.scenario.source}: the station has no system {name!r} "
                                f"(it has: {names})")
        return self.diagram.GetSubsystemByName(name)

    def _missing(self, kind: str, name: str, names: list[str]) -> str:
        drivers = ", ".join(self.drivers) or "none"
        return (f"{self.scenario.source}: the station has no {kind} port {name!r} with the "
                f"drivers of this scenario ({drivers}); its {kind} ports: {', '.join(names)}")


def make_parser(plant: MultibodyPlant) -> Parser:
    """A parser that resolves ``package://assistive_drake/...`` to our models."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package_xml()))
    return parser


def _instance(plant: MultibodyPlant, name: str, scenario: Scenario, key: str,
              required: bool) -> ModelInstanceIndex | None:
    if plant.HasModelInstanceNamed(name):
        return plant.GetModelInstanceByName(name)
    if required:
        raise ScenarioError(f"{scenario.source}: {key}: no model instance named '{name}' "
                            f"in the directives")
    return None


def make_station(scenario: Scenario, *,
                 pre_finalize: Callable[[MultibodyPlant, Parser], None] | None = None,
                 pre_build: Callable[[DiagramBuilder, "Station"], object] | None = None
                 ) -> Station:
    """The station Diagram of a scenario (DESIGN §2), in the manner of ``manipulation``'s
    ``MakeHardwareStation``.

    Inside: the discrete plant (named ``plant``) and scene graph from ``directives`` and
    ``plant_config``, then the driver of each role in ``drivers:``
    (:func:`~assistive_drake.drivers.apply_drivers`). Exported: each driver's ports as
    ``<role>.<port>``; ``state``, ``body_poses``, ``body_spatial_velocities``,
    ``contact_results``, ``query_object``; ``<instance>.state`` and
    ``<instance>.generalized_contact_forces`` of every model instance that moves;
    ``<instance>.net_actuation`` (the torque the plant applied) of every actuated instance,
    and the actuation input ``<instance>.actuation`` of those no driver drives (and their PD
    set point ``<instance>.desired_state`` where their actuators have PD gains); and
    ``applied_spatial_force`` (unconnected: zero).

    Args:
        pre_finalize: ``f(plant, parser)`` before ``Finalize`` (extra joints, as the slip
            rig's lift joint).
        pre_build: ``f(builder, station)`` after the drivers, before ``Build``; it may return a
            :class:`~assistive_drake.drivers.DriverPorts` whose ports are exported unprefixed.
    """
    from .drivers import DriverPorts, apply_drivers
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    parser = make_parser(plant)
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except Exception as e:
        raise ScenarioError(f"{scenario.source}: directives: {' '.join(str(e).split())}") \
            from None
    if pre_finalize is not None:
        pre_finalize(plant, parser)
    plant.Finalize()
    drivers = scenario.drivers
    roles = {}
    for role in ("arm", "hand", "gripper", "base"):
        name = drivers.model_instance(role)
        if name:
            roles[role] = _instance(plant, name, scenario, f"drivers.{role}.model_instance",
                                    True)
    if "arm" in roles and "hand" not in roles:
        # An undriven hand is still on the flange: the arm's controllers carry it.
        mounted = _mounted_on(plant, roles["arm"])
        if mounted is not None:
            roles["hand"] = mounted
    station = Station(
        scenario=scenario, plant=plant, scene_graph=scene_graph,
        arm=roles.get("arm"), hand=roles.get("hand"),
        bottle=_instance(plant, scenario.bottle.model_instance, scenario,
                         "bottle.model_instance", False), roles=roles)
    if drivers.hand is not None and drivers.hand.hold is not None and station.arm is None:
        raise ScenarioError(f"{scenario.source}: drivers.hand: a hand driver needs the arm it "
                            f"is mounted on (drivers.arm)")
    station.drivers = apply_drivers(builder, station)
    extra = pre_build(builder, station) if pre_build is not None else None
    for role, ports in list(station.drivers.items()) + [("", extra or DriverPorts())]:
        prefix = f"{role}." if role else ""
        for name, port in ports.inputs.items():
            targets = port if isinstance(port, list) else [port]
            builder.ExportInput(targets[0], prefix + name)
            for other in targets[1:]:
                builder.ConnectInput(prefix + name, other)
        for name, port in ports.outputs.items():
            builder.ExportOutput(port, prefix + name)
    driven = {station.roles[role] for role in station.drivers if role in station.roles}
    _export_plant(builder, plant, scene_graph, driven)
    station.diagram = builder.Build()
    station.diagram.set_name("station")
    return station


def _mounted_on(plant: MultibodyPlant, arm: ModelInstanceIndex) -> ModelInstanceIndex | None:
    """The model instance welded onto a body of ``arm`` (its end effector), if any."""
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        child = joint.child_body().model_instance()
        if (joint.parent_body().model_instance() == arm and child != arm
                and joint.num_velocities() == 0):
            return child
    return None


def _export_plant(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph,
                  driven: set) -> None:
    """Exports the plant's ports; ``driven``: the instances a driver drives (however it
    does: torques or, as the gripper's, PD set points), whose actuation is not offered."""
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(plant.get_body_spatial_velocities_output_port(),
                         "body_spatial_velocities")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    for i in range(1, plant.num_model_instances()):  # 0 is the world
        instance = ModelInstanceIndex(i)
        name = plant.GetModelInstanceName(instance)
        if plant.num_multibody_states(instance) == 0:
            continue
        builder.ExportOutput(plant.get_state_output_port(instance), f"{name}.state")
        builder.ExportOutput(plant.get_generalized_contact_forces_output_port(instance),
                             f"{name}.generalized_contact_forces")
        actuation = plant.get_actuation_input_port(instance)
        if plant.num_actuated_dofs(instance):
            builder.ExportOutput(plant.get_net_actuation_output_port(instance),
                                 f"{name}.net_actuation")
            if instance not in driven and not builder.IsConnectedOrExported(actuation):
                builder.ExportInput(actuation, f"{name}.actuation")
            desired = plant.get_desired_state_input_port(instance)
            if (instance not in driven and not builder.IsConnectedOrExported(desired)
                    and any(plant.get_joint_actuator(a).has_controller()
                            for a in plant.GetJointActuatorIndices(instance))):
                builder.ExportInput(desired, f"{name}.desired_state")
    if not builder.IsConnectedOrExported(plant.get_applied_spatial_force_input_port()):
        builder.ExportInput(plant.get_applied_spatial_force_input_port(),
                            "applied_spatial_force")


def add_station(builder: DiagramBuilder, scenario: Scenario, **hooks) -> Station:
    """Adds :func:`make_station`'s Diagram to ``builder`` (named ``station``)."""
    station = make_station(scenario, **hooks)
    builder.AddSystem(station.diagram)
    return station


def bottle_spatial_inertia(fill: str) -> SpatialInertia:
    """Spatial inertia of the bottle about its body origin (bottom centre, z up).

    A thin-walled PET shell (cap included) plus a solid column of water whose height is the
    fill fraction of the bottle; both are cylinders of the bottle's radius.
    """
    mass = BOTTLE_FILL_MASS_KG[fill]
    r, h = BOTTLE_RADIUS_M, BOTTLE_HEIGHT_M
    m_s = _BOTTLE_SHELL_KG
    I_side = m_s * (r**2 / 2 + h**2 / 12)  # thin-walled cylinder about its centre
    shell = SpatialInertia.MakeFromCentralInertia(
        m_s, [0, 0, h / 2], RotationalInertia(I_side, I_side, m_s * r**2))
    liquid_kg = mass - _BOTTLE_SHELL_KG
    if liquid_kg <= 0:
        return shell
    h_l = h * liquid_kg / (BOTTLE_FILL_MASS_KG["full"] - _BOTTLE_SHELL_KG)
    liquid = SpatialInertia.SolidCylinderWithMass(liquid_kg, r, h_l, [0, 0, 1])
    liquid = liquid.Shift([0, 0, -h_l / 2])  # about the bottom centre
    shell += liquid
    return shell


def _root_weld(plant: MultibodyPlant, instance: ModelInstanceIndex):
    """The joint that attaches ``instance`` to the rest of the plant."""
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if (joint.child_body().model_instance() == instance
                and joint.parent_body().model_instance() != instance):
            return joint
    raise ValueError(f"model instance {plant.GetModelInstanceName(instance)} is not attached")


def make_robot_plant(station: Station, *, hand_joints: bool = True, payload_frame: str = "",
                     time_step: float = 0.0, planar_base: bool = False) -> MultibodyPlant:
    """A finalized plant of the arm and (if present) the hand alone, as mounted in the station.

    The controller's own model: same files, same mounting pose (so gravity points the same
    way), arm first then hand, so its state is ``[q_arm, q_hand, v_arm, v_hand]``. With
    ``hand_joints=False`` the hand open (its joints at 0, within their limits: the hand
    driver's first target; not the scene's default posture, where a hand driver may let the
    fingers rest sagged under gravity) is one rigid body on the flange (its links' composite
    inertia, its frames) and the plant has the arm's joints only.
    With ``payload_frame`` (e.g. ``"tcp"``) a massless body ``payload`` is welded at that frame:
    a controller sets its mass in its own context to the load it carries (a grasped bottle).
    With ``planar_base`` the arm is mounted on a massless body ``moving_base`` (its own model
    instance) that a planar joint ``moving_base`` (x, y, yaw in the world's x-y plane) joins to
    the world, at the world origin: the model of an arm riding on a mobile base
    (:class:`~assistive_drake.base.BaseMotionTorque`).
    """
    scene = station.plant
    context = scene.CreateDefaultContext()
    if station.hand is not None:
        scene.SetPositions(context, station.hand, _open_posture(scene, station.hand))
    robot = MultibodyPlant(time_step=time_step)
    robot.set_name(f"{scene.GetModelInstanceName(station.arm)}_controller_plant")
    parser = make_parser(robot)
    directives = {d.add_model.name: d.add_model for d in flat_directives(station.scenario)
                  if d.add_model is not None}
    previous = None
    for instance in (station.arm, station.hand):
        if instance is None:
            continue
        name = scene.GetModelInstanceName(instance)
        weld = _root_weld(scene, instance)
        if instance == station.hand and not hand_joints:
            added = _add_rigid_hand(robot, scene, context, instance, weld.child_body())
        else:
            (added,) = parser.AddModels(url=directives[name].file)
            robot.RenameModelInstance(added, name)
        X_PC = scene.CalcRelativeTransform(
            context, weld.parent_body().body_frame(), weld.child_body().body_frame())
        child = robot.GetBodyByName(weld.child_body().name(), added).body_frame()
        if previous is None:
            parent = robot.world_frame()
            if planar_base:
                base = robot.AddRigidBody("moving_base", robot.AddModelInstance("moving_base"),
                                          SpatialInertia.Zero())
                robot.AddJoint(PlanarJoint("moving_base", robot.world_frame(),
                                           base.body_frame(), np.zeros(3)))
                parent = base.body_frame()
            X_PC = scene.CalcRelativeTransform(
                context, scene.world_frame(), weld.child_body().body_frame())
        else:
            parent = robot.GetBodyByName(weld.parent_body().name(), previous).body_frame()
        robot.WeldFrames(parent, child, RigidTransform(X_PC))
        previous = added
    if payload_frame:
        frame = robot.GetFrameByName(payload_frame)
        body = robot.AddRigidBody("payload", frame.model_instance(), SpatialInertia.Zero())
        robot.WeldFrames(frame, body.body_frame())
    robot.Finalize()
    return robot


def _open_posture(plant: MultibodyPlant, instance) -> np.ndarray:
    """Every position of ``instance`` at 0, within its joint's limits."""
    return np.clip(np.zeros(plant.num_positions(instance)),
                   plant.GetPositionsFromArray(instance, plant.GetPositionLowerLimits()),
                   plant.GetPositionsFromArray(instance, plant.GetPositionUpperLimits()))


def _add_rigid_hand(robot: MultibodyPlant, scene: MultibodyPlant, scene_context, instance,
                    root) -> ModelInstanceIndex:
    """The hand open (``scene_context``'s posture) as ONE rigid body named after its root
    body, with the composite spatial inertia of all its links and every frame of the hand
    (``tcp``, ``palm``, ...) as a fixed frame on it. Same mass properties and frames as the
    welded links, one body instead of twenty: the kernel's M, g, C cost scales with bodies."""
    name = scene.GetModelInstanceName(instance)
    added = robot.AddModelInstance(name)
    M_RRo_R = scene.CalcSpatialInertia(scene_context, root.body_frame(),
                                       scene.GetBodyIndices(instance))
    body = robot.AddRigidBody(root.name(), added, M_RRo_R)
    for index in range(scene.num_frames()):
        frame = scene.get_frame(FrameIndex(index))
        if (frame.model_instance() != instance or frame.name() in ("", "__model__")
                or frame.index() == frame.body().body_frame().index()):
            continue
        X_RF = scene.CalcRelativeTransform(scene_context, root.body_frame(), frame)
        robot.AddFrame(FixedOffsetFrame(frame.name(), body.body_frame(), X_RF))
    return added


def robot_instances(station: Station, *, hand_joints: bool = True) -> list:
    """The model instances whose joints the controller plant has: arm (and hand)."""
    hand = station.hand if hand_joints else None
    return [i for i in (station.arm, hand) if i is not None]


def flat_directives(scenario: Scenario):
    """The scenario's model directives with every ``add_directives`` expanded."""
    return FlattenModelDirectives(
        ModelDirectives(directives=scenario.directives), package_map()).directives


def robot_state_permutation(station: Station, *, hand_joints: bool = True) -> np.ndarray:
    """P with ``P @ [x_arm; x_hand] = [q_arm, q_hand, v_arm, v_hand]`` (x = [q; v] each).

    With ``hand_joints=False``: the identity on the arm's state ``[q_arm; v_arm]``.
    """
    sizes = []
    for instance in robot_instances(station, hand_joints=hand_joints):
        if instance is not None:
            sizes.append((station.plant.num_positions(instance),
                          station.plant.num_velocities(instance)))
    n = sum(nq + nv for nq, nv in sizes)
    P = np.zeros((n, n))
    row_q, row_v = 0, sum(nq for nq, _ in sizes)
    col = 0
    for nq, nv in sizes:
        P[row_q:row_q + nq, col:col + nq] = np.eye(nq)
        P[row_v:row_v + nv, col + nq:col + nq + nv] = np.eye(nv)
        row_q, row_v, col = row_q + nq, row_v + nv, col + nq + nv
    return P

