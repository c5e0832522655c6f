"""Gripper drivers: the parallel gripper's grasp-force law, sensors and finger drive.

``drivers: {gripper: {model_instance: gripper2, slip_adaptive: {...}}}`` (the UCF-MANUS
slip-adaptive law, DESIGN §5.2), ``{fixed: {...}}`` (hold a constant force, 1.05 N) or
``{squeeze: {...}}`` (hold the finger actuators' maximum force)::

    plant ─contact forces─▶ finger_force_sensor ─F_a──────────────▶ ┐
    plant ─poses, velocities─▶ slip_sensor ─v (slip_adaptive only)─▶ grasp_controller ─v_g─▶ (+)
    gripper.command ─────────────────────────────────────────────────────────────────────▶ (+)
        ─▶ gripper_drive ─finger set points─▶ plant (the fingers' PD servos)

Every kind has the same sensors and drive, so each exports the same ports (``estimates``
only the slip-adaptive law). :func:`pad_friction` and :func:`min_holding_force` give the
physical minimum grip of the two-pad grasp from the models.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.multibody.plant import CalcContactFrictionFromSurfaceProperties, CoulombFriction
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain

from ..hand import (FingerForceSensor, FingerForceSensorParams, GripperDrive,
                    GripperDriveParams, GripperForceController, GripperForceParams,
                    SlipAdaptiveGraspController, SlipAdaptiveGraspParams, SlipSensor,
                    SlipSensorParams)
from ..validation import ScenarioError
from .common import DriverPorts, one_kind

__all__ = ["FixedGripParams", "GRIPPER_KINDS", "GripperDriver", "SlipAdaptiveGripParams",
           "SqueezeGripParams", "add_gripper_driver", "min_holding_force", "pad_friction"]

#: The driver kinds, in the order ``one_kind`` names them.
GRIPPER_KINDS = ("slip_adaptive", "fixed", "squeeze")


@dataclasses.dataclass(frozen=True)
class _GripHardware:
    """What every kind has: the finger drive (and its servos) and the two sensors."""
    drive: GripperDriveParams = dataclasses.field(default_factory=GripperDriveParams)
    force_sensor: FingerForceSensorParams = dataclasses.field(
        default_factory=FingerForceSensorParams)
    slip_sensor: SlipSensorParams = dataclasses.field(default_factory=SlipSensorParams)

    def check(self, where: str, key: str) -> None:
        for f in dataclasses.fields(self):
            getattr(self, f.name).check(where, f"{key}.{f.name}")


@dataclasses.dataclass(frozen=True)
class SlipAdaptiveGripParams(_GripHardware):
    """The slip-adaptive grasp (UCF-MANUS): :class:`~assistive_drake.hand.
    SlipAdaptiveGraspController`."""
    law: SlipAdaptiveGraspParams = dataclasses.field(default_factory=SlipAdaptiveGraspParams)


@dataclasses.dataclass(frozen=True)
class FixedGripParams(_GripHardware):
    """Hold ``law.force_N`` (> 0) whatever the object does: :class:`~assistive_drake.hand.
    GripperForceController`."""
    law: GripperForceParams = dataclasses.field(
        default_factory=lambda: GripperForceParams(force_N=1.05))

    def check(self, where: str, key: str) -> None:
        super().check(where, key)
        if not self.law.force_N > 0:
            raise ScenarioError(f"{where}: {key}.law.force_N: expected a force > 0 N, got "
                                f"{self.law.force_N!r}")


@dataclasses.dataclass(frozen=True)
class SqueezeGripParams(_GripHardware):
    """Hold ``law.force_N``; 0 (the default): the finger actuators' effort limit."""
    law: GripperForceParams = dataclasses.field(
        default_factory=lambda: GripperForceParams(force_N=0.0))


@dataclasses.dataclass(frozen=True)
class GripperDriver:
    """``drivers.gripper``: which model instance is the gripper, and exactly one kind."""
    model_instance: str = "gripper2"
    slip_adaptive: typing.Optional[SlipAdaptiveGripParams] = None
    fixed: typing.Optional[FixedGripParams] = None
    squeeze: typing.Optional[SqueezeGripParams] = None

    def check(self, where: str, key: str) -> None:
        kind = one_kind(self, GRIPPER_KINDS, where, key)
        getattr(self, kind).check(where, f"{key}.{kind}")

    @property
    def kind(self) -> str:
        """The kind set (``slip_adaptive``, ``fixed`` or ``squeeze``) of a checked config."""
        return one_kind(self, GRIPPER_KINDS, "GripperDriver", "drivers.gripper")

    @property
    def params(self):
        """The parameters of the kind set."""
        return getattr(self, self.kind)

    def with_kind(self, kind: str) -> "GripperDriver":
        """A copy driven by ``kind``: its default law, this one's drive and sensors."""
        if kind == self.kind:
            return self
        hardware = {f.name: getattr(self.params, f.name)
                    for f in dataclasses.fields(_GripHardware)}
        kinds = {k: None for k in GRIPPER_KINDS} | {kind: _KIND_PARAMS[kind](**hardware)}
        return dataclasses.replace(self, **kinds)

    def with_params(self, **changes) -> "GripperDriver":
        """A copy whose kind's parameters have ``changes`` (``force_sensor=...``)."""
        return dataclasses.replace(self, **{self.kind: dataclasses.replace(self.params,
                                                                           **changes)})


_KIND_PARAMS = {"slip_adaptive": SlipAdaptiveGripParams, "fixed": FixedGripParams,
                "squeeze": SqueezeGripParams}


def add_gripper_driver(builder: DiagramBuilder, station, config: GripperDriver) -> DriverPorts:
    """Adds the gripper's driver inside the station (systems ``finger_force_sensor``,
    ``slip_sensor``, ``grasp_controller``, ``gripper_drive``) and gives the finger actuators
    the drive's servo gains. The grasped object is the scenario's ``bottle.model_instance``.

    Exports: input ``command`` (1: a closing velocity, m/s, added to the law's; 0 leaves the
    law alone); outputs ``force`` (the force sensor's reading F_a, N), ``true_force`` (the
    pad's normal force from the plant, N), ``desired_force`` (F_d, N), ``slip_velocity``
    (the slip sensor's reading, NaN in dropouts, m/s), ``true_slip_velocity`` (m/s),
    ``finger_command`` (the drive's set points [q_d…, q̇_d…]), ``state`` (the gripper's) and,
    slip-adaptive only, ``estimates`` [Ŵ, μ̂, κ̂, θ̂₁, θ̂₂]."""
    plant, scenario = station.plant, station.scenario
    where, key = scenario.source or scenario.name, "drivers.gripper"
    gripper = station.roles["gripper"]
    kind = one_kind(config, GRIPPER_KINDS, where, key)
    params = getattr(config, kind)
    if station.bottle is None:
        raise ScenarioError(f"{where}: {key}: the slip sensor needs the grasped object, but "
                            f"there is no model instance {scenario.bottle.model_instance!r} "
                            f"(bottle.model_instance)")
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(gripper)]
    if not actuators:
        raise ScenarioError(f"{where}: {key}.model_instance: '{config.model_instance}' has "
                            f"no actuators")
    for actuator in actuators:  # the fingers are position servos (Drake's implicit PD)
        actuator.set_controller_gains(PdControllerGains(p=params.drive.finger_kp,
                                                        d=params.drive.finger_kd))
    context = plant.CreateDefaultContext()
    q0 = [plant.GetPositions(context)[a.joint().position_start()] for a in actuators]
    q_lo = max(a.joint().position_lower_limits()[0] for a in actuators)
    q_hi = min(a.joint().position_upper_limits()[0] for a in actuators)
    effort = min(a.effort_limit() for a in actuators)
    seeds = scenario.rng().integers(0, 2**31 - 1, size=2)
    (b,) = plant.GetBodyIndices(station.bottle)
    try:
        force_sensor = FingerForceSensor(plant, gripper, params.force_sensor,
                                         seed=int(seeds[0]))
        slip_sensor = SlipSensor(plant, plant.get_body(b), gripper, params.slip_sensor,
                                 seed=int(seeds[1]))
        drive = GripperDrive(q0, q_lo, q_hi, params.drive)
    except ValueError as e:
        raise ScenarioError(f"{where}: {key}.{kind}: {' '.join(str(e).split())}") from None
    if kind == "slip_adaptive":
        controller = SlipAdaptiveGraspController(params.law)
    else:
        force = params.law.force_N if params.law.force_N > 0 else effort
        controller = GripperForceController(force, params.law)
    force_sensor = builder.AddNamedSystem("finger_force_sensor", force_sensor)
    slip_sensor = builder.AddNamedSystem("slip_sensor", slip_sensor)
    controller = builder.AddNamedSystem("grasp_controller", controller)
    drive = builder.AddNamedSystem("gripper_drive", drive)
    command = builder.AddNamedSystem("gripper_command_sum", Adder(2, 1))
    contact = plant.get_generalized_contact_forces_output_port(gripper)
    selector = np.zeros((1, contact.size()))
    selector[0, force_sensor.index] = -1.0  # F = −τ_c[finger joint] (FingerForceSensor)
    true_force = builder.AddNamedSystem("gripper_true_force", MatrixGain(selector))

    builder.Connect(contact, force_sensor.get_input_port_generalized_contact_forces())
    builder.Connect(contact, true_force.get_input_port())
    builder.Connect(plant.get_body_poses_output_port(), slip_sensor.get_input_port_body_poses())
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    slip_sensor.get_input_port_body_spatial_velocities())
    builder.Connect(contact, slip_sensor.get_input_port_generalized_contact_forces())
    builder.Connect(force_sensor.get_output_port_measured_force(),
                    controller.get_input_port_applied_force())
    if kind == "slip_adaptive":
        builder.Connect(slip_sensor.get_output_port_slip_velocity(),
                        controller.get_input_port_slip_velocity())
    builder.Connect(controller.get_output_port_finger_velocity(), command.get_input_port(0))
    builder.Connect(command.get_output_port(), drive.get_input_port_finger_velocity())
    builder.Connect(drive.get_output_port_desired_state(),
                    plant.get_desired_state_input_port(gripper))
    outputs = {"force": force_sensor.get_output_port_measured_force(),
               "true_force": true_force.get_output_port(),
               "desired_force": controller.get_output_port_desired_force(),
               "slip_velocity": slip_sensor.get_output_port_slip_velocity(),
               "true_slip_velocity": slip_sensor.get_output_port_true_slip_velocity(),
               "finger_command": drive.get_output_port_desired_state(),
               "state": plant.get_state_output_port(gripper)}
    if kind == "slip_adaptive":
        outputs["estimates"] = controller.get_output_port_estimates()
    return DriverPorts(
        inputs={"command": command.get_input_port(1)}, outputs=outputs,
        systems={"finger_force_sensor": force_sensor, "slip_sensor": slip_sensor,
                 "grasp_controller": controller, "gripper_drive": drive})


# The physical minimum grip -----------------------------------------------------------------

def pad_friction(station, pad_body: str = "left_finger") -> float:
    """Drake's Coulomb coefficient of the pad–bottle pair (dynamic; combined 2μ₁μ₂/(μ₁+μ₂))."""
    plant, inspector = station.plant, station.scene_graph.model_inspector()

    def mu(body) -> CoulombFriction:
        found = []
        for g in plant.GetCollisionGeometriesForBody(body):
            props = inspector.GetProximityProperties(g)
            if props is not None and props.HasProperty("material", "coulomb_friction"):
                found.append((inspector.GetName(g),
                              props.GetProperty("material", "coulomb_friction")))
        pads = [f for name, f in found if "pad" in name] or [f for _, f in found]
        if not pads:
            raise ValueError(f"no friction coefficient on the collision geometry of "
                             f"{body.name()}")
        return pads[0]

    (bottle_index,) = plant.GetBodyIndices(station.bottle)
    pad = mu(plant.GetBodyByName(pad_body, station.roles["gripper"]))
    bottle = mu(plant.get_body(bottle_index))
    return CalcContactFrictionFromSurfaceProperties(pad, bottle).dynamic_friction()


def min_holding_force(station, context: Context | None = None) -> dict:
    """The physical minimum grip force m·g/(2μ_c) of the two-pad grasp, from the model.

    ``context``: a plant context (the bottle's fill is a parameter of it); default: the
    scenario's fill.
    """
    plant = station.plant
    if context is None:
        context = plant.CreateDefaultContext()
        station.set_default_parameters(context)
    (b,) = plant.GetBodyIndices(station.bottle)
    mass = plant.get_body(b).get_mass(context)
    g = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    mu = pad_friction(station)
    return {"bottle_mass_kg": float(mass), "friction_pad_bottle": float(mu),
            "min_holding_force_N": float(mass * g / (2.0 * mu))}
