"""The slip diagram: the UCF-MANUS slip-adaptive regrasp of a bottle with a parallel gripper.

Scene (``models/slip.dmd.yaml``): the 0.5 L bottle stands on the table; the ``gripper2``
parallel gripper (anti-slip pads) holds it from the side at mid-height. There is no arm: the
gripper hangs from a vertical lift (a prismatic joint ``lift_z`` from the frame ``lift_base``
to a 1 kg carriage, the gripper's ``mount`` welded to it), which this module adds to the plant
because model directives cannot add a prismatic joint. The lift is a stiff Drake PD actuator
that follows a minimum-jerk rise of ``lift.height_m`` in ``lift.duration_s`` starting at
``lift.start_s`` (5 s: the paper's lift at ≈ 5 s). So the fingers move up and the bottle comes
along only if friction carries its weight: with too little grip the pads slide up along the
bottle, which stays on the table. Signal flow::

    plant ─generalized contact forces─▶ FingerForceSensor ─F_a─▶ ┐
    plant ─body poses, velocities─────▶ SlipSensor ────────v───▶ grasp_controller ─v_g─▶
        GripperDrive ─finger set points─▶ plant (finger PD servos)
    lift_trajectory ─[z, ż]─▶ plant (lift PD)

``task.controller`` picks ``grasp_controller``: ``adaptive`` (the Lyapunov law,
:class:`~assistive_drake.hand.SlipAdaptiveGraspController`), ``fixed`` (hold
``systems.fixed.force_N`` = 1.05 N) or ``squeeze`` (hold the finger drive's maximum force).

Contact: hydroelastic with the ``similar`` discrete approximation (Hunt–Crossley dissipation
of the models, solved by Drake's SAP solver): under SAP, which ignores the models'
Hunt–Crossley dissipation and uses its default relaxation time, a pad sliding along the bottle
at more than ≈ 2 cm/s sets the bottle rattling between the pads at a 1 ms step (not at
0.25 ms), a numerical artefact. The stiction tolerance is 1e-5 m/s: with Drake's default
1e-4 a held bottle creeps at ≈ 0.3 mm/s, close to the slip sensor's 0.5 mm/s resolution.
"""

import dataclasses

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import (AddMultibodyPlant, CalcContactFrictionFromSurfaceProperties,
                                     CoulombFriction)
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..analysis.slip_plots import plot_slip_run
from ..build import BuiltDiagram, add_meshcat
from ..hand.finger_force_sensor import FingerForceSensor, FingerForceSensorParams
from ..hand.gripper_drive import GripperDrive, GripperDriveParams
from ..hand.gripper_force_controller import GripperForceController, GripperForceParams
from ..hand.slip_adaptive_grasp_controller import (SlipAdaptiveGraspController,
                                                   SlipAdaptiveGraspParams)
from ..hand.slip_sensor import SlipSensor, SlipSensorParams
from ..scenario import BOTTLE_FILL_MASS_KG, Scenario, ScenarioError
from ..station import Station, make_parser
from ..validation import check_choice, check_number

__all__ = ["CONTROLLERS", "SCHEMA", "SlipLiftParams", "SlipScenario", "SlipSystems", "SlipTask",
           "add_arguments", "add_slip_station", "apply_arguments", "build", "check",
           "min_holding_force", "pad_friction"]

CONTROLLERS = ("adaptive", "fixed", "squeeze")


@dataclasses.dataclass
class SlipLiftParams:
    """The vertical lift the gripper hangs from, and its motion."""
    base_frame: str = "lift_base"
    """Frame (a directive's ``add_frame`` on the world) where the carriage sits at z = 0."""
    carriage_mass_kg: float = 1.0
    kp: float = 1.0e5
    """Stiffness of the lift's PD actuator, N/m."""
    kd: float = 2.0e3
    """Damping of the lift's PD actuator, N·s/m."""
    start_s: float = 5.0
    """When the lift starts, s."""
    height_m: float = 0.10
    """How far it lifts, m."""
    duration_s: float = 2.0
    """How long the minimum-jerk rise takes, s (peak speed 1.875·height/duration)."""

    def check(self, where: str, key: str) -> None:
        for name in ("carriage_mass_kg", "kp", "duration_s"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        check_number(where, f"{key}.kd", self.kd, low=0.0)
        check_number(where, f"{key}.start_s", self.start_s, low=0.0)
        check_number(where, f"{key}.height_m", self.height_m, low=0.0, high=0.5)


@dataclasses.dataclass
class SlipSystems:
    adaptive: SlipAdaptiveGraspParams = dataclasses.field(
        default_factory=SlipAdaptiveGraspParams)
    fixed: GripperForceParams = dataclasses.field(
        default_factory=lambda: GripperForceParams(force_N=1.05))
    squeeze: GripperForceParams = dataclasses.field(
        default_factory=lambda: GripperForceParams(force_N=0.0))
    force_sensor: FingerForceSensorParams = dataclasses.field(
        default_factory=FingerForceSensorParams)
    slip_sensor: SlipSensorParams = dataclasses.field(default_factory=SlipSensorParams)
    drive: GripperDriveParams = dataclasses.field(default_factory=GripperDriveParams)
    lift: SlipLiftParams = dataclasses.field(default_factory=SlipLiftParams)


@dataclasses.dataclass
class SlipTask:
    controller: str = "adaptive"
    """``adaptive`` (the slip-adaptive law), ``fixed`` (systems.fixed.force_N) or ``squeeze``
    (the finger drive's maximum force)."""
    settle_s: float = 0.25
    """``final_force_N`` etc. average the last this many seconds of the run."""


@dataclasses.dataclass
class SlipScenario(Scenario):
    diagram: str = "slip"
    arm_model: str = ""
    hand_model: str = "gripper2"
    systems: SlipSystems = dataclasses.field(default_factory=SlipSystems)
    task: SlipTask = dataclasses.field(default_factory=SlipTask)


SCHEMA = SlipScenario


def check(scenario: SlipScenario, where: str) -> None:
    s = scenario.systems
    s.adaptive.check(where, "systems.adaptive")
    s.fixed.check(where, "systems.fixed")
    s.squeeze.check(where, "systems.squeeze")
    s.force_sensor.check(where, "systems.force_sensor")
    s.slip_sensor.check(where, "systems.slip_sensor")
    s.drive.check(where, "systems.drive")
    s.lift.check(where, "systems.lift")
    check_choice(where, "task.controller", scenario.task.controller, CONTROLLERS)
    check_number(where, "task.settle_s", scenario.task.settle_s, low=0.0, low_open=True)
    if scenario.arm_model:
        raise ScenarioError(f"{where}: arm_model: the slip rig has no arm (the gripper hangs "
                            f"from a lift), expected '', got {scenario.arm_model!r}")
    if not scenario.hand_model:
        raise ScenarioError(f"{where}: hand_model: expected the gripper's model instance")
    if s.fixed.force_N <= 0:
        raise ScenarioError(f"{where}: systems.fixed.force_N: expected a force > 0 N")


def add_arguments(parser) -> None:
    """Options of ``assistive-drake run slip``."""
    parser.add_argument("--bottle", choices=tuple(BOTTLE_FILL_MASS_KG), default=None,
                        help="bottle fill (default: the scenario's bottle.fill)")
    parser.add_argument("--controller", choices=CONTROLLERS, default=None,
                        help="grasp law: adaptive (slip-adaptive), fixed (1.05 N) or squeeze "
                             "(maximum force) (default: the scenario's task.controller)")
    parser.add_argument("--force-bias", type=float, default=None, metavar="B",
                        help="calibration error of the force sensor's gain, e.g. 0.2 reads "
                             "20%% high (default: the scenario's)")
    parser.add_argument("--lift-start", type=float, default=None, metavar="S",
                        help="when the lift starts, s (default: the scenario's, 5 s)")


def apply_arguments(scenario: SlipScenario, args) -> None:
    where = scenario.source or scenario.name
    if args.bottle is not None:
        scenario.bottle.fill = args.bottle
    if args.controller is not None:
        scenario.task.controller = args.controller
    if args.force_bias is not None:
        scenario.systems.force_sensor.gain_bias = args.force_bias
        check_number(where, "--force-bias", args.force_bias, low=-1.0, low_open=True)
    if args.lift_start is not None:
        check_number(where, "--lift-start", args.lift_start, low=0.0)
        scenario.systems.lift.start_s = args.lift_start


# The plant ------------------------------------------------------------------------------------

def add_slip_station(builder: DiagramBuilder, scenario: SlipScenario):
    """The plant of the slip rig: the directives plus the lift. Returns ``(station, lift)``.

    Like :func:`~assistive_drake.station.add_station` (plant ``plant``, ``scene_graph``, the
    directives, a Station with ``arm=None``, ``hand`` = the gripper), but before finalizing it
    adds the model instance ``lift``: a carriage on a prismatic joint ``lift_z`` (along world
    z, from ``systems.lift.base_frame``) with a PD actuator, the gripper's ``mount`` welded to
    the carriage; and it gives the gripper's finger actuators the drive's servo gains.
    """
    s = scenario.systems
    where = scenario.source or scenario.name
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                               make_parser(plant))
    except Exception as e:
        raise ScenarioError(f"{where}: directives: {' '.join(str(e).split())}") from None
    for key, name in (("hand_model", scenario.hand_model),
                      ("bottle.model_instance", scenario.bottle.model_instance)):
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"{where}: {key}: no model instance named '{name}' in the "
                                f"directives")
    gripper = plant.GetModelInstanceByName(scenario.hand_model)
    bottle = plant.GetModelInstanceByName(scenario.bottle.model_instance)
    if not plant.HasFrameNamed(s.lift.base_frame):
        raise ScenarioError(f"{where}: systems.lift.base_frame: no frame named "
                            f"'{s.lift.base_frame}' in the directives")
    base = plant.GetFrameByName(s.lift.base_frame)
    if base.body().index() != plant.world_body().index():
        raise ScenarioError(f"{where}: systems.lift.base_frame: '{s.lift.base_frame}' must be "
                            f"fixed to the world")
    X_WB = base.GetFixedPoseInBodyFrame()
    lift = plant.AddModelInstance("lift")
    carriage = plant.AddRigidBody(
        "lift_carriage", lift,
        SpatialInertia.SolidBoxWithMass(s.lift.carriage_mass_kg, 0.06, 0.06, 0.06))
    axis_B = X_WB.rotation().inverse() @ np.array([0.0, 0.0, 1.0])
    joint = plant.AddJoint(PrismaticJoint("lift_z", base, carriage.body_frame(), axis_B))
    plant.AddJointActuator("lift_z", joint).set_controller_gains(
        PdControllerGains(p=s.lift.kp, d=s.lift.kd))
    plant.WeldFrames(carriage.body_frame(), plant.GetFrameByName("mount", gripper))
    # (Before Finalize the per-instance index queries are empty: filter the full list.)
    fingers = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
               if plant.get_joint_actuator(i).model_instance() == gripper]
    if not fingers:
        raise ScenarioError(f"{where}: hand_model: '{scenario.hand_model}' has no actuators")
    for actuator in fingers:
        actuator.set_controller_gains(PdControllerGains(p=s.drive.finger_kp,
                                                        d=s.drive.finger_kd))
    plant.Finalize()
    station = Station(scenario=scenario, plant=plant, scene_graph=scene_graph, arm=None,
                      hand=gripper, bottle=bottle)
    return station, lift


def pad_friction(station: Station, pad_body: str = "left_finger") -> float:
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
    pad = mu(plant.GetBodyByName(pad_body, station.hand))
    bottle = mu(plant.get_body(bottle_index))
    return CalcContactFrictionFromSurfaceProperties(pad, bottle).dynamic_friction()


def min_holding_force(station: Station, context: Context | None = None) -> dict:
    """The physical minimum grip force m·g/(2μ_c) of the two-pad grasp, from the model.

    ``context``: a plant context (with the bottle's fill applied); default: the scenario's.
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


def lift_trajectory(lift: SlipLiftParams) -> PiecewisePolynomial:
    """Minimum-jerk rise z(t) = H(10s³ − 15s⁴ + 6s⁵), s = (t − t₀)/T, held before and after."""
    H, T, t0 = lift.height_m, lift.duration_s, lift.start_s
    rise = Polynomial([0.0, 0.0, 0.0, 10 * H / T**3, -15 * H / T**4, 6 * H / T**5])
    segments = [np.array([[rise]]), np.array([[Polynomial([H])]])]
    breaks = [t0, t0 + T, t0 + T + 1e6]
    if t0 > 0:
        segments.insert(0, np.array([[Polynomial([0.0])]]))
        breaks.insert(0, 0.0)
    return PiecewisePolynomial(segments, breaks)


# The diagram ----------------------------------------------------------------------------------

def _finger_setup(station: Station):
    """Initial finger positions (the drive's set points), joint range, effort limit."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(station.hand)]
    q0 = [plant.GetPositions(context)[a.joint().position_start()] for a in actuators]
    lo = max(a.joint().position_lower_limits()[0] for a in actuators)
    hi = min(a.joint().position_upper_limits()[0] for a in actuators)
    effort = min(a.effort_limit() for a in actuators)
    return q0, lo, hi, effort


def _add_controller(builder, scenario: SlipScenario, effort_limit: float):
    s, kind = scenario.systems, scenario.task.controller
    if kind == "adaptive":
        controller = SlipAdaptiveGraspController(s.adaptive)
    else:
        params = s.fixed if kind == "fixed" else s.squeeze
        force = params.force_N if params.force_N > 0 else effort_limit
        controller = GripperForceController(force, params)
    return builder.AddNamedSystem("grasp_controller", controller)


def build(scenario: SlipScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Plant with the lift + sensors + ``grasp_controller`` + drive + logs (+ Meshcat)."""
    s = scenario.systems
    builder = DiagramBuilder()
    station, lift = add_slip_station(builder, scenario)
    plant = station.plant
    seeds = scenario.rng().integers(0, 2**31 - 1, size=2)
    (b,) = plant.GetBodyIndices(station.bottle)
    bottle_body = plant.get_body(b)

    force_sensor = builder.AddNamedSystem(
        "finger_force_sensor",
        FingerForceSensor(plant, station.hand, s.force_sensor, seed=int(seeds[0])))
    builder.Connect(plant.get_generalized_contact_forces_output_port(station.hand),
                    force_sensor.get_input_port_generalized_contact_forces())
    slip_sensor = builder.AddNamedSystem(
        "slip_sensor", SlipSensor(plant, bottle_body, station.hand, s.slip_sensor,
                                  seed=int(seeds[1])))
    builder.Connect(plant.get_body_poses_output_port(), slip_sensor.get_input_port_body_poses())
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    slip_sensor.get_input_port_body_spatial_velocities())
    builder.Connect(plant.get_generalized_contact_forces_output_port(station.hand),
                    slip_sensor.get_input_port_generalized_contact_forces())

    q0, q_lo, q_hi, effort = _finger_setup(station)
    controller = _add_controller(builder, scenario, effort)
    builder.Connect(force_sensor.get_output_port_measured_force(),
                    controller.get_input_port_applied_force())
    if scenario.task.controller == "adaptive":
        builder.Connect(slip_sensor.get_output_port_slip_velocity(),
                        controller.get_input_port_slip_velocity())
    drive = builder.AddNamedSystem("gripper_drive", GripperDrive(q0, q_lo, q_hi, s.drive))
    builder.Connect(controller.get_output_port_finger_velocity(),
                    drive.get_input_port_finger_velocity())
    builder.Connect(drive.get_output_port_desired_state(),
                    plant.get_desired_state_input_port(station.hand))
    lift_source = builder.AddNamedSystem(
        "lift_trajectory", TrajectorySource(lift_trajectory(s.lift), output_derivative_order=1))
    builder.Connect(lift_source.get_output_port(), plant.get_desired_state_input_port(lift))
    # Gravity feed-forward of the lift (carriage + gripper), so that it does not sag at t = 0.
    carried = s.lift.carriage_mass_kg + sum(
        plant.get_body(i).default_mass() for i in plant.GetBodyIndices(station.hand))
    g = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    lift_ff = builder.AddNamedSystem("lift_feedforward", ConstantVectorSource([carried * g]))
    builder.Connect(lift_ff.get_output_port(), plant.get_actuation_input_port(lift))

    logs = {}
    for name, port, period in (
            ("contact_force", plant.get_generalized_contact_forces_output_port(station.hand),
             0.001),
            ("measured_force", force_sensor.get_output_port_measured_force(), 0.001),
            ("desired_force", controller.get_output_port_desired_force(), 0.001),
            ("slip_velocity", slip_sensor.get_output_port_slip_velocity(), 0.001),
            ("true_slip_velocity", slip_sensor.get_output_port_true_slip_velocity(), 0.001),
            ("finger_command", drive.get_output_port_desired_state(), 0.001),
            ("plant_state", plant.get_state_output_port(), 0.01)):
        logs[name] = LogVectorOutput(port, builder, publish_period=period)
        logs[name].set_name(f"{name}_log")
    if scenario.task.controller == "adaptive":
        logs["estimates"] = LogVectorOutput(controller.get_output_port_estimates(), builder,
                                            publish_period=0.001)
        logs["estimates"].set_name("estimates_log")
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "slip")
    built = BuiltDiagram(
        diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
        visualizer=visualizer,
        notes=[f"slip rig: {scenario.task.controller} grasp of the {scenario.bottle.fill} "
               f"bottle, lift at {s.lift.start_s:g} s"])
    built.logs = logs
    built.lift = lift
    built.force_sensor = force_sensor
    built.slip_sensor = slip_sensor
    built.controller = controller
    built.run_data = lambda context: run_data(built, context)
    built.metrics = lambda initial, final: _metrics(built, final)
    built.figure = lambda context: _figure(built, context)
    return built


# Measuring a run ------------------------------------------------------------------------------

def run_data(built: BuiltDiagram, context: Context) -> dict:
    """The run's signals as arrays (from the loggers in ``context``, the final context)."""
    logs, station = built.logs, built.station
    plant = station.plant

    def log(name):
        found = logs[name].FindLog(context)
        return found.sample_times(), found.data()

    t, contact = log("contact_force")
    n = t.size
    data = {"t": t, "applied_force": built.force_sensor.true_force(contact.T),
            "measured_force": log("measured_force")[1][0, :n],
            "desired_force": log("desired_force")[1][0, :n],
            "slip_velocity": log("slip_velocity")[1][0, :n],
            "true_slip_velocity": log("true_slip_velocity")[1][0, :n],
            "finger_command": log("finger_command")[1][0, :n]}
    if "estimates" in logs:
        data["estimates"] = log("estimates")[1][:, :n]
    dt = np.diff(t, prepend=t[0])
    data["slip_distance"] = np.cumsum(data["true_slip_velocity"] * dt)
    t_x, x = log("plant_state")
    scratch = plant.CreateDefaultContext()
    (b,) = plant.GetBodyIndices(station.bottle)
    bottle = plant.get_body(b)
    pad = plant.GetFrameByName(built.scenario.systems.slip_sensor.finger_frame, station.hand)
    bottle_z, pad_z = [], []
    for k in range(x.shape[1]):
        plant.SetPositionsAndVelocities(scratch, x[:, k])
        bottle_z.append(bottle.EvalPoseInWorld(scratch).translation()[2])
        pad_z.append(pad.CalcPoseInWorld(scratch).translation()[2])
    data["t_state"] = t_x
    data["bottle_z"] = np.array(bottle_z) - bottle_z[0]
    data["gripper_z"] = np.array(pad_z) - pad_z[0]
    return data


def _dropped(built: BuiltDiagram, data: dict) -> bool:
    """The bottle did not come up with the gripper: it rose less than half the lift."""
    lifted = lift_trajectory(built.scenario.systems.lift).value(float(data["t"][-1]))[0, 0]
    return bool(lifted > 0.01 and data["bottle_z"][-1] < 0.5 * lifted)


def _event_times(built: BuiltDiagram, data: dict) -> dict:
    """Slip detection (first non-zero reading after the lift starts) and arrest (the true slip
    velocity stays within the sensor's resolution for the rest of the run, ≥ 0.2 s)."""
    lift = built.scenario.systems.lift
    deadband = built.scenario.systems.slip_sensor.deadband
    t, v_meas, v_true = data["t"], data["slip_velocity"], data["true_slip_velocity"]
    after = t >= lift.start_s
    hits = np.flatnonzero(after & np.isfinite(v_meas) & (np.abs(np.nan_to_num(v_meas)) > 0))
    detected = float(t[hits[0]]) if hits.size else None
    slipping = np.flatnonzero(after & (np.abs(v_true) > deadband))
    arrested = None
    if _dropped(built, data) or t[-1] < lift.start_s:
        arrested = None
    elif not slipping.size:
        arrested = float(lift.start_s)
    elif t[-1] - t[slipping[-1]] >= 0.2:
        arrested = float(t[slipping[-1]])
    return {"detected": detected, "arrested": arrested}


def _metrics(built: BuiltDiagram, context: Context) -> dict:
    scenario, station = built.scenario, built.station
    lift = scenario.systems.lift
    data = run_data(built, context)
    t = data["t"]
    plant_context = station.plant.GetMyContextFromRoot(context)
    out = {"controller": scenario.task.controller, "bottle_fill": scenario.bottle.fill,
           "slip_sensor_deadband_m_per_s": scenario.systems.slip_sensor.deadband,
           "force_sensor_gain_bias": scenario.systems.force_sensor.gain_bias,
           "lift_start_s": lift.start_s}
    out.update(min_holding_force(station, plant_context))
    settle = t >= t[-1] - scenario.task.settle_s
    out["final_force_N"] = float(np.mean(data["applied_force"][settle]))
    out["final_force_measured_N"] = float(np.nanmean(data["measured_force"][settle]))
    out["final_desired_force_N"] = float(np.mean(data["desired_force"][settle]))
    out["final_force_over_min"] = out["final_force_N"] / out["min_holding_force_N"]
    out["max_force_N"] = float(np.max(data["applied_force"]))
    events = _event_times(built, data)
    out["slip_detected_s"] = events["detected"]
    out["slip_arrested_s"] = events["arrested"]
    out["lift_to_detection_s"] = (None if events["detected"] is None
                                  else events["detected"] - lift.start_s)
    out["lift_to_arrest_s"] = (None if events["arrested"] is None
                               else events["arrested"] - lift.start_s)
    s = data["slip_distance"]
    s0 = float(np.interp(lift.start_s, t, s)) if t[-1] >= lift.start_s else float(s[-1])
    t_stop = events["arrested"] if events["arrested"] is not None else float(t[-1])
    out["slip_distance_m"] = float(np.interp(t_stop, t, s)) - s0
    out["creep_after_arrest_m"] = (float(s[-1] - np.interp(t_stop, t, s))
                                   if events["arrested"] is not None else None)
    out["final_slip_velocity_m_per_s"] = float(np.mean(data["true_slip_velocity"][settle]))
    out["gripper_lift_m"] = float(data["gripper_z"][-1])
    out["bottle_lift_m"] = float(data["bottle_z"][-1])
    out["dropped"] = _dropped(built, data)
    if "estimates" in data:
        W, mu, kappa, th1, th2 = data["estimates"][:, -1]
        out["estimates_final"] = {"W_hat_N": float(W), "mu_hat": float(mu),
                                  "kappa_hat_N_per_m": float(kappa),
                                  "theta_hat": [float(th1), float(th2)]}
    return out


def _figure(built: BuiltDiagram, context: Context) -> Figure:
    scenario, station = built.scenario, built.station
    data = run_data(built, context)
    events = _event_times(built, data)
    minimum = min_holding_force(station, station.plant.GetMyContextFromRoot(context))
    return plot_slip_run(
        data["t"], data["applied_force"], data["measured_force"], data["desired_force"],
        data["slip_velocity"], data["true_slip_velocity"], data["slip_distance"],
        data["t_state"], data["bottle_z"], data["gripper_z"],
        min_force=minimum["min_holding_force_N"],
        deadband=scenario.systems.slip_sensor.deadband,
        lift_start=scenario.systems.lift.start_s, detected=events["detected"],
        arrested=events["arrested"],
        title=f"{scenario.name}: {scenario.task.controller} grasp, {scenario.bottle.fill} "
              f"bottle ({minimum['bottle_mass_kg']:.2f} kg)")
