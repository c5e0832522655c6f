"""Grasp outcome against the lateral offset of the hand from the 7.2 cm bottle.

For each lateral offset (the bottle's axis toward the four fingers, +, or the thumb, −) the
grasp scenario approaches, closes and reads the grasp check; where the check says valid the
arm also lifts the bottle 10 cm and the slip is measured. Prints one JSON line per offset and
one with the range of offsets grasped validly; saves the figure (grasp outcome vs offset).

    python benchmarks/grasp_offset_sweep.py [--from -12 --to 12 --step 1] [--fill half]
        [--contact point|hydroelastic_with_fallback] [--no-lift] [--out out/grasp_offset_sweep.png]
"""

import argparse
import copy
import dataclasses
import json
from pathlib import Path

import numpy as np

from assistive_drake import build_diagram, load_scenario
from assistive_drake.analysis import save_figure
from assistive_drake.analysis.grasp_plots import plot_offset_sweep
from assistive_drake.grasp_placement import GraspPlacement
from assistive_drake.experiments.placement import run_placement
from assistive_drake.hand.grasp_truth import bottle_in_hand
from assistive_drake.scenarios.grasp import CONTACT_MODELS
from assistive_drake.bottle import BOTTLE_HEIGHT_M


def emit(**fields):
    print(json.dumps(fields), flush=True)


def valid_range(offsets, states):
    """The contiguous run of 'valid' around the offset nearest 0 (None if it is not valid)."""
    offsets = np.asarray(offsets)
    k = int(np.argmin(np.abs(offsets)))
    if states[k] != "valid":
        return None
    lo = hi = k
    while lo > 0 and states[lo - 1] == "valid":
        lo -= 1
    while hi < len(states) - 1 and states[hi + 1] == "valid":
        hi += 1
    return float(offsets[lo]), float(offsets[hi])


def replot(log: Path, out: Path) -> None:
    rows, summary = [], {}
    for line in log.read_text().splitlines():
        d = json.loads(line)
        if d.get("figure") == "grasp_offset":
            rows.append(d)
        elif d.get("figure") == "valid_lateral_offset_range_mm":
            summary = d
    offsets = np.array([r["offset_y_mm"] for r in rows])
    center = np.array([r["bottle_center_mm"] if r["bottle_center_mm"] is not None
                       else [np.nan, np.nan] for r in rows], dtype=float).T
    slip = np.array([np.nan if r["lift_slip_mm"] is None else r["lift_slip_mm"] for r in rows])
    fig = plot_offset_sweep(offsets, [r["check"] for r in rows], [r["truth"] for r in rows],
                            lift_slip_mm=slip, axis_mm=center,
                            valid_range_mm=summary.get("check"),
                            title=f"7.2 cm bottle ({summary.get('fill', '?')}), 8 cm aperture: "
                                  f"grasp outcome vs lateral offset "
                                  f"({summary.get('contact_model', '?')} contact)")
    emit(figure="offset_sweep_figure", path=str(save_figure(fig, out)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="start", type=float, default=-12.0, help="mm")
    parser.add_argument("--to", dest="stop", type=float, default=12.0, help="mm")
    parser.add_argument("--step", type=float, default=1.0, help="mm")
    parser.add_argument("--fill", default="half")
    parser.add_argument("--contact", choices=sorted(CONTACT_MODELS), default=None)
    parser.add_argument("--no-lift", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("out/grasp_offset_sweep.png"))
    parser.add_argument("--replot", type=Path, default=None, metavar="LOG",
                        help="redraw the figure from this script's JSON lines, no simulation")
    args = parser.parse_args()
    if args.replot is not None:
        replot(args.replot, args.out)
        return

    scenario = load_scenario("grasp")
    config = copy.deepcopy(scenario.plant_config)
    if args.contact:
        config.contact_model = CONTACT_MODELS[args.contact]
    scenario = dataclasses.replace(scenario, plant_config=config, recording=dataclasses.replace(
        scenario.recording, html=False))
    built = build_diagram(scenario)
    script = scenario.script
    offsets = np.arange(args.start, args.stop + 1e-9, args.step)
    check, truth, slip, axis = [], [], [], []
    for offset in offsets:
        placement = GraspPlacement(offset_y=offset / 1000.0)
        run = run_placement(built, placement, args.fill)
        lift_slip = float("nan")
        if run.check == "valid" and not args.no_lift:
            lifted = run_placement(built, placement, args.fill, until=script.end)
            station = built.station
            log = built.logs.read(lifted.context)
            scratch = station.plant.CreateDefaultContext()
            X0 = bottle_in_hand(station, scratch, log.at(script.check_time)["state"])
            X1 = bottle_in_hand(station, station.plant.GetMyContextFromRoot(lifted.context))
            lift_slip = 1000 * float(np.linalg.norm(X1.translation() - X0.translation()))
        check.append(run.check)
        truth.append(run.truth.situation)
        slip.append(lift_slip)
        X_TB = bottle_in_hand(built.station,
                              built.station.plant.GetMyContextFromRoot(run.context))
        center = X_TB @ np.array([0.0, 0.0, BOTTLE_HEIGHT_M / 2])  # in the tcp frame
        upright = run.truth.tilt_deg < 30.0
        axis.append(1000 * center[1:] if upright else np.full(2, np.nan))
        emit(figure="grasp_offset", offset_y_mm=float(offset), check=run.check,
             truth=run.truth.situation, touching=run.truth.touching,
             bottle_center_mm=np.round(axis[-1], 2).tolist() if upright else None,
             bottle_tilt_deg=round(run.truth.tilt_deg, 1),
             lift_slip_mm=None if np.isnan(lift_slip) else round(lift_slip, 3),
             wall_s=round(run.wall_time_s, 3))
    rng_check = valid_range(offsets, check)
    rng_truth = valid_range(offsets, truth)
    emit(figure="valid_lateral_offset_range_mm", check=rng_check, truth=rng_truth,
         step_mm=args.step, fill=args.fill, contact_model=scenario.plant_config.contact_model,
         agreement=float(np.mean([a == b for a, b in zip(check, truth)])))
    fig = plot_offset_sweep(offsets, check, truth, lift_slip_mm=np.array(slip),
                            axis_mm=np.array(axis).T, valid_range_mm=rng_check,
                            title=f"7.2 cm bottle ({args.fill}), 8 cm aperture: grasp outcome "
                                  f"vs lateral offset ({scenario.plant_config.contact_model} "
                                  f"contact)")
    path = save_figure(fig, args.out)
    emit(figure="offset_sweep_figure", path=str(path))


if __name__ == "__main__":
    main()
