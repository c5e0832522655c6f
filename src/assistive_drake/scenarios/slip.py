"""The slip diagram: the UCF-MANUS slip-adaptive regrasp of a bottle with a parallel gripper.

The ``gripper2`` gripper (``models/slip.dmd.yaml``) holds the 0.5 L bottle standing on the
table from the side. No arm: the gripper hangs from a vertical lift that the station's
``pre_finalize`` hook adds (directives cannot add a prismatic joint): a carriage on
``lift_z`` with a stiff PD actuator, rising ``lift.height_m`` with minimum jerk from
``lift.start_s`` (5 s, as the paper). The bottle comes along only if friction carries its
weight. The station's gripper driver (``drivers.gripper``: ``slip_adaptive``, ``fixed`` or
``squeeze``, :mod:`assistive_drake.drivers.gripper`) holds it::

    lift_trajectory ─[z, ż]─▶ station.lift.desired_state   (the plant's PD on lift_z)
    lift_feedforward ─m·g──▶ station.lift.actuation
    gripper_command ─0─────▶ station.gripper.command

Contact: hydroelastic, ``similar`` approximation (under ``sap`` a pad sliding faster than
≈ 2 cm/s sets the bottle rattling at 1 ms); stiction tolerance 1e-5 m/s (with Drake's 1e-4 a
held bottle creeps at ≈ 0.3 mm/s, near the slip sensor's 0.5 mm/s resolution). The bottle's
fill is a parameter of the context.
"""

import dataclasses

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..analysis.slip_plots import plot_slip_run, slip_distances, slip_events
from ..drivers.gripper import min_holding_force
from ..parts import BuiltDiagram, add_logs, finish
from ..bottle import BOTTLE_FILL_MASS_KG
from ..scenario import Scenario, ScenarioError
from ..station import add_station
from ..validation import check_number

__all__ = ["CONTROLLERS", "SCHEMA", "SlipLiftParams", "SlipScenario", "SlipTask",
           "add_arguments", "add_lift", "apply_arguments", "build", "check",
           "lift_trajectory", "run_data"]

#: ``--controller`` → the gripper driver's kind.
CONTROLLERS = {"adaptive": "slip_adaptive", "fixed": "fixed", "squeeze": "squeeze"}


@dataclasses.dataclass(frozen=True)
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


@dataclasses.dataclass(frozen=True)
class SlipTask:
    settle_s: float = 0.25
    """``final_force_N`` etc. average the last this many seconds of the run."""


@dataclasses.dataclass(frozen=True)
class SlipScenario(Scenario):
    diagram: str = "slip"
    lift: SlipLiftParams = dataclasses.field(default_factory=SlipLiftParams)
    task: SlipTask = dataclasses.field(default_factory=SlipTask)


SCHEMA = SlipScenario


def check(scenario: SlipScenario, where: str) -> None:
    d = scenario.drivers
    if d.gripper is None:
        raise ScenarioError(f"{where}: drivers.gripper: the slip rig needs the gripper's "
                            f"driver (slip_adaptive, fixed or squeeze)")
    for role in ("arm", "hand"):
        if getattr(d, role) is not None:
            raise ScenarioError(f"{where}: drivers.{role}: the slip rig has no {role} (the "
                                f"gripper hangs from a lift)")
    scenario.lift.check(where, "lift")
    check_number(where, "task.settle_s", scenario.task.settle_s, low=0.0, low_open=True)


def add_arguments(parser) -> None:
    """Options of ``assistive-drake run slip``."""
    parser.add_argument("--bottle", choices=tuple(BOTTLE_FILL_MASS_KG), default=None,
                        help="bottle fill (default: the scenario's bottle.fill)")
    parser.add_argument("--controller", choices=tuple(CONTROLLERS), default=None,
                        help="grasp law: adaptive (slip-adaptive), fixed (1.05 N) or squeeze "
                             "(maximum force) (default: the scenario's drivers.gripper)")
    parser.add_argument("--force-bias", type=float, default=None, metavar="B",
                        help="calibration error of the force sensor's gain, e.g. 0.2 reads "
                             "20%% high (default: the scenario's)")
    parser.add_argument("--lift-start", type=float, default=None, metavar="S",
                        help="when the lift starts, s (default: the scenario's, 5 s)")


def _with_gripper(scenario: SlipScenario, gripper) -> SlipScenario:
    return dataclasses.replace(scenario, drivers=dataclasses.replace(scenario.drivers,
                                                                     gripper=gripper))


def apply_arguments(scenario: SlipScenario, args) -> SlipScenario:
    """A new scenario with the options applied (``scenario`` is not changed). ``--controller``
    switches the gripper driver's kind (its default law; the file's drive and sensors)."""
    where = f"{scenario.source or scenario.name} (command line)"
    if args.bottle is not None:
        scenario = dataclasses.replace(
            scenario, bottle=dataclasses.replace(scenario.bottle, fill=args.bottle))
    gripper = scenario.drivers.gripper
    if args.controller is not None:
        scenario = _with_gripper(scenario, gripper.with_kind(CONTROLLERS[args.controller]))
    if args.force_bias is not None:
        check_number(where, "--force-bias", args.force_bias, low=-1.0, low_open=True)
        gripper = scenario.drivers.gripper
        scenario = _with_gripper(scenario, gripper.with_params(force_sensor=dataclasses.replace(
            gripper.params.force_sensor, gain_bias=args.force_bias)))
    if args.lift_start is not None:
        check_number(where, "--lift-start", args.lift_start, low=0.0)
        scenario = dataclasses.replace(
            scenario, lift=dataclasses.replace(scenario.lift, start_s=args.lift_start))
    return scenario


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


def add_lift(scenario: SlipScenario):
    """The ``pre_finalize`` hook: model instance ``lift`` (carriage on ``lift_z`` along world
    z from ``lift.base_frame``, PD actuator), the gripper's ``mount`` welded to the carriage."""
    lift, where = scenario.lift, scenario.source or scenario.name

    def pre_finalize(plant, parser) -> None:
        gripper = scenario.drivers.gripper.model_instance
        if not plant.HasModelInstanceNamed(gripper):
            raise ScenarioError(f"{where}: drivers.gripper.model_instance: no model instance "
                                f"named '{gripper}' in the directives")
        base = plant.GetFrameByName(lift.base_frame) if plant.HasFrameNamed(
            lift.base_frame) else None
        if base is None or base.body().index() != plant.world_body().index():
            raise ScenarioError(f"{where}: lift.base_frame: expected a frame of the directives "
                                f"fixed to the world, got '{lift.base_frame}'")
        instance = plant.AddModelInstance("lift")
        carriage = plant.AddRigidBody(
            "lift_carriage", instance,
            SpatialInertia.SolidBoxWithMass(lift.carriage_mass_kg, 0.06, 0.06, 0.06))
        axis_B = base.GetFixedPoseInBodyFrame().rotation().inverse() @ np.array([0, 0, 1.0])
        joint = plant.AddJoint(PrismaticJoint("lift_z", base, carriage.body_frame(), axis_B))
        plant.AddJointActuator("lift_z", joint).set_controller_gains(
            PdControllerGains(p=lift.kp, d=lift.kd))
        plant.WeldFrames(carriage.body_frame(), plant.GetFrameByName(
            "mount", plant.GetModelInstanceByName(gripper)))
    return pre_finalize


def build(scenario: SlipScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Station (gripper driver, lift) + lift trajectory and feed-forward + command + logs."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario, pre_finalize=add_lift(scenario))
    plant = station.plant
    source = builder.AddNamedSystem(
        "lift_trajectory", TrajectorySource(lift_trajectory(scenario.lift),
                                            output_derivative_order=1))
    builder.Connect(source.get_output_port(), station.input("lift.desired_state"))
    # Gravity feed-forward of the lift (carriage + gripper), so that it does not sag at t = 0.
    carried = scenario.lift.carriage_mass_kg + sum(
        plant.get_body(i).default_mass() for i in plant.GetBodyIndices(station.roles["gripper"]))
    g = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    feedforward = builder.AddNamedSystem("lift_feedforward", ConstantVectorSource([carried * g]))
    builder.Connect(feedforward.get_output_port(), station.input("lift.actuation"))
    command = builder.AddNamedSystem("gripper_command", ConstantVectorSource([0.0]))
    builder.Connect(command.get_output_port(), station.input("gripper.command"))
    ports = {name.removeprefix("gripper."): station.output(name)
             for name in station.output_names() if name.startswith("gripper.")
             and name != "gripper.state"}
    ports["bottle_state"] = station.output(f"{scenario.bottle.model_instance}.state")
    ports["lift_state"] = station.output("lift.state")
    logs = add_logs(builder, ports, period=0.001)
    built = finish(builder, station, meshcat=meshcat, logs=logs,
                   parts={"lift_trajectory": source, "lift_feedforward": feedforward,
                          "gripper_command": command},
                   notes=[f"slip rig: {_controller(scenario)} grasp of the "
                          f"{scenario.bottle.fill} bottle, lift at {scenario.lift.start_s:g} s"])
    built.metrics = lambda initial, final: _metrics(built, final)
    built.figure = lambda context: _figure(built, context)
    return built


# Measuring a run ------------------------------------------------------------------------------

def run_data(built: BuiltDiagram, context: Context) -> dict:
    """The run's signals as arrays (from the logs in ``context``, the final context), whether
    the bottle ``dropped`` and the slip ``events`` (detected, arrested)."""
    log = built.logs.read(context)
    t = log.times
    data = {"t": t, **{key: log.trace(name)[0] for key, name in (
        ("applied_force", "true_force"), ("measured_force", "force"),
        ("desired_force", "desired_force"), ("slip_velocity", "slip_velocity"),
        ("true_slip_velocity", "true_slip_velocity"), ("finger_command", "finger_command"))}}
    if "estimates" in log.data:
        data["estimates"] = log.trace("estimates")
    dt = np.diff(t, prepend=t[0])
    data["slip_distance"] = np.cumsum(data["true_slip_velocity"] * dt)
    bottle_z = log.trace("bottle_state")[6]  # a free body's q: [quaternion, x, y, z]
    lift_z = log.trace("lift_state")[0]  # the pads ride the vertical lift
    data["t_state"] = t
    data["bottle_z"] = bottle_z - bottle_z[0]
    data["gripper_z"] = lift_z - lift_z[0]
    # Dropped: the bottle did not come up with the gripper (it rose less than half the lift).
    lifted = lift_trajectory(built.scenario.lift).value(float(t[-1]))[0, 0]
    data["dropped"] = bool(lifted > 0.01 and data["bottle_z"][-1] < 0.5 * lifted)
    data["events"] = slip_events(
        t, data["slip_velocity"], data["true_slip_velocity"], dropped=data["dropped"],
        lift_start=built.scenario.lift.start_s,
        deadband=built.scenario.drivers.gripper.params.slip_sensor.deadband)
    return data


def _controller(scenario: SlipScenario) -> str:
    """``adaptive``, ``fixed`` or ``squeeze``: the ``--controller`` of the gripper driver."""
    return {v: k for k, v in CONTROLLERS.items()}[scenario.drivers.gripper.kind]


def _fill(mass: float) -> str:
    """The fill whose mass the context's bottle has (a run-time parameter)."""
    return min(BOTTLE_FILL_MASS_KG, key=lambda k: abs(BOTTLE_FILL_MASS_KG[k] - mass))


def _metrics(built: BuiltDiagram, context: Context) -> dict:
    scenario, station = built.scenario, built.station
    lift, gripper = scenario.lift, scenario.drivers.gripper
    data = run_data(built, context)
    t = data["t"]
    minimum = min_holding_force(station, station.plant.GetMyContextFromRoot(context))
    out = {"controller": _controller(scenario),
           "bottle_fill": _fill(minimum["bottle_mass_kg"]),
           "slip_sensor_deadband_m_per_s": gripper.params.slip_sensor.deadband,
           "force_sensor_gain_bias": gripper.params.force_sensor.gain_bias,
           "lift_start_s": lift.start_s, **minimum}
    settle = t >= t[-1] - scenario.task.settle_s
    out["final_force_N"] = float(np.mean(data["applied_force"][settle]))
    out["final_force_measured_N"] = float(np.nanmean(data["measured_force"][settle]))
    out["final_desired_force_N"] = float(np.mean(data["desired_force"][settle]))
    out["final_force_over_min"] = out["final_force_N"] / out["min_holding_force_N"]
    out["max_force_N"] = float(np.max(data["applied_force"]))
    events = data["events"]
    out["slip_detected_s"], out["slip_arrested_s"] = events["detected"], events["arrested"]
    out["lift_to_detection_s"], out["lift_to_arrest_s"] = (
        None if events[k] is None else events[k] - lift.start_s for k in ("detected", "arrested"))
    out["slip_distance_m"], out["creep_after_arrest_m"] = slip_distances(
        t, data["slip_distance"], lift_start=lift.start_s, arrested=events["arrested"])
    out["final_slip_velocity_m_per_s"] = float(np.mean(data["true_slip_velocity"][settle]))
    out["gripper_lift_m"] = float(data["gripper_z"][-1])
    out["bottle_lift_m"] = float(data["bottle_z"][-1])
    out["dropped"] = data["dropped"]
    if "estimates" in data:
        W, mu, kappa, th1, th2 = data["estimates"][:, -1]
        out["estimates_final"] = {"W_hat_N": float(W), "mu_hat": float(mu),
                                  "kappa_hat_N_per_m": float(kappa),
                                  "theta_hat": [float(th1), float(th2)]}
    return out


def _figure(built: BuiltDiagram, context: Context) -> Figure:
    scenario, station = built.scenario, built.station
    data = run_data(built, context)
    events = data["events"]
    minimum = min_holding_force(station, station.plant.GetMyContextFromRoot(context))
    return plot_slip_run(
        data["t"], data["applied_force"], data["measured_force"], data["desired_force"],
        data["slip_velocity"], data["true_slip_velocity"], data["slip_distance"],
        data["t_state"], data["bottle_z"], data["gripper_z"],
        min_force=minimum["min_holding_force_N"],
        deadband=scenario.drivers.gripper.params.slip_sensor.deadband,
        lift_start=scenario.lift.start_s, detected=events["detected"],
        arrested=events["arrested"],
        title=f"{scenario.name}: {_controller(scenario)} grasp, "
              f"{_fill(minimum['bottle_mass_kg'])} bottle ({minimum['bottle_mass_kg']:.2f} kg)")
