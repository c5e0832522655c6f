"""Benchmark: the grasp scenario — wall time against the plant alone, the hand stack's cost per
1 ms step (finger loop in Drake's C++ blocks vs the Python systems), and how often the grasp
check agrees with the ground truth over randomized placements.

Prints one JSON line per figure. Timings are only compared within one run (the machines are
shared): quote ``wall_ratio_grasp_vs_plant`` and the ``hand_stack_us_per_step`` lines side by
side. The hand stack is timed on a rig (hand5 on a fixed mount, the bottle welded at the tcp,
a constant grasp command): settled 0.6 s, then timed against the same plant replaying the
rig's settled actuation from the same state, interleaved, median of ``--repeats`` (CPU time
of the process, not wall time). The
accuracy lines use the same distribution as the calibration of the check's defaults (half
near the aligned pose, half across ±15 mm lateral, 0–90 mm depth, −10…+2 cm height, ±10° roll
and pitch, all three fills).

    python benchmarks/bench_grasp.py [--duration 2.35] [--contact point|hydroelastic]
        [--hand-stack] [--repeats 3] [--accuracy 60] [--seeds 11 12] [--no-timing]
"""

import argparse
import collections
import copy
import dataclasses
import json
import statistics
import time

import numpy as np
from common import emit, plant_alone, run
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.parsing import ModelDirectives
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake import build_diagram, load_scenario
from assistive_drake.drivers import Drivers, HandDriver
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.grasp_placement import GraspPlacement
from assistive_drake.hand import HandDriverParams, HandMode
from assistive_drake.experiments.placement import run_placement
from assistive_drake.scenario import BottleConfig, Scenario
from assistive_drake.scenarios.grasp import CONTACT_MODELS, start_posture
from assistive_drake.station import add_station

_RIG = """
directives:
- add_model: {name: hand5, file: package://assistive_drake/hand5.sdf}
- add_frame:
    name: palm_mount
    X_PF: {base_frame: world, translation: [0.0, 0.0, 0.5], rotation: !Rpy {deg: [0, -90, 0]}}
- add_weld: {parent: palm_mount, child: hand5::palm_link}
- add_model: {name: bottle, file: package://assistive_drake/bottle.sdf}
- add_frame:
    name: bottle_mount
    X_PF: {base_frame: hand5::tcp, translation: [-0.10, 0, 0], rotation: !Rpy {deg: [0, 90, 0]}}
- add_weld: {parent: bottle_mount, child: bottle::bottle_link}
"""

#: Hand stacks timed: the layout before this change (Python loop, hand driver at 1 kHz), the
#: Python loop with the 200 Hz driver, the default (C++ loop, 200 Hz driver and check).
HAND_STACKS = {
    "python_1khz_driver": HandCascadeParams(loop="python",
                                            driver=HandDriverParams(period=0.001)),
    "python": HandCascadeParams(loop="python"),
    "linear": HandCascadeParams(loop="linear"),
}


def _rig_scenario(cascade):
    return Scenario(name="hand_rig", directives=yaml_load_typed(
        schema=ModelDirectives, data=_RIG).directives,
        plant_config=MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap",
                                          contact_model="point"),
        drivers=Drivers(hand=HandDriver(model_instance="hand5", cascade=cascade)),
        bottle=BottleConfig(model_instance="bottle"))


def _rig(cascade):
    """(simulator of the rig settled 0.6 s, simulator of the same plant replaying the rig's
    settled actuation from the same state)."""
    builder = DiagramBuilder()
    station = add_station(builder, _rig_scenario(cascade))
    source = builder.AddSystem(ConstantVectorSource([float(HandMode.GRASP), 2.0]))
    builder.Connect(source.get_output_port(), station.input("hand.command"))
    rig = Simulator(builder.Build())
    rig.Initialize()
    rig.AdvanceTo(0.6)
    plant = station.plant
    pc = plant.GetMyContextFromRoot(rig.get_context())
    x = plant.GetPositionsAndVelocities(pc).copy()
    u = plant.get_actuation_input_port(station.hand).Eval(pc).copy()
    builder = DiagramBuilder()
    bare = add_station(builder, dataclasses.replace(_rig_scenario(cascade), drivers=Drivers()))
    hold = builder.AddSystem(ConstantVectorSource(u))
    builder.Connect(hold.get_output_port(), bare.input("hand5.actuation"))
    floor = Simulator(builder.Build())
    bare.plant.SetPositionsAndVelocities(
        bare.plant.GetMyMutableContextFromRoot(floor.get_mutable_context()), x)
    floor.Initialize()
    return rig, floor


def _advance_us_per_step(simulator, seconds):
    """CPU time of this process per 1 ms step, µs (less sensitive than wall time to the
    other processes of a shared machine)."""
    start = time.process_time()
    simulator.AdvanceTo(simulator.get_context().get_time() + seconds)
    return (time.process_time() - start) / seconds * 1e3


def _stack_alone(cascade, x_hand, tau_contact):
    """The hand stack alone (hand driver, finger loop, grasp check, as the cascade driver
    wires them) on constant inputs: the rig's settled hand state and contact torques."""
    from assistive_drake.drivers.hand import add_finger_loop
    from assistive_drake.hand import FrictionConeGraspCheck, HandDriver as Planner
    from assistive_drake.hand import HandKinematics
    from assistive_drake.robot_plant import make_parser
    kin = HandKinematics("package://assistive_drake/hand5.sdf")
    builder = DiagramBuilder()
    state = builder.AddSystem(ConstantVectorSource(x_hand))
    contact = builder.AddSystem(ConstantVectorSource(tau_contact))
    command = builder.AddSystem(ConstantVectorSource([float(HandMode.GRASP), 2.0]))
    kp, _ = cascade.cascade.per_joint(kin.joint_names)
    driver = builder.AddSystem(Planner(kin, kp, cascade.driver))
    loop = add_finger_loop(builder, cascade, kin.joint_names, kin.effort, 0,
                           state.get_output_port(), contact.get_output_port())
    check = builder.AddSystem(FrictionConeGraspCheck(kin, cascade.check,
                                                     filtered_input=cascade.loop == "linear"))
    builder.Connect(command.get_output_port(), driver.get_input_port_hand_command())
    builder.Connect(driver.get_output_port_desired_position(), loop.desired_position)
    builder.Connect(state.get_output_port(), check.get_input_port_estimated_state())
    builder.Connect(loop.check_torque, check.get_input_port_measured_torque())
    builder.Connect(driver.get_output_port_desired_force(), check.get_input_port_desired_force())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return simulator


def hand_stack_timing(repeats: int, seconds: float = 0.5):
    """Two figures per stack: the stack alone on the rig's settled inputs (its own cost), and
    the rig minus the same plant replaying the settled actuation (includes any change of the
    contact solver's work)."""
    sims = {name: _rig(cascade) for name, cascade in HAND_STACKS.items()}
    rig, _ = sims["linear"]
    station_context = rig.get_context()
    diagram = rig.get_system()
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    pc = plant.GetMyContextFromRoot(station_context)
    hand = plant.GetModelInstanceByName("hand5")
    x_hand = plant.GetPositionsAndVelocities(pc, hand).copy()
    tau_c = plant.get_generalized_contact_forces_output_port(hand).Eval(pc).copy()
    alone = {name: _stack_alone(cascade, x_hand, tau_c) for name, cascade in HAND_STACKS.items()}
    samples = collections.defaultdict(list)
    for _ in range(repeats):  # interleaved
        for name, (rig, floor) in sims.items():
            samples[name, "alone"].append(_advance_us_per_step(alone[name], seconds))
            samples[name, "rig"].append(_advance_us_per_step(rig, seconds))
            samples[name, "floor"].append(_advance_us_per_step(floor, seconds))
    for name in HAND_STACKS:
        med = {k: statistics.median(samples[name, k]) for k in ("alone", "rig", "floor")}
        emit(figure="hand_stack_us_per_step", stack=name, value=med["alone"],
             repeats=repeats, samples=[round(v, 1) for v in samples[name, "alone"]])
        emit(figure="hand_rig_minus_plant_us_per_step", stack=name,
             value=med["rig"] - med["floor"], rig_us_per_step=med["rig"],
             plant_us_per_step=med["floor"], repeats=repeats)


def broad_placements(rng, n):
    """The calibration distribution of the check's defaults: (placement, fill)."""
    out = []
    for i in range(n):
        if i % 2 == 0:
            placement = GraspPlacement(
                offset_x=float(rng.uniform(-0.03, 0.02)), offset_y=float(rng.uniform(-0.004, 0.008)),
                offset_z=float(rng.uniform(-0.005, 0.035)), roll_deg=float(rng.uniform(-4, 4)),
                pitch_deg=float(rng.uniform(-4, 4)))
        else:
            placement = GraspPlacement(
                offset_x=float(rng.uniform(-0.1, 0.02)), offset_y=float(rng.uniform(-0.015, 0.015)),
                offset_z=float(rng.uniform(-0.005, 0.09)), roll_deg=float(rng.uniform(-10, 10)),
                pitch_deg=float(rng.uniform(-10, 10)))
        out.append((placement, str(rng.choice(["empty", "half", "full"]))))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds of the timing runs (default: the scenario's)")
    parser.add_argument("--contact", choices=sorted(CONTACT_MODELS), default=None)
    parser.add_argument("--hand-stack", action="store_true",
                        help="time the hand stack per 1 ms step (C++ loop vs Python)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", type=int, default=0, metavar="N",
                        help="placements per seed for the accuracy figure (0: none)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[11, 12])
    parser.add_argument("--no-timing", action="store_true")
    parser.add_argument("--dump", default=None, metavar="PATH",
                        help="write every placement's outcome as JSON lines to PATH")
    args = parser.parse_args()
    scenario = load_scenario("grasp")
    config = copy.deepcopy(scenario.plant_config)
    if args.contact:
        config.contact_model = CONTACT_MODELS[args.contact]
    scenario = dataclasses.replace(scenario, plant_config=config, recording=dataclasses.replace(
        scenario.recording, html=False))
    contact = scenario.plant_config.contact_model
    duration = scenario.simulation.duration if args.duration is None else args.duration

    if args.hand_stack:
        hand_stack_timing(args.repeats)
    built = build_diagram(scenario)
    emit(figure="grasp_build_time_s", value=built.build_time_s, contact_model=contact)
    if not args.no_timing:
        wall_grasp = run(built.diagram, built.create_context(), duration)
        emit(figure="grasp_realtime_factor", value=duration / wall_grasp, sim_s=duration,
             wall_s=wall_grasp, contact_model=contact)
        diagram, context = plant_alone(scenario, lambda station: start_posture(scenario))
        wall_plant = run(diagram, context, duration)
        emit(figure="plant_constant_actuation_realtime_factor", value=duration / wall_plant,
             sim_s=duration, wall_s=wall_plant, contact_model=contact)
        emit(figure="wall_ratio_grasp_vs_plant", value=wall_grasp / wall_plant,
             contact_model=contact)

    dump = open(args.dump, "w") if args.dump else None
    for seed in args.seeds if args.accuracy else []:
        rng = np.random.default_rng(seed)
        confusion = collections.Counter()
        unsafe = 0
        start = time.perf_counter()
        for placement, fill in broad_placements(rng, args.accuracy):
            r = run_placement(built, placement, fill)
            confusion[r.truth.situation, r.check] += 1
            unsafe += r.check == "valid" and not r.truth.between_fingers
            if dump is not None:
                dump.write(json.dumps(dict(
                    seed=seed, placement=dataclasses.asdict(placement), fill=fill,
                    check=r.check, truth=r.truth.situation, touching=r.truth.touching,
                    wrap=r.truth.wrap, tilt_deg=r.truth.tilt_deg,
                    axis_mm=(1000 * r.truth.axis_offset).tolist(),
                    gamma_deg=r.gamma_deg.round(2).tolist(),
                    force_error_N=r.force_error_N.round(3).tolist(),
                    contact_force=r.contact_force.round(3).tolist())) + "\n")
        right = sum(v for (t, c), v in confusion.items() if t == c)
        emit(figure="grasp_check_accuracy", seed=seed, placements=args.accuracy,
             right=right, accuracy=right / args.accuracy,
             valid_without_object_between=unsafe, contact_model=contact,
             confusion={f"{t}->{c}": v for (t, c), v in sorted(confusion.items())},
             wall_s=time.perf_counter() - start)


if __name__ == "__main__":
    main()
