"""Hand drivers: the finger PD cascade with the friction-cone grasp check, or a hold.

``drivers: {hand: {model_instance: hand5, cascade: {...}}}`` or ``{hand: {hold: {...}}}``::

    hand.command ─▶ HandDriver ─q_fd─▶ FingerPdCascade ─τ_fm─▶ FingerJointDrive ─▶ plant (hand)
                        │ f_fd            ▲ τ_f                                   │
                        ▼                 └──── FingerTorqueSensor ◀─ contact τ ──┘
                 FrictionConeGraspCheck ◀── τ_f, hand state ──▶ hand.grasp_state
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.multibody.parsing import FlattenModelDirectives, ModelDirectives
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain, Multiplexer

from ..control import JointHoldController
from ..hand import (FingerJointDrive, FingerJointDriveParams, FingerPdCascade,
                    FingerPdCascadeParams, FingerTorqueSensor, FingerTorqueSensorParams,
                    FrictionConeGraspCheck, FrictionConeGraspCheckParams, HandDriver,
                    HandDriverParams, HandKinematics)
from ..validation import ScenarioError, check_number
from .arm import check_explicit_gains
from .common import DriverPorts, one_kind

__all__ = ["HandCascadeParams", "HandDriver", "HandHoldParams", "add_hand_driver"]


@dataclasses.dataclass
class HandCascadeParams:
    """The five-finger hand's control stack (DLR paper §3.1, eqs. D8–D11)."""
    cascade: FingerPdCascadeParams = dataclasses.field(default_factory=FingerPdCascadeParams)
    drive: FingerJointDriveParams = dataclasses.field(default_factory=FingerJointDriveParams)
    sensor: FingerTorqueSensorParams = dataclasses.field(
        default_factory=FingerTorqueSensorParams)
    driver: HandDriverParams = dataclasses.field(default_factory=HandDriverParams)
    check: FrictionConeGraspCheckParams = dataclasses.field(
        default_factory=FrictionConeGraspCheckParams)

    def check_values(self, where: str, key: str) -> None:
        for f in dataclasses.fields(self):
            getattr(self, f.name).check(where, f"{key}.{f.name}")


@dataclasses.dataclass
class HandHoldParams:
    """Gravity compensation + a weak joint PD that keeps the hand in its default posture."""
    stiffness: float = 0.5
    """N·m/rad toward the held (open) posture."""
    damping: float = 0.005
    """N·m·s/rad."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.stiffness", self.stiffness, low=0.0)
        check_number(where, f"{key}.damping", self.damping, low=0.0)


@dataclasses.dataclass
class HandDriver:
    """``drivers.hand``: which model instance is the hand, and exactly one driver kind."""
    model_instance: str = "hand5"
    cascade: typing.Optional[HandCascadeParams] = None
    hold: typing.Optional[HandHoldParams] = None

    def check(self, where: str, key: str) -> None:
        kind = one_kind(self, ("cascade", "hold"), where, key)
        config = getattr(self, kind)
        (config.check_values if kind == "cascade" else config.check)(where, f"{key}.{kind}")


def add_hand_driver(builder: DiagramBuilder, station, config: HandDriver) -> DriverPorts:
    """Adds the hand's driver inside the station. Exports (cascade): input ``command``
    (``[HandMode, grasp force N]``); outputs ``grasp_state``, ``contact_force``,
    ``force_angle``, ``force_error``, ``desired_force``, ``measured_torque``; both:
    ``state``."""
    plant = station.plant
    if config.cascade is not None:
        ports = _add_cascade(builder, station, config.cascade)
    else:
        ports = _add_hold(builder, station, config.hold)
    ports.outputs["state"] = plant.get_state_output_port(station.hand)
    return ports


def hand_model_url(station) -> str:
    """The model file of the station's hand (its directive's ``file``)."""
    scenario = station.scenario
    name = plant_name = station.plant.GetModelInstanceName(station.hand)
    flat = FlattenModelDirectives(ModelDirectives(directives=scenario.directives),
                                  _package_map()).directives
    for d in flat:
        if d.add_model is not None and d.add_model.name == plant_name:
            return d.add_model.file
    raise ScenarioError(f"{scenario.source}: drivers.hand.model_instance: no model named "
                        f"{name!r} in the directives")


def _package_map():
    from ..scenario import package_map
    return package_map()


def _add_cascade(builder, station, params: HandCascadeParams) -> DriverPorts:
    from ..station import make_parser
    plant, scenario = station.plant, station.scenario
    kinematics = HandKinematics(hand_model_url(station), make_parser)
    names = plant.GetPositionNames(station.hand, add_model_instance_prefix=False)
    if [n.removesuffix("_q") for n in names] != kinematics.joint_names:
        raise ScenarioError(f"{scenario.source}: drivers.hand: the hand's joints in the scene "
                            f"are not in the model's order")
    _check_hand_actuation(station)
    kp, kd = params.cascade.per_joint(kinematics.joint_names)
    c = params.cascade
    n = kinematics.num_joints
    driver = builder.AddNamedSystem("hand_driver", HandDriver(kinematics, kp, params.driver))
    cascade = builder.AddNamedSystem(
        "finger_pd_cascade", FingerPdCascade(kp, kd, c.k_t, c.k_j, c.period))
    drive = builder.AddNamedSystem("finger_joint_drive",
                                   FingerJointDrive(kinematics.effort, params.drive))
    sensor = builder.AddNamedSystem(
        "finger_torque_sensor",
        FingerTorqueSensor(n, params.sensor, scenario.simulation.seed))
    check = builder.AddNamedSystem("grasp_check",
                                   FrictionConeGraspCheck(kinematics, params.check))
    hand_state = plant.get_state_output_port(station.hand)
    builder.Connect(plant.get_generalized_contact_forces_output_port(station.hand),
                    sensor.get_input_port_generalized_contact_forces())
    builder.Connect(hand_state, cascade.get_input_port_estimated_state())
    builder.Connect(driver.get_output_port_desired_position(),
                    cascade.get_input_port_desired_position())
    builder.Connect(sensor.get_output_port_measured_torque(),
                    cascade.get_input_port_measured_torque())
    builder.Connect(cascade.get_output_port_commanded_torque(),
                    drive.get_input_port_commanded_torque())
    builder.Connect(drive.get_output_port_actuation(),
                    plant.get_actuation_input_port(station.hand))
    builder.Connect(hand_state, check.get_input_port_estimated_state())
    builder.Connect(sensor.get_output_port_measured_torque(),
                    check.get_input_port_measured_torque())
    builder.Connect(driver.get_output_port_desired_force(),
                    check.get_input_port_desired_force())
    return DriverPorts(
        inputs={"command": driver.get_input_port_hand_command()},
        outputs={"grasp_state": check.get_output_port_grasp_state(),
                 "contact_force": check.get_output_port_contact_force(),
                 "force_angle": check.get_output_port_force_angle(),
                 "force_error": check.get_output_port_force_error(),
                 "desired_force": driver.get_output_port_desired_force(),
                 "measured_torque": sensor.get_output_port_measured_torque()},
        systems={"kinematics": kinematics, "hand_driver": driver, "finger_pd_cascade": cascade,
                 "finger_joint_drive": drive, "finger_torque_sensor": sensor,
                 "grasp_check": check})


def _check_hand_actuation(station) -> None:
    """The hand's actuation input must be in the order of its joints (B = I)."""
    plant = station.plant
    hand_v = [plant.get_joint(j).velocity_start() for j in plant.GetJointIndices(station.hand)
              if plant.get_joint(j).num_velocities() == 1]
    actuated = [plant.get_joint_actuator(a).joint().velocity_start()
                for a in plant.GetJointActuatorIndices(station.hand)]
    if actuated != hand_v:
        raise ScenarioError(f"{station.scenario.source}: drivers.hand: the hand's actuators "
                            f"are not in the order of its joints")


def _add_hold(builder, station, params: HandHoldParams) -> DriverPorts:
    """Gravity compensation + joint PD toward the default (open) posture. The fingers'
    gravity torques depend on the arm's pose, so the law runs on the arm+hand controller
    plant; only its hand part is connected."""
    from ..station import make_robot_plant, robot_state_permutation
    plant = station.plant
    robot = make_robot_plant(station)
    n_arm = plant.num_positions(station.arm)
    n_hand = plant.num_positions(station.hand)
    q0 = np.concatenate([plant.GetPositions(plant.CreateDefaultContext(), i)
                         for i in (station.arm, station.hand)])
    gains = np.r_[np.zeros(n_arm), np.ones(n_hand)]
    kp, kd = params.stiffness * gains, params.damping * gains
    check_explicit_gains(robot, q0, kp, kd, station.scenario.plant_config.time_step,
                         station.scenario.source, "drivers.hand.hold")
    hold = builder.AddNamedSystem("hand_hold", JointHoldController(robot, kp, kd, q0))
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
    return DriverPorts(systems={"hand_hold": hold})
