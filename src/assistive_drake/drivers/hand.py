"""Hand drivers: the finger PD cascade with the friction-cone grasp check, or a hold.

``drivers: {hand: {model_instance: hand5, cascade: {...}}}`` or ``{hand: {hold: {...}}}``::

    hand.command ─▶ HandDriver ─q_fd─▶ FingerPdCascade ─τ_fm─▶ FingerJointDrive ─▶ plant (hand)
     (200 Hz)           │ f_fd            ▲ τ_f      (1 kHz)                      │
                        ▼                 └──── FingerTorqueSensor ◀─ contact τ ──┘
                 FrictionConeGraspCheck (200 Hz) ◀── τ_f, hand state ──▶ hand.grasp_state

The 1 kHz loop (cascade, drive, sensor, and the check's torque low-pass) is Drake's C++ blocks
by default (``cascade: {loop: linear}``: ``LinearSystem``, ``Saturation``, ``Multiplexer``,
generated from the same parameters by :mod:`assistive_drake.hand.finger_loop_blocks`), or the
Python systems (``loop: python``); both compute the same numbers.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import (Demultiplexer, LinearSystem, MatrixGain, Multiplexer,
                                        Saturation)

from ..control import JointHoldController
from ..control.joint_hold_blocks import add_joint_hold_blocks
from ..hand import (FingerJointDrive, FingerJointDriveParams, FingerPdCascade,
                    FingerPdCascadeParams, FingerTorqueSensor, FingerTorqueSensorParams,
                    FrictionConeGraspCheck, FrictionConeGraspCheckParams, HandDriverParams,
                    HandKinematics)
from ..hand import HandDriver as GraspPlanner  # the system; HandDriver here is the config
from ..hand.finger_loop_blocks import (cascade_state_space, drive_state_space, sensor_state_space,
                                       torque_filter_state_space)
from ..hand.finger_loop_rest import FingerLoopRest, finger_loop_rest
from ..hand.finger_torque_noise import FingerTorqueNoise
from ..hand.friction_cone_grasp_check import filter_factor
from ..robot_plant import flat_directives, make_robot_plant, robot_state_permutation
from ..validation import ScenarioError, check_choice, check_number
from .arm import check_explicit_gains
from .common import DriverPorts, one_kind

__all__ = ["FingerLoop", "HandCascadeParams", "HandDriver", "HandHoldParams", "LOOPS",
           "add_finger_loop", "add_hand_driver", "set_hand_at_rest"]


@dataclasses.dataclass(frozen=True)
class HandCascadeParams:
    """The five-finger hand's control stack (DLR paper §3.1, eqs. D8–D11)."""
    cascade: FingerPdCascadeParams = dataclasses.field(default_factory=FingerPdCascadeParams)
    drive: FingerJointDriveParams = dataclasses.field(default_factory=FingerJointDriveParams)
    sensor: FingerTorqueSensorParams = dataclasses.field(
        default_factory=FingerTorqueSensorParams)
    driver: HandDriverParams = dataclasses.field(default_factory=HandDriverParams)
    check: FrictionConeGraspCheckParams = dataclasses.field(
        default_factory=FrictionConeGraspCheckParams)
    loop: str = "linear"
    """The 1 kHz finger loop: ``linear`` (Drake's C++ blocks) or ``python`` (the
    FingerPdCascade, FingerJointDrive and FingerTorqueSensor systems)."""

    def check_values(self, where: str, key: str) -> None:
        for f in dataclasses.fields(self):
            if f.name != "loop":
                getattr(self, f.name).check(where, f"{key}.{f.name}")
        if self.loop not in LOOPS:
            raise ScenarioError(f"{where}: {key}.loop: expected one of {', '.join(LOOPS)}, "
                                f"got {self.loop!r}")
        periods = {self.cascade.period, self.drive.period, self.sensor.period, self.check.period}
        if len(periods) != 1:
            raise ScenarioError(f"{where}: {key}: the finger loop's periods (cascade, drive, "
                                f"sensor, check) must be equal, got {sorted(periods)}")


#: The finger loop's implementations (``cascade.loop``).
LOOPS = ("linear", "python")


@dataclasses.dataclass(frozen=True)
class HandHoldParams:
    """Gravity compensation + a weak joint PD that keeps the hand in its default posture."""
    stiffness: float = 0.5
    """N·m/rad toward the held (open) posture."""
    damping: float = 0.005
    """N·m·s/rad."""
    loop: str = "blocks"
    """``blocks``: the law in Drake's C++ blocks (:func:`~assistive_drake.control.
    joint_hold_blocks.add_joint_hold_blocks`); ``python``: the
    :class:`~assistive_drake.control.JointHoldController` LeafSystem (equal to 1e-9). The
    reach diagram takes 630 µs per simulated ms with the blocks against 679 with the
    LeafSystem (medians of four interleaved runs, each pair faster with the blocks)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.stiffness", self.stiffness, low=0.0)
        check_number(where, f"{key}.damping", self.damping, low=0.0)
        check_choice(where, f"{key}.loop", self.loop, ("blocks", "python"))


@dataclasses.dataclass(frozen=True)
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
    name = station.plant.GetModelInstanceName(station.hand)
    for d in flat_directives(scenario):
        if d.add_model is not None and d.add_model.name == name:
            return d.add_model.file
    raise ScenarioError(f"{scenario.source}: drivers.hand.model_instance: no model named "
                        f"{name!r} in the directives")


def _add_cascade(builder, station, params: HandCascadeParams) -> DriverPorts:
    plant, scenario = station.plant, station.scenario
    kinematics = HandKinematics(hand_model_url(station))
    names = plant.GetPositionNames(station.hand, add_model_instance_prefix=False)
    if [n.removesuffix("_q") for n in names] != kinematics.joint_names:
        raise ScenarioError(f"{scenario.source}: drivers.hand: the hand's joints in the scene "
                            f"are not in the model's order")
    kp, _ = params.cascade.per_joint(kinematics.joint_names)
    driver = builder.AddNamedSystem("hand_driver", GraspPlanner(kinematics, kp, params.driver))
    rest = set_hand_at_rest(station, params)
    hand_state = plant.get_state_output_port(station.hand)
    loop = add_finger_loop(builder, params, kinematics.joint_names, kinematics.effort,
                           scenario.simulation.seed, hand_state,
                           plant.get_generalized_contact_forces_output_port(station.hand),
                           rest)
    builder.Connect(loop.actuation, plant.get_actuation_input_port(station.hand))
    check = builder.AddNamedSystem("grasp_check", FrictionConeGraspCheck(
        kinematics, params.check, filtered_input=params.loop == "linear"))
    builder.Connect(driver.get_output_port_desired_position(), loop.desired_position)
    builder.Connect(hand_state, check.get_input_port_estimated_state())
    builder.Connect(loop.check_torque, check.get_input_port_measured_torque())
    builder.Connect(driver.get_output_port_desired_force(),
                    check.get_input_port_desired_force())
    return DriverPorts(
        inputs={"command": driver.get_input_port_hand_command()},
        outputs={"grasp_state": check.get_output_port_grasp_state(),
                 "contact_force": check.get_output_port_contact_force(),
                 "force_angle": check.get_output_port_force_angle(),
                 "force_error": check.get_output_port_force_error(),
                 "desired_force": driver.get_output_port_desired_force(),
                 "measured_torque": loop.measured_torque},
        systems={"kinematics": kinematics, "hand_driver": driver, "grasp_check": check,
                 **loop.systems})


def set_hand_at_rest(station, params: HandCascadeParams) -> FingerLoopRest:
    """The hand powered before the run: the finger loop of ``params`` at rest around the
    driver's first target (open, q_fd = 0) with the arm at its default posture. Makes that
    rest the plant's default hand posture (the controllers' rigid hand stays the open hand:
    :func:`~assistive_drake.station.make_robot_plant`) and returns it; calling it again
    returns the same. See :mod:`~assistive_drake.hand.finger_loop_rest`."""
    _check_hand_actuation(station)
    plant, hand = station.plant, station.hand
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(hand)
              if plant.get_joint(j).num_velocities() == 1]
    actuators = [plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices(hand)]
    where = f"{station.scenario.source}: drivers.hand.cascade"
    try:
        kp, _ = params.cascade.per_joint([j.name() for j in joints])
        rest = finger_loop_rest(plant, plant.CreateDefaultContext(), hand, kp,
                                params.cascade.k_t, np.zeros(len(joints)),
                                [a.effort_limit() for a in actuators])
    except ValueError as e:
        raise ScenarioError(f"{where}: {e}") from None
    plant.SetDefaultPositions(hand, rest.q)
    return rest


@dataclasses.dataclass
class FingerLoop:
    """The 1 kHz finger loop's ports (:func:`add_finger_loop`)."""
    desired_position: InputPort
    """q_fd (the hand driver's output)."""
    actuation: OutputPort
    """The drives' torque (the plant's hand actuation)."""
    measured_torque: OutputPort
    """τ_f, the torque sensors' reading."""
    check_torque: OutputPort
    """What the grasp check reads: τ_f (``python``) or τ_f low-passed (``linear``, for a
    check built with ``filtered_input=True``)."""
    systems: dict


def add_finger_loop(builder: DiagramBuilder, params: HandCascadeParams, joint_names, effort,
                    seed: int, hand_state: OutputPort, contact_forces: OutputPort,
                    rest: FingerLoopRest | None = None) -> FingerLoop:
    """Adds the finger loop (cascade D8–D9, drive lag, torque sensor) of ``params.loop``
    reading the hand's ``[q; v]`` and generalized contact forces; ``effort`` the drives'
    limits, ``seed`` the sensor noise's. ``rest``: the loop starts at rest there (its
    torques; default: all states zero, the hand unpowered)."""
    add = _add_linear_loop if params.loop == "linear" else _add_python_loop
    return add(builder, params, joint_names, np.asarray(effort, dtype=float), int(seed),
               hand_state, contact_forces, rest)


def _add_python_loop(builder, params, joint_names, effort, seed, hand_state,
                     contact, rest) -> FingerLoop:
    """FingerPdCascade, FingerJointDrive, FingerTorqueSensor (Python systems)."""
    c = params.cascade
    kp, kd = c.per_joint(joint_names)
    cascade = builder.AddNamedSystem("finger_pd_cascade", FingerPdCascade(
        kp, kd, c.k_t, c.k_j, c.period, None if rest is None else rest.tau_fd))
    drive = builder.AddNamedSystem("finger_joint_drive", FingerJointDrive(
        effort, params.drive, None if rest is None else rest.tau))
    sensor = builder.AddNamedSystem("finger_torque_sensor",
                                    FingerTorqueSensor(len(kp), params.sensor, seed))
    builder.Connect(contact, sensor.get_input_port_generalized_contact_forces())
    builder.Connect(hand_state, cascade.get_input_port_estimated_state())
    builder.Connect(sensor.get_output_port_measured_torque(),
                    cascade.get_input_port_measured_torque())
    builder.Connect(cascade.get_output_port_commanded_torque(),
                    drive.get_input_port_commanded_torque())
    measured = sensor.get_output_port_measured_torque()
    return FingerLoop(cascade.get_input_port_desired_position(),
                      drive.get_output_port_actuation(), measured, measured,
                      {"finger_pd_cascade": cascade, "finger_joint_drive": drive,
                       "finger_torque_sensor": sensor})


def _add_linear_loop(builder, params, joint_names, effort, seed, hand_state,
                     contact, rest) -> FingerLoop:
    """The same loop from Drake's C++ blocks (:mod:`~assistive_drake.hand.finger_loop_blocks`):

    [q; v], q_fd, τ_f ─▶ finger_pd_cascade_inputs (Multiplexer) ─▶ finger_pd_cascade
    (LinearSystem) ─▶ finger_drive_limit (Saturation) ─▶ finger_joint_drive (LinearSystem) ─▶
    actuation; contact τ (, finger_torque_noise) ─▶ finger_torque_sensor (LinearSystem) ─▶ τ_f
    ─▶ finger_torque_filter (LinearSystem, the grasp check's low-pass).
    """
    c = params.cascade
    kp, kd = c.per_joint(joint_names)
    n, h = len(kp), c.period
    mux = builder.AddNamedSystem("finger_pd_cascade_inputs", Multiplexer([2 * n, n, n]))
    cascade = builder.AddNamedSystem("finger_pd_cascade", LinearSystem(
        *cascade_state_space(kp, kd, c.k_t, c.k_j, h), time_period=h))
    limit = builder.AddNamedSystem("finger_drive_limit", Saturation(-effort, effort))
    drive = builder.AddNamedSystem("finger_joint_drive", LinearSystem(
        *drive_state_space(n, params.drive.time_constant, h), time_period=h))
    sigma = params.sensor.noise_std
    sensor = builder.AddNamedSystem("finger_torque_sensor", LinearSystem(
        *sensor_state_space(n, sigma), time_period=h))
    torque_filter = builder.AddNamedSystem("finger_torque_filter", LinearSystem(
        *torque_filter_state_space(n, filter_factor(params.check)), time_period=h))
    if rest is not None:  # [τ_fm; τ_f(k−1)] and the drive's τ (sensor, filter: τ_f = 0)
        cascade.configure_default_state(np.r_[rest.tau, np.zeros(n)])
        drive.configure_default_state(rest.tau)
    systems = {"finger_pd_cascade_inputs": mux, "finger_pd_cascade": cascade,
               "finger_drive_limit": limit, "finger_joint_drive": drive,
               "finger_torque_sensor": sensor, "finger_torque_filter": torque_filter}
    if sigma > 0:
        noise = builder.AddNamedSystem("finger_torque_noise",
                                       FingerTorqueNoise(n, params.sensor, seed))
        sensor_in = builder.AddNamedSystem("finger_torque_sensor_inputs", Multiplexer([n, n]))
        builder.Connect(contact, sensor_in.get_input_port(0))
        builder.Connect(noise.get_output_port_noise(), sensor_in.get_input_port(1))
        builder.Connect(sensor_in.get_output_port(0), sensor.get_input_port())
        systems.update(finger_torque_noise=noise, finger_torque_sensor_inputs=sensor_in)
    else:
        builder.Connect(contact, sensor.get_input_port())
    builder.Connect(hand_state, mux.get_input_port(0))
    builder.Connect(sensor.get_output_port(), mux.get_input_port(2))
    builder.Connect(mux.get_output_port(0), cascade.get_input_port())
    builder.Connect(cascade.get_output_port(), limit.get_input_port())
    builder.Connect(limit.get_output_port(), drive.get_input_port())
    builder.Connect(sensor.get_output_port(), torque_filter.get_input_port())
    return FingerLoop(mux.get_input_port(1), drive.get_output_port(), sensor.get_output_port(),
                      torque_filter.get_output_port(), systems)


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
    if params.loop == "blocks":
        blocks = add_joint_hold_blocks(builder, robot, kp, kd, q0, "hand_hold")
        hold, hold_input, hold_output = (blocks.systems["actuation"], blocks.estimated_state,
                                         blocks.actuation)
    else:
        hold = builder.AddNamedSystem("hand_hold", JointHoldController(robot, kp, kd, q0))
        hold_input = hold.get_input_port_estimated_state()
        hold_output = hold.get_output_port_actuation()
    mux = builder.AddNamedSystem("hand_hold_state_mux",
                                 Multiplexer([plant.num_multibody_states(station.arm),
                                              plant.num_multibody_states(station.hand)]))
    builder.Connect(plant.get_state_output_port(station.arm), mux.get_input_port(0))
    builder.Connect(plant.get_state_output_port(station.hand), mux.get_input_port(1))
    reorder = builder.AddNamedSystem("hand_hold_state",
                                     MatrixGain(robot_state_permutation(station)))
    builder.Connect(mux.get_output_port(0), reorder.get_input_port())
    builder.Connect(reorder.get_output_port(), hold_input)
    split = builder.AddNamedSystem("hand_hold_actuation", Demultiplexer([n_arm, n_hand]))
    builder.Connect(hold_output, split.get_input_port(0))
    builder.Connect(split.get_output_port(1), plant.get_actuation_input_port(station.hand))
    return DriverPorts(systems={"hand_hold": hold})
