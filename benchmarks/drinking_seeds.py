"""The drinking task over participants: one trial per seed (the participant's recording
session), with and without assistance, side by side with the paper (Vogel et al. 2015,
§6.3: 4 of 6 trials succeed, 80–130 s, 25–47 % of the time in assistive skills).

    python benchmarks/drinking_seeds.py [--seeds 0 1 2 3 4 5] [--assistance on off]
                                        [--duration 150] [--scenario drinking]

One JSON line per trial, then one per condition (successes, median task time, assistive
fraction). Trials run one after another on one core (a trial takes about 30–100 s).
"""

import argparse
import dataclasses
import statistics

from common import emit

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.tasks import TaskOptions, apply_options

KEYS = ("success", "task_complete", "task_time_s", "assistive_fraction", "triggers",
        "ignored_triggers", "grasp_attempts", "failed_grasps", "dropped", "knocked_over",
        "final_mode",
        "bottle_upright_error_m", "object_displacement_m", "max_wall_penetration_m",
        "sim_time_s", "wall_time_s", "realtime_factor")


def trial(scenario, seed: int, assistance: str, duration: float) -> dict:
    s = dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation,
                                                                     seed=seed))
    s = apply_options(s, TaskOptions(assistance=assistance == "on"))
    result = simulate(build_diagram(s), duration, progress=False, record=False)
    return {k: result.metrics.get(k) for k in KEYS}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(6)))
    parser.add_argument("--assistance", nargs="+", choices=("on", "off"), default=["on", "off"])
    parser.add_argument("--duration", type=float, default=150.0)
    parser.add_argument("--scenario", default="drinking")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    for assistance in args.assistance:
        rows = []
        for seed in args.seeds:
            row = trial(scenario, seed, assistance, args.duration)
            rows.append(row)
            emit(figure="trial", scenario=args.scenario, assistance=assistance, seed=seed,
                 **row)
        done = [r for r in rows if r["success"]]
        emit(figure="condition", scenario=args.scenario, assistance=assistance,
             trials=len(rows), successes=len(done),
             median_task_time_s=(statistics.median(r["task_time_s"] for r in done)
                                 if done else None),
             assistive_fraction=[round(r["assistive_fraction"], 3) for r in done],
             failed_grasps=sum(r["failed_grasps"] for r in rows),
             paper={"successes": "4 of 6", "task_time_s": "80-130",
                    "assistive_fraction": "0.25-0.47"})


if __name__ == "__main__":
    main()
