"""The grasp diagram: approach the 7.2 cm bottle at an offset, close the hand, check, lift.

Scene: ``models/grasp.dmd.yaml`` — the drinking scene's table, arm7 with hand5 and the bottle
(no glass, no user). The arm is held and moved by the control kernel (Cartesian impedance,
DLR paper §3.1, ``add_control_kernel``); the hand by the finger cascade:

    hand_command ─▶ HandDriver ─q_fd─▶ FingerPdCascade ─τ_fm─▶ FingerJointDrive ─▶ plant (hand)
                          │ f_fd            ▲ τ_f                                   │
                          ▼                 └──── FingerTorqueSensor ◀─ contact τ ──┘
                   FrictionConeGraspCheck ◀── τ_f, hand state ──▶ grasp_state

The script (``script:``), in time: the hand starts open, ``approach_distance`` behind the
grasp pose, and moves straight in along its approach axis (world-horizontal, from the arm's
base toward the bottle) at ``approach_speed``; after ``settle_time`` the hand closes
(HandMode.GRASP); ``check_delay`` later the grasp state is read (``metrics.grasp_state``);
then the TCP rises ``lift_height`` at ``lift_speed`` and holds ``hold_time``.

The grasp pose is where the hand's ``tcp`` would sit on the bottle's axis (at its mid-height),
moved by the placement's offsets (the bottle's position relative to the TCP, in the hand
frame: x along the fingers' stacking direction = up, y the closing direction toward the four
fingers, z the approach axis, + = the bottle further from the palm) and turned by ``roll_deg``
(about the approach axis) and ``pitch_deg`` (about the hand's y). The arm's joint positions
for the start pose come from inverse kinematics; they are the plant's default positions, so
the kernel's integrator and null-space start where the arm is.

Choices, and why:

* point contact (``plant_config``): the compliant hydroelastic phalanges against the compliant
  bottle cost ≈ 3× the wall time; the aligned grasp classifies the same under both
  (``tests/scenarios/test_grasp_scenario.py``).
* the kernel's contact thresholds are raised (``kernel.detector``): the momentum observer
  does not know the grasped bottle, and its weight (up to 0.55 kg) looks like a contact that
  stops the lift.
* the impedance is stiffer than the reach scenario's (1500 N/m, 100 N·m/rad): at 800 N/m the
  TCP lags 35 mm behind the desired pose at 0.25 m/s and turns a few degrees, enough to
  touch the bottle with the thumb on the way in.

Ground truth for the check (:func:`grasp_truth`) comes from the plant's contacts: where each
finger touches the bottle relative to its equator.
"""

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..build import BuiltDiagram, ControlKernelParams, add_control_kernel, add_meshcat
from ..control import VelocityProfileSource
from ..hand import (FINGERS, FingerJointDrive, FingerJointDriveParams, FingerPdCascade,
                    FingerPdCascadeParams, FingerTorqueSensor, FingerTorqueSensorParams,
                    FrictionConeGraspCheck, FrictionConeGraspCheckParams, GraspState,
                    HandDriver, HandDriverParams, HandKinematics, HandMode)
from ..scenario import BOTTLE_FILL_MASS_KG, Scenario, ScenarioError
from ..station import BOTTLE_RADIUS_M, Station, add_station, make_parser
from ..validation import check_number

__all__ = ["GraspPlacement", "GraspScenario", "GraspScript", "GraspSystems", "SCHEMA",
           "build", "grasp_truth", "set_placement"]


@dataclasses.dataclass
class GraspPlacement:
    """Where the hand is put relative to the bottle (hand frame of the nominal grasp)."""
    offset_x: float = 0.0
    """Bottle axis point relative to the TCP along the stacking direction (up), m."""
    offset_y: float = 0.0
    """Lateral: toward the four fingers (+) or the thumb (−), m."""
    offset_z: float = 0.0
    """Along the approach axis: + puts the bottle further from the palm, m."""
    roll_deg: float = 0.0
    """Rotation of the hand about its approach axis, deg."""
    pitch_deg: float = 0.0
    """Rotation of the hand about its y axis (tilts the fingers against the bottle), deg."""

    def check(self, where: str, key: str) -> None:
        for name, limit in (("offset_x", 0.1), ("offset_y", 0.1), ("offset_z", 0.1),
                            ("roll_deg", 45.0), ("pitch_deg", 45.0)):
            check_number(where, f"{key}.{name}", getattr(self, name), low=-limit, high=limit)


@dataclasses.dataclass
class GraspScript:
    """The scripted task (the assistive planner's part, until it lands)."""
    approach_distance: float = 0.10
    """The hand starts this far behind the grasp pose, m (the bottle beyond the fingertips)."""
    approach_speed: float = 0.25
    """m/s along the approach axis (the kernel's integrator limits it to its speed_limit)."""
    settle_time: float = 0.15
    """From the end of the approach to the grasp command, s."""
    grasp_force: float = 2.0
    """Fingertip force level of the grasp command, N (the thumb's is scaled)."""
    check_delay: float = 0.45
    """From the grasp command to reading the grasp state, s."""
    lift_height: float = 0.10
    """m, world up."""
    lift_speed: float = 0.10
    """m/s."""
    hold_time: float = 0.2
    """After the lift, s."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.approach_distance", self.approach_distance, low=0.0,
                     high=0.3)
        for name in ("approach_speed", "grasp_force", "check_delay", "lift_speed"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        for name in ("settle_time", "lift_height", "hold_time"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)

    # Times of the script -----------------------------------------------------------------
    @property
    def approach_end(self) -> float:
        return self.approach_distance / self.approach_speed

    @property
    def close_time(self) -> float:
        """When the grasp command is given."""
        return self.approach_end + self.settle_time

    @property
    def check_time(self) -> float:
        """When the grasp state is read (and the lift starts)."""
        return self.close_time + self.check_delay

    @property
    def lift_end(self) -> float:
        return self.check_time + self.lift_height / self.lift_speed

    @property
    def end(self) -> float:
        return self.lift_end + self.hold_time


@dataclasses.dataclass
class GraspSystems:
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
class GraspScenario(Scenario):
    kernel: ControlKernelParams = dataclasses.field(default_factory=ControlKernelParams)
    systems: GraspSystems = dataclasses.field(default_factory=GraspSystems)
    placement: GraspPlacement = dataclasses.field(default_factory=GraspPlacement)
    script: GraspScript = dataclasses.field(default_factory=GraspScript)
    log_period: float = 0.005
    """Period of the logs the metrics and the figure read, s."""


SCHEMA = GraspScenario


def check(scenario: GraspScenario, where: str) -> None:
    scenario.kernel.check(where, "kernel")
    scenario.systems.check_values(where, "systems")
    scenario.placement.check(where, "placement")
    scenario.script.check(where, "script")
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True, high=0.1)
    if not scenario.hand_model:
        raise ScenarioError(f"{where}: hand_model: the grasp diagram needs a hand")


def add_arguments(parser) -> None:
    g = parser.add_argument_group("placement of the hand relative to the bottle")
    g.add_argument("--offset-x", type=float, default=None, metavar="M",
                   help="bottle relative to the TCP along the finger stacking axis (up), m")
    g.add_argument("--offset-y", type=float, default=None, metavar="M",
                   help="lateral offset, toward the fingers (+) or the thumb (-), m")
    g.add_argument("--offset-z", type=float, default=None, metavar="M",
                   help="along the approach axis, + = bottle further from the palm, m")
    g.add_argument("--roll", type=float, default=None, metavar="DEG",
                   help="hand rotation about its approach axis, deg")
    g.add_argument("--pitch", type=float, default=None, metavar="DEG",
                   help="hand rotation about its closing axis, deg")
    parser.add_argument("--fill", choices=sorted(BOTTLE_FILL_MASS_KG), default=None,
                        help="bottle fill (mass 0.05 / 0.30 / 0.55 kg)")
    parser.add_argument("--grasp-force", type=float, default=None, metavar="N",
                        help="fingertip force level of the grasp, N")


def apply_arguments(scenario: GraspScenario, args) -> None:
    where = f"{scenario.source} (command line)"
    p = scenario.placement
    for name, attr in (("offset_x", "offset_x"), ("offset_y", "offset_y"),
                       ("offset_z", "offset_z"), ("roll", "roll_deg"), ("pitch", "pitch_deg")):
        value = getattr(args, name)
        if value is not None:
            setattr(p, attr, value)
    if args.fill is not None:
        scenario.bottle.fill = args.fill
    if args.grasp_force is not None:
        scenario.script.grasp_force = args.grasp_force
    p.check(where, "placement")
    scenario.script.check(where, "script")


# Placement and inverse kinematics -------------------------------------------------------

def nominal_grasp_pose(station: Station) -> RigidTransform:
    """X_WT of the aligned grasp: TCP on the bottle's axis at its centre, hand x up, hand z
    (approach) horizontal from the arm's base toward the bottle."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    base = plant.GetFrameByName("base", station.arm).CalcPoseInWorld(context).translation()
    center = plant.GetFrameByName("center", station.bottle).CalcPoseInWorld(context)
    approach = (center.translation() - base) * [1.0, 1.0, 0.0]
    approach /= np.linalg.norm(approach)
    up = np.array([0.0, 0.0, 1.0])
    R = RotationMatrix(np.column_stack([up, np.cross(approach, up), approach]))
    return RigidTransform(R, center.translation())


def placement_poses(station: Station, placement: GraspPlacement, approach_distance: float):
    """(X_WT at the grasp, X_WT at the start of the approach, approach direction in world)."""
    X = nominal_grasp_pose(station)
    R_nom = X.rotation()
    offset = np.array([placement.offset_x, placement.offset_y, placement.offset_z])
    p_T = X.translation() - R_nom @ offset
    R = (R_nom @ RotationMatrix.MakeZRotation(math.radians(placement.roll_deg))
         @ RotationMatrix.MakeYRotation(math.radians(placement.pitch_deg)))
    approach = np.array(R_nom.matrix()[:, 2])
    grasp = RigidTransform(R, p_T)
    start = RigidTransform(R, p_T - approach_distance * approach)
    return grasp, start, approach


def solve_arm_ik(station: Station, X_WT: RigidTransform, q_guess=None) -> np.ndarray:
    """Arm joint positions putting the hand's ``tcp`` at ``X_WT`` (ValueError if none)."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName("tcp", station.hand)
    ik = InverseKinematics(plant, with_joint_limits=True)
    p = X_WT.translation()
    ik.AddPositionConstraint(tcp, [0, 0, 0], plant.world_frame(), p - 1e-5, p + 1e-5)
    ik.AddOrientationConstraint(tcp, RotationMatrix(), plant.world_frame(), X_WT.rotation(),
                                1e-4)
    q0 = plant.GetPositions(context)
    arm = np.array([plant.get_joint(j).position_start() for j in plant.GetJointIndices(station.arm)
                    if plant.get_joint(j).num_positions() == 1])
    fixed = np.setdiff1d(np.arange(len(q0)), arm)
    prog = ik.get_mutable_prog()
    prog.AddBoundingBoxConstraint(q0[fixed], q0[fixed], ik.q()[fixed])
    guess = q0[arm] if q_guess is None else np.asarray(q_guess, dtype=float)
    prog.AddQuadraticErrorCost(1e-3 * np.eye(len(arm)), guess, ik.q()[arm])
    q_init = q0.copy()
    q_init[arm] = guess
    result = Solve(prog, q_init)
    if not result.is_success():
        raise ValueError(f"grasp: no arm posture puts the TCP at {np.round(p, 4).tolist()} "
                         f"with the requested orientation")
    return result.GetSolution(ik.q())[arm]


def _ready_guess(station: Station) -> np.ndarray:
    plant = station.plant
    return plant.GetPositions(plant.CreateDefaultContext(), station.arm)


def set_placement(built: BuiltDiagram, context: Context, placement: GraspPlacement,
                  fill: str | None = None) -> None:
    """Puts the arm of ``context`` (a context of ``built.diagram``) at the start pose of
    ``placement`` and sets the bottle's fill: one diagram serves many placements.

    The approach direction and the script's times are the diagram's; the kernel's null-space
    target stays the build-time posture (a small pull on the elbow for other placements).
    """
    station = built.station
    plant = station.plant
    _, start, _ = placement_poses(station, placement, built.scenario.script.approach_distance)
    q = solve_arm_ik(station, start, built.start_positions)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, station.arm, q)
    plant.SetVelocities(plant_context, station.arm, np.zeros(len(q)))
    if fill is not None:
        saved = built.scenario.bottle.fill
        built.scenario.bottle.fill = fill
        try:
            station.set_default_parameters(plant_context)
        finally:
            built.scenario.bottle.fill = saved


#: Placements that produce the four situations of the paper's Fig. 4 (with the default
#: script): the aligned grasp; the bottle 35 mm further out than planned, so the fingers meet
#: it at its equator; 70 mm out, so the fingertips press on its near side; 12 cm out, beyond
#: the fingertips' reach.
SITUATIONS = {
    "valid": GraspPlacement(),
    "not_enclosed": GraspPlacement(offset_z=0.035),
    "pushed_out": GraspPlacement(offset_z=0.070),
    "no_contact": GraspPlacement(offset_z=0.120),
}


@dataclasses.dataclass
class PlacementRun:
    """One simulated placement (:func:`run_placement`)."""
    placement: GraspPlacement
    fill: str
    check: str
    """The grasp check's state at the check time."""
    truth: "GraspTruth"
    gamma_deg: np.ndarray
    force_error_N: np.ndarray
    contact_force: np.ndarray
    """f_ext, 5 × 3 (palm frame)."""
    context: Context
    wall_time_s: float


def run_placement(built: BuiltDiagram, placement: GraspPlacement, fill: str = "half",
                  until: float | None = None) -> PlacementRun:
    """Simulates ``placement`` in ``built`` (a grasp diagram) until ``until`` (default: the
    script's check time) and reads the grasp check and the ground truth there."""
    import time
    from pydrake.systems.analysis import Simulator
    context = built.create_context()
    set_placement(built, context, placement, fill)
    simulator = Simulator(built.diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(built.scenario.script.check_time if until is None else until)
    wall = time.perf_counter() - start
    check_system = built.hand["grasp_check"]
    cc = check_system.GetMyContextFromRoot(context)
    state = GraspState(int(round(check_system.get_output_port_grasp_state().Eval(cc)[0])))
    return PlacementRun(
        placement=placement, fill=fill, check=state.label, truth=grasp_truth(built, context),
        gamma_deg=np.degrees(check_system.get_output_port_force_angle().Eval(cc)),
        force_error_N=check_system.get_output_port_force_error().Eval(cc).copy(),
        contact_force=check_system.get_output_port_contact_force().Eval(cc).reshape(
            len(FINGERS), 3).copy(),
        context=context, wall_time_s=wall)


# Ground truth ----------------------------------------------------------------------------

@dataclasses.dataclass
class GraspTruth:
    """What actually happened, from the simulation's contacts (the check never sees them)."""
    situation: str
    """``no_contact``, ``valid``, ``not_enclosed`` or ``pushed_out``."""
    touching: list
    """Fingers in contact with the bottle (the plant's contact results)."""
    wrap: dict
    """Per touching finger: how far its farthest contact lies beyond the bottle's equator
    (palm z of the contact minus that of the axis at the same height, over the radius):
    > 0 the finger reaches around the bottle and pulls it in, < 0 it touches the near side
    and pushes it out."""
    palm_touching: bool
    between_fingers: bool
    """The thumb and at least one opposing finger touch the bottle."""
    axis_offset: np.ndarray
    """Where the bottle's axis crosses the hand's plane x = 0, minus the tcp, (y, z), m."""
    tilt_deg: float
    """Angle between the bottle's axis and the hand's stacking axis."""
    push_out_N: float
    """The hand's total contact force on the bottle along the approach axis (+: outward)."""


#: Ground truth (Fig. 4 of the paper, in the contacts' terms): VALID when the thumb and at
#: least TRUTH_MIN_FINGERS of the four opposing fingers touch and every touching finger
#: reaches at least TRUTH_WRAP_VALID radii beyond the bottle's equator (the object is enclosed)
#: with the bottle within TRUTH_TILT_DEG of the stacking axis; PUSHED_OUT when every touching
#: finger touches the near side only (wrap <= -TRUTH_WRAP_OUT: the forces push the object out
#: of the hand); NOT_ENCLOSED otherwise.
TRUTH_WRAP_VALID = 0.25
TRUTH_WRAP_OUT = 0.25
TRUTH_TILT_DEG = 10.0
TRUTH_MIN_FINGERS = 3
#: A finger touches when its contact forces on the bottle add up to more than this, N.
TRUTH_TOUCH_N = 0.2


def grasp_truth(built: BuiltDiagram, context: Context) -> GraspTruth:
    """The ground-truth situation of ``context`` (a context of ``built.diagram``)."""
    station = built.station
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    inspector = station.scene_graph.model_inspector()
    (bottle_index,) = plant.GetBodyIndices(station.bottle)
    bottle = plant.get_body(bottle_index)
    X_WH = plant.GetFrameByName("tcp", station.hand).CalcPoseInWorld(plant_context)
    X_HW = X_WH.inverse()
    X_HB = X_HW @ bottle.EvalPoseInWorld(plant_context)
    u = np.array(X_HB.rotation().matrix()[:, 2])  # the bottle's axis
    o = X_HB.translation()

    def axis_at(x):
        s = (x - o[0]) / u[0] if abs(u[0]) > 1e-6 else 0.0
        return o + s * u

    contacts = []  # (hand body, point in world, force on the bottle in world)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.bodyA_index(), info.bodyB_index()
        if bottle_index not in (a, b):
            continue
        other = b if a == bottle_index else a
        force = info.contact_force() if b == bottle_index else -info.contact_force()
        contacts.append((plant.get_body(other), info.contact_point(), force))
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        body_m = plant.GetBodyFromFrameId(inspector.GetFrameId(surface.id_M()))
        body_n = plant.GetBodyFromFrameId(inspector.GetFrameId(surface.id_N()))
        if bottle_index not in (body_m.index(), body_n.index()):
            continue
        other = body_n if body_m.index() == bottle_index else body_m
        # F_Ac_W is the force on body A = the body of id_M, at the centroid.
        force = info.F_Ac_W().translational()
        force = -force if body_m.index() != bottle_index else force
        contacts.append((other, surface.centroid(), force))
    force, wrap, palm, push = {}, {}, False, 0.0
    for body, p_W, f_W in contacts:
        if body.model_instance() != station.hand:
            continue
        push += float((X_HW.rotation() @ f_W)[2])
        if body.name() == "palm_link":
            palm = palm or np.linalg.norm(f_W) > TRUTH_TOUCH_N
            continue
        finger = next((f for f in FINGERS if body.name().startswith(f + "_")), None)
        if finger is None:
            continue
        p_H = X_HW @ p_W
        w = (p_H[2] - axis_at(p_H[0])[2]) / BOTTLE_RADIUS_M
        force[finger] = force.get(finger, 0.0) + float(np.linalg.norm(f_W))
        wrap[finger] = max(wrap.get(finger, -np.inf), float(w))
    touching = {f for f, v in force.items() if v > TRUTH_TOUCH_N}
    wrap = {f: wrap[f] for f in touching}
    tilt = math.degrees(math.acos(min(1.0, abs(u[0]))))
    between = "thumb" in touching and len(touching - {"thumb"}) > 0
    if not touching:
        situation = "no_contact"
    elif (between and len(touching - {"thumb"}) >= TRUTH_MIN_FINGERS
          and tilt <= TRUTH_TILT_DEG and min(wrap.values()) >= TRUTH_WRAP_VALID):
        situation = "valid"
    elif max(wrap.values()) <= -TRUTH_WRAP_OUT:
        situation = "pushed_out"
    else:
        situation = "not_enclosed"
    order = sorted(touching, key=FINGERS.index)
    return GraspTruth(situation=situation, touching=order,
                      wrap={f: round(wrap[f], 3) for f in order}, palm_touching=palm,
                      between_fingers=between, axis_offset=axis_at(0.0)[1:],
                      tilt_deg=tilt, push_out_N=push)


# The diagram -----------------------------------------------------------------------------

def _hand_url(scenario: Scenario) -> str:
    from pydrake.multibody.parsing import FlattenModelDirectives, ModelDirectives
    from ..scenario import package_map
    flat = FlattenModelDirectives(ModelDirectives(directives=scenario.directives),
                                  package_map()).directives
    for d in flat:
        if d.add_model is not None and d.add_model.name == scenario.hand_model:
            return d.add_model.file
    raise ScenarioError(f"{scenario.source}: hand_model: no model named "
                        f"{scenario.hand_model!r} in the directives")


def _script_sources(builder: DiagramBuilder, script: GraspScript, approach: np.ndarray):
    z = np.zeros(3)
    v_approach = script.approach_speed * approach
    times = [0.0, script.approach_end, script.check_time, script.lift_end]
    velocities = [np.r_[z, v_approach], np.zeros(6),
                  np.r_[z, 0.0, 0.0, script.lift_speed] if script.lift_height > 0
                  else np.zeros(6), np.zeros(6)]
    keep = [0] + [k for k in range(1, len(times)) if times[k] > times[k - 1]]
    arm = builder.AddNamedSystem("arm_script", VelocityProfileSource(
        [times[k] for k in keep], [velocities[k] for k in keep], hold=1e-3))
    breaks = [0.0, script.close_time, script.close_time + 1e6]
    values = np.array([[float(HandMode.OPEN), float(HandMode.GRASP), float(HandMode.GRASP)],
                       [0.0, script.grasp_force, script.grasp_force]])
    hand = builder.AddNamedSystem("hand_script", TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold(breaks, values)))
    return arm, hand


def add_hand_controller(builder: DiagramBuilder, station: Station, systems: GraspSystems,
                        seed: int = 0) -> dict:
    """Adds and wires the hand's systems (named ``hand_driver``, ``finger_pd_cascade``,
    ``finger_joint_drive``, ``finger_torque_sensor``, ``grasp_check``); returns them by name,
    with the :class:`HandKinematics` under ``kinematics``. Connect ``hand_driver``'s
    ``hand_command`` input yourself."""
    plant = station.plant
    scenario = station.scenario
    kinematics = HandKinematics(_hand_url(scenario), make_parser)
    names = plant.GetPositionNames(station.hand, add_model_instance_prefix=False)
    if [n.removesuffix("_q") for n in names] != kinematics.joint_names:
        raise ScenarioError(f"{scenario.source}: hand_model: the hand's joints in the scene "
                            f"are not in the model's order")
    _check_hand_actuation(station)
    kp, kd = systems.cascade.per_joint(kinematics.joint_names)
    c = systems.cascade
    n = kinematics.num_joints
    driver = builder.AddNamedSystem("hand_driver", HandDriver(kinematics, kp, systems.driver))
    cascade = builder.AddNamedSystem(
        "finger_pd_cascade", FingerPdCascade(kp, kd, c.k_t, c.k_j, c.period))
    drive = builder.AddNamedSystem("finger_joint_drive",
                                   FingerJointDrive(kinematics.effort, systems.drive))
    sensor = builder.AddNamedSystem("finger_torque_sensor",
                                    FingerTorqueSensor(n, systems.sensor, seed))
    check_system = builder.AddNamedSystem("grasp_check",
                                          FrictionConeGraspCheck(kinematics, systems.check))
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
    builder.Connect(hand_state, check_system.get_input_port_estimated_state())
    builder.Connect(sensor.get_output_port_measured_torque(),
                    check_system.get_input_port_measured_torque())
    builder.Connect(driver.get_output_port_desired_force(),
                    check_system.get_input_port_desired_force())
    return {"kinematics": kinematics, "hand_driver": driver, "finger_pd_cascade": cascade,
            "finger_joint_drive": drive, "finger_torque_sensor": sensor,
            "grasp_check": check_system}


def _check_hand_actuation(station: Station) -> None:
    """The hand's actuation input must be in the order of its joints (B = I)."""
    plant = station.plant
    hand_v = [plant.get_joint(j).velocity_start() for j in plant.GetJointIndices(station.hand)
              if plant.get_joint(j).num_velocities() == 1]
    actuated = [plant.get_joint_actuator(a).joint().velocity_start()
                for a in plant.GetJointActuatorIndices(station.hand)]
    if actuated != hand_v:
        raise ScenarioError(f"{station.scenario.source}: hand_model: the hand's actuators "
                            f"are not in the order of its joints")


def build(scenario: GraspScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Plant + control kernel + hand controller + grasp check + script + logs."""
    if scenario.bottle.model_instance == "" or scenario.arm_model == "":
        raise ScenarioError(f"{scenario.source}: the grasp diagram needs an arm and a bottle")
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    if station.bottle is None or station.hand is None:
        raise ScenarioError(f"{scenario.source}: the grasp diagram needs the model instances "
                            f"{scenario.hand_model!r} and {scenario.bottle.model_instance!r}")
    plant = station.plant
    _, start, approach = placement_poses(station, scenario.placement,
                                         scenario.script.approach_distance)
    try:
        q_start = solve_arm_ik(station, start, _ready_guess(station))
    except ValueError as e:
        raise ScenarioError(f"{scenario.source}: placement: {e}") from None
    plant.SetDefaultPositions(station.arm, q_start)
    kernel = add_control_kernel(builder, station, scenario.kernel)
    hand = add_hand_controller(builder, station, scenario.systems, scenario.simulation.seed)
    arm_script, hand_script = _script_sources(builder, scenario.script, approach)
    builder.Connect(arm_script.get_output_port_V_WT_commanded(), kernel.V_WT_commanded)
    builder.Connect(hand_script.get_output_port(),
                    hand["hand_driver"].get_input_port_hand_command())
    period = scenario.log_period
    check_system = hand["grasp_check"]
    logs = {
        "state": LogVectorOutput(plant.get_state_output_port(), builder, period),
        "grasp_state": LogVectorOutput(check_system.get_output_port_grasp_state(), builder,
                                       period),
        "contact_force": LogVectorOutput(check_system.get_output_port_contact_force(),
                                         builder, period),
        "force_angle": LogVectorOutput(check_system.get_output_port_force_angle(), builder,
                                       period),
        "force_error": LogVectorOutput(check_system.get_output_port_force_error(), builder,
                                       period),
        "desired_force": LogVectorOutput(hand["hand_driver"].get_output_port_desired_force(),
                                         builder, period),
    }
    for name, log in logs.items():
        log.set_name(f"{name}_log")
    visualizer = add_meshcat(builder, station, meshcat, scenario.recording.publish_period)
    diagram = builder.Build()
    diagram.set_name(scenario.name or "grasp")
    built = BuiltDiagram(
        diagram=diagram, station=station, scenario=scenario, meshcat=meshcat,
        visualizer=visualizer,
        notes=["the assistive planner has not landed yet: the grasp diagram plays a script "
               "(approach, close, check, lift)"])
    built.kernel = kernel
    built.hand = hand
    built.logs = logs
    built.start_positions = q_start
    built.metrics = _metrics(built)
    built.figure = _figure(built)
    return built


# Metrics and figure ----------------------------------------------------------------------

def _sample(log, context, t: float):
    """The logged column at the last sample time <= t (and its time)."""
    data = log.FindLog(context)
    times = data.sample_times()
    if len(times) == 0:
        return None, None
    k = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
    k = max(0, min(k, len(times) - 1))
    return times[k], data.data()[:, k]


def bottle_in_hand(built: BuiltDiagram, x_plant: np.ndarray) -> RigidTransform:
    """X_TB (the bottle in the tcp frame) at plant state ``x_plant``."""
    station = built.station
    plant = station.plant
    scratch = built.scratch_context if hasattr(built, "scratch_context") else None
    if scratch is None:
        scratch = built.scratch_context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(scratch, x_plant)
    X_WT = plant.GetFrameByName("tcp", station.hand).CalcPoseInWorld(scratch)
    (b,) = plant.GetBodyIndices(station.bottle)
    X_WB = plant.get_body(b).EvalPoseInWorld(scratch)
    return X_WT.inverse() @ X_WB


def _metrics(built: BuiltDiagram):
    script = built.scenario.script
    logs = built.logs
    station = built.station

    def metrics(initial: Context, final: Context) -> dict:
        t_end = final.get_time()
        t_check = min(script.check_time, t_end)
        _, state = _sample(logs["grasp_state"], final, t_check)
        _, gamma = _sample(logs["force_angle"], final, t_check)
        _, f_tilde = _sample(logs["force_error"], final, t_check)
        _, f_ext = _sample(logs["contact_force"], final, t_check)
        _, final_state = _sample(logs["grasp_state"], final, t_end)
        out = {
            "grasp_state": GraspState(int(round(state[0]))).label,
            "grasp_state_final": GraspState(int(round(final_state[0]))).label,
            "check_time_s": float(t_check),
            "force_angle_deg": dict(zip(FINGERS, np.degrees(gamma).round(2).tolist())),
            "force_error_N": dict(zip(FINGERS, f_tilde.round(4).tolist())),
            "contact_force_N": dict(zip(FINGERS, np.linalg.norm(
                f_ext.reshape(len(FINGERS), 3), axis=1).round(4).tolist())),
            "placement": dataclasses.asdict(built.scenario.placement),
            "bottle_fill": built.scenario.bottle.fill,
            "lift_slip_m": None,
            "lift_height_m": None,
        }
        if t_end >= script.lift_end - 1e-9 and script.lift_height > 0:
            _, x0 = _sample(logs["state"], final, script.check_time)
            _, x1 = _sample(logs["state"], final, t_end)
            X0, X1 = bottle_in_hand(built, x0), bottle_in_hand(built, x1)
            out["lift_slip_m"] = float(np.linalg.norm(X1.translation() - X0.translation()))
            plant = station.plant
            scratch = built.scratch_context
            (b,) = plant.GetBodyIndices(station.bottle)
            body = plant.get_body(b)
            plant.SetPositionsAndVelocities(scratch, x0)
            z0 = body.EvalPoseInWorld(scratch).translation()[2]
            plant.SetPositionsAndVelocities(scratch, x1)
            z1 = body.EvalPoseInWorld(scratch).translation()[2]
            out["lift_height_m"] = float(z1 - z0)
        return out

    return metrics


def _figure(built: BuiltDiagram):
    from ..analysis.grasp_plots import plot_grasp_run

    def figure(context: Context) -> Figure:
        logs = built.logs
        state_log = logs["state"].FindLog(context)
        t = state_log.sample_times()
        x = state_log.data()
        plant = built.station.plant
        hand_q0 = plant.GetJointByName(f"{FINGERS[0]}_abduction", built.station.hand) \
            .position_start()
        q_hand = x[hand_q0:hand_q0 + len(FINGERS) * 3]
        bottle_z = np.array([bottle_in_hand(built, x[:, k]).translation()
                             for k in range(x.shape[1])]).T
        gs = logs["grasp_state"].FindLog(context)
        fa = logs["force_angle"].FindLog(context)
        fe = logs["force_error"].FindLog(context)
        return plot_grasp_run(t, q_hand, bottle_z, gs.sample_times(), gs.data()[0],
                              fa.data(), fe.data(), built.scenario.script,
                              title=f"{built.scenario.name}: placement "
                                    f"{dataclasses.asdict(built.scenario.placement)}, "
                                    f"{built.scenario.bottle.fill} bottle")

    return figure
