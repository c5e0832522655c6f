"""The grasp diagram: approach the 7.2 cm bottle at an offset, close the hand, check, lift.

Station (``models/grasp.dmd.yaml``: table, arm7 + hand5, bottle; ``drivers``: the arm's control
kernel, the hand cascade with the friction-cone check) + the script on ``arm.V_WT_commanded``
and ``hand.command`` + :class:`~assistive_drake.hand.GraspPayload`, which ramps the bottle's
mass into ``arm.payload_kg`` once the check says VALID, so impedance and observer carry it and
the kernel keeps its default contact thresholds. The script: the open hand starts
``approach_distance`` behind the grasp pose and moves in along its (horizontal) approach axis;
``settle_time`` later the hand closes; ``check_delay`` later the grasp state is read
(``metrics.grasp_state``) and the TCP rises ``lift_height``, then holds ``hold_time``. The start
posture (IK, :mod:`~assistive_drake.grasp_placement`) is the arm joints' default, set
before Finalize, so the kernel starts where the arm is; the check's ground truth
(:mod:`~assistive_drake.hand.grasp_truth`) comes from the plant's contacts. Point contact with
SAP by default (≈ 3× cheaper than hydroelastic); ``--contact hydroelastic`` validates. The
impedance is stiffer than reach's (1500 N/m, 100 N·m/rad): at 800 N/m the TCP lags 35 mm at
0.25 m/s and turns enough to touch the bottle with the thumb.
"""

import copy
import dataclasses

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..analysis.grasp_plots import plot_grasp_log
from ..bottle import BOTTLE_FILL_MASS_KG
from ..control import VelocityProfileSource
from ..grasp_placement import (GraspPlacement, arm_posture_hook, placement_poses,
                               probe_station, solve_arm_ik)
from ..hand import FINGERS, GraspPayload, GraspPayloadParams, GraspState, HandMode
from ..hand.grasp_truth import bottle_in_hand
from ..parts import BuiltDiagram, add_logs, finish
from ..scenario import Scenario, ScenarioError
from ..station import add_station
from ..validation import check_number

__all__ = ["GraspPlacement", "GraspScenario", "GraspScript", "SCHEMA", "SITUATIONS", "build",
           "start_posture"]


@dataclasses.dataclass(frozen=True)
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

    @property
    def approach_end(self) -> float:
        return self.approach_distance / self.approach_speed

    @property
    def close_time(self) -> float:  # the grasp command
        return self.approach_end + self.settle_time

    @property
    def check_time(self) -> float:  # the grasp state is read, the lift starts
        return self.close_time + self.check_delay

    @property
    def lift_end(self) -> float:
        return self.check_time + self.lift_height / self.lift_speed

    @property
    def end(self) -> float:
        return self.lift_end + self.hold_time


@dataclasses.dataclass(frozen=True)
class GraspScenario(Scenario):
    placement: GraspPlacement = dataclasses.field(default_factory=GraspPlacement)
    script: GraspScript = dataclasses.field(default_factory=GraspScript)
    payload: GraspPayloadParams = dataclasses.field(default_factory=GraspPayloadParams)
    log_period: float = 0.005
    """Period of the logs the metrics and the figure read, s."""


SCHEMA = GraspScenario

#: ``--contact`` → ``plant_config.contact_model``.
CONTACT_MODELS = {"point": "point", "hydroelastic": "hydroelastic_with_fallback"}


def check(scenario: GraspScenario, where: str) -> None:
    d = scenario.drivers
    if d.arm is None or d.arm.kernel is None or d.hand is None or d.hand.cascade is None:
        raise ScenarioError(f"{where}: drivers: the grasp diagram needs arm: {{kernel}} and "
                            f"hand: {{cascade}}")
    if not scenario.bottle.model_instance:
        raise ScenarioError(f"{where}: bottle.model_instance: the grasp diagram needs a bottle")
    scenario.placement.check(where, "placement")
    scenario.script.check(where, "script")
    scenario.payload.check(where, "payload")
    check_number(where, "log_period", scenario.log_period, low=0.0, low_open=True, high=0.1)


def add_arguments(parser) -> None:
    g = parser.add_argument_group("placement of the hand relative to the bottle")
    for flag, unit, text in (
            ("--offset-x", "M", "bottle relative to the TCP along the finger stacking axis (up)"),
            ("--offset-y", "M", "lateral offset, toward the fingers (+) or the thumb (-)"),
            ("--offset-z", "M", "along the approach axis, + = bottle further from the palm"),
            ("--roll", "DEG", "hand rotation about its approach axis"),
            ("--pitch", "DEG", "hand rotation about its closing axis")):
        g.add_argument(flag, type=float, default=None, metavar=unit, help=f"{text}, {unit}")
    parser.add_argument("--fill", choices=sorted(BOTTLE_FILL_MASS_KG), default=None,
                        help="bottle fill (mass 0.05 / 0.30 / 0.55 kg)")
    parser.add_argument("--grasp-force", type=float, default=None, metavar="N",
                        help="fingertip force level of the grasp, N")
    parser.add_argument("--contact", choices=sorted(CONTACT_MODELS), default=None,
                        help="contact model (point: default; hydroelastic: validation)")


def apply_arguments(scenario: GraspScenario, args) -> GraspScenario:
    """A new scenario with the command line's options (the loaded one is not changed)."""
    where = f"{scenario.source} (command line)"
    names = {"offset_x": "offset_x", "offset_y": "offset_y", "offset_z": "offset_z",
             "roll": "roll_deg", "pitch": "pitch_deg"}
    changes = {attr: getattr(args, name) for name, attr in names.items()
               if getattr(args, name) is not None}
    new = dataclasses.replace(scenario, placement=dataclasses.replace(scenario.placement,
                                                                      **changes))
    if args.fill is not None:
        new = dataclasses.replace(new, bottle=dataclasses.replace(new.bottle, fill=args.fill))
    if args.grasp_force is not None:
        new = dataclasses.replace(new, script=dataclasses.replace(
            new.script, grasp_force=args.grasp_force))
    if getattr(args, "contact", None) is not None:
        config = copy.deepcopy(new.plant_config)
        config.contact_model = CONTACT_MODELS[args.contact]
        new = dataclasses.replace(new, plant_config=config)
    new.placement.check(where, "placement")
    new.script.check(where, "script")
    return new


def _probe(scenario: GraspScenario):
    """The scene's plant alone (no drivers, no scene graph): enough for the IK."""
    return probe_station(scenario, scenario.bottle.model_instance)


def start_posture(scenario: GraspScenario, placement: GraspPlacement | None = None,
                  q_guess=None) -> np.ndarray:
    """The arm's joint positions at the start of the approach of ``placement`` (default: the
    scenario's), by inverse kinematics (a ScenarioError if there is none)."""
    probe = _probe(scenario)
    placement = scenario.placement if placement is None else placement
    _, start, _ = placement_poses(probe, placement, scenario.script.approach_distance)
    try:
        return solve_arm_ik(probe, start, q_guess)
    except ValueError as e:
        raise ScenarioError(f"{scenario.source}: placement: {e}") from None


def _script_sources(builder: DiagramBuilder, script: GraspScript, approach: np.ndarray):
    z = np.zeros(3)
    times = [0.0, script.approach_end, script.check_time, script.lift_end]
    velocities = [np.r_[z, script.approach_speed * approach], np.zeros(6),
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


def build(scenario: GraspScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Station (arm: kernel, hand: cascade) + script + payload from the grasp check + logs."""
    q_start = start_posture(scenario)

    at_start_posture = arm_posture_hook(scenario.drivers.arm.model_instance, q_start)
    builder = DiagramBuilder()
    station = add_station(builder, scenario, pre_finalize=at_start_posture)
    _, _, approach = placement_poses(station, scenario.placement,
                                     scenario.script.approach_distance)
    arm_script, hand_script = _script_sources(builder, scenario.script, approach)
    builder.Connect(arm_script.get_output_port_V_WT_commanded(),
                    station.input("arm.V_WT_commanded"))
    builder.Connect(hand_script.get_output_port(), station.input("hand.command"))
    payload = builder.AddNamedSystem("payload", GraspPayload(
        BOTTLE_FILL_MASS_KG[scenario.bottle.fill], scenario.payload))
    builder.Connect(station.output("hand.grasp_state"), payload.get_input_port_grasp_state())
    builder.Connect(hand_script.get_output_port(), payload.get_input_port_hand_command())
    builder.Connect(payload.get_output_port_payload_kg(), station.input("arm.payload_kg"))
    logs = add_logs(builder, {
        "state": station.output("state"), "grasp_state": station.output("hand.grasp_state"),
        "contact_force": station.output("hand.contact_force"),
        "force_angle": station.output("hand.force_angle"),
        "force_error": station.output("hand.force_error"),
        "collision": station.output("arm.collision"),
        "external_torque": station.output("arm.external_torque"),
        "payload": payload.get_output_port_payload_kg()}, scenario.log_period)
    built = finish(builder, station, meshcat=meshcat, logs=logs, start_positions=q_start,
                   parts={"arm_script": arm_script, "hand_script": hand_script,
                          "payload": payload},
                   notes=["the assistive planner has not landed yet: the grasp diagram plays "
                          "a script (approach, close, check, lift)"])
    built.metrics = _metrics(built)
    built.figure = _figure(built)
    return built


# Placements ------------------------------------------------------------------------------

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


# Metrics and figure ----------------------------------------------------------------------

def _metrics(built: BuiltDiagram):
    script, station = built.scenario.script, built.station
    plant = station.plant
    scratch = plant.CreateDefaultContext()
    (b,) = plant.GetBodyIndices(station.bottle)
    threshold = np.asarray(built.scenario.drivers.arm.kernel.detector.contact_threshold)

    def metrics(initial: Context, final: Context) -> dict:
        log = built.logs.read(final)
        t_end = final.get_time()
        t_check = min(script.check_time, t_end)
        at_check, at_end = log.at(t_check), log.at(t_end)
        level = log.trace("collision")[0]
        detected = np.flatnonzero(level >= 1)
        ratio = np.max(np.abs(log.trace("external_torque")) / threshold[:, None], axis=0)
        out = {
            "grasp_state": GraspState(int(round(at_check["grasp_state"][0]))).label,
            "grasp_state_final": GraspState(int(round(at_end["grasp_state"][0]))).label,
            "check_time_s": float(t_check),
            "force_angle_deg": dict(zip(FINGERS, np.degrees(at_check["force_angle"])
                                        .round(2).tolist())),
            "force_error_N": dict(zip(FINGERS, at_check["force_error"].round(4).tolist())),
            "contact_force_N": dict(zip(FINGERS, np.linalg.norm(
                at_check["contact_force"].reshape(len(FINGERS), 3), axis=1)
                .round(4).tolist())),
            "placement": dataclasses.asdict(built.scenario.placement),
            "bottle_fill": built.scenario.bottle.fill,
            "payload_kg_final": float(at_end["payload"][0]),
            "arm_contact_detected": bool(detected.size),
            "arm_contact_detected_s": float(log.times[detected[0]]) if detected.size else None,
            "peak_external_torque_ratio": float(ratio.max()) if ratio.size else 0.0,
            "lift_slip_m": None,
            "lift_height_m": None,
        }
        if t_end >= script.lift_end - 1e-9 and script.lift_height > 0:
            x0, x1 = at_check["state"], at_end["state"]
            X0 = bottle_in_hand(station, scratch, x0)
            z0 = plant.get_body(b).EvalPoseInWorld(scratch).translation()[2]
            X1 = bottle_in_hand(station, scratch, x1)
            z1 = plant.get_body(b).EvalPoseInWorld(scratch).translation()[2]
            out["lift_slip_m"] = float(np.linalg.norm(X1.translation() - X0.translation()))
            out["lift_height_m"] = float(z1 - z0)
        return out

    return metrics


def _figure(built: BuiltDiagram):
    return lambda context: plot_grasp_log(built.station, built.logs.read(context),
                                          built.scenario)
