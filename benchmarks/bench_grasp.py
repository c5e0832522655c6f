"""Benchmark: the grasp scenario — wall time against the plant alone, and how often the grasp
check agrees with the ground truth over randomized placements.

Prints one JSON line per figure. Timings are only compared within one run (the machines are
shared): quote ``wall_ratio_grasp_vs_plant``. The accuracy lines use the same distribution
as the calibration of the check's defaults (half near the aligned pose, half across
±15 mm lateral, 0–90 mm depth, −10…+2 cm height, ±10° roll and pitch, all three fills).

    python benchmarks/bench_grasp.py [--duration 2.35] [--contact point|hydroelastic_with_fallback]
        [--accuracy 60] [--seeds 11 12] [--no-timing]
"""

import argparse
import collections
import dataclasses
import json
import time

import numpy as np
from common import emit, plant_alone, run

from assistive_drake import build_diagram, load_scenario
from assistive_drake.scenarios.grasp import (GraspPlacement, placement_poses, run_placement,
                                             solve_arm_ik)


def grasp_start_posture(station):
    """The arm's start posture of the grasp script (IK of the approach pose)."""
    scenario = station.scenario
    _, start, _ = placement_poses(station, scenario.placement,
                                  scenario.script.approach_distance)
    plant = station.plant
    return solve_arm_ik(station, start, plant.GetPositions(plant.CreateDefaultContext(),
                                                           station.arm))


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
    parser.add_argument("--contact", default=None, help="plant_config.contact_model")
    parser.add_argument("--accuracy", type=int, default=0, metavar="N",
                        help="placements per seed for the accuracy figure (0: none)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[11, 12])
    parser.add_argument("--no-timing", action="store_true")
    parser.add_argument("--dump", default=None, metavar="PATH",
                        help="write every placement's outcome as JSON lines to PATH")
    args = parser.parse_args()
    scenario = load_scenario("grasp")
    scenario.recording.html = False
    if args.contact:
        scenario.plant_config.contact_model = args.contact
    contact = scenario.plant_config.contact_model
    duration = scenario.simulation.duration if args.duration is None else args.duration

    built = build_diagram(scenario)
    emit(figure="grasp_build_time_s", value=built.build_time_s, contact_model=contact)
    if not args.no_timing:
        wall_grasp = run(built.diagram, built.create_context(), duration)
        emit(figure="grasp_realtime_factor", value=duration / wall_grasp, sim_s=duration,
             wall_s=wall_grasp, contact_model=contact)
        diagram, context = plant_alone(scenario, grasp_start_posture)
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
