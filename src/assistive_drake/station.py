"""The station: plant, scene graph and drivers of a scenario, as one Diagram (DESIGN §2).

:func:`make_station` builds it from the scenario's ``directives``, ``plant_config`` and
``drivers``; :func:`add_station` adds it to a ``DiagramBuilder``. The controllers' own copy
of the arm and hand is :func:`~assistive_drake.robot_plant.make_robot_plant`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import JointIndex, ModelInstanceIndex
from pydrake.systems.framework import (Context, Diagram, DiagramBuilder, InputPort,
                                       OutputPort)

from .bottle import bottle_spatial_inertia
from .drivers import DriverPorts, apply_drivers
from .robot_plant import make_parser
from .scenario import Scenario, ScenarioError

__all__ = ["Station", "add_station", "make_station"]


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


