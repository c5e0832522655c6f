"""False alarms of the joint health monitor per hour of task motion: drinking trials with
the default participant (one per seed, assistance on, `health: {}`, no fault) and the
full-bottle lift with the ideal HMI, each run to its end.

    python benchmarks/false_alarms.py [--seeds 0 1 2 3 4 5] [--duration 150]

One JSON line per trial (sim time, the verdict if any), then the total: hours of simulated
task motion and false alarms per hour. A false alarm is any latched verdict (no fault is
injected) or a SAFE_STOP.
"""

import argparse
import dataclasses

from common import emit

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.hmi_config import HmiConfig, IdealHmi
from assistive_drake.safety import JointHealthParams


def trial(scenario, label: str, duration: float) -> dict:
    result = simulate(build_diagram(scenario), duration, progress=False, record=False)
    m = result.metrics
    stops = sum(1 for _, _, target, _ in m["transitions"] if target == "SAFE_STOP")
    alarms = int(m["fault_verdict"] is not None) or stops
    return {"trial": label, "sim_time_s": m["sim_time_s"], "success": m["success"],
            "verdict": m["fault_verdict"], "safe_stops": stops, "false_alarms": alarms}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(6)))
    parser.add_argument("--duration", type=float, default=150.0)
    args = parser.parse_args()
    base = load_scenario("drinking")
    base = dataclasses.replace(base, health=JointHealthParams(),
                               recording=dataclasses.replace(base.recording, html=False))
    rows = []
    for seed in args.seeds:
        s = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation,
                                                                     seed=seed))
        rows.append(trial(s, f"participant seed {seed}", args.duration))
        emit(**rows[-1])
    full = dataclasses.replace(base, hmi=HmiConfig(ideal=IdealHmi()),
                               bottle=dataclasses.replace(base.bottle, fill="full"))
    rows.append(trial(full, "ideal HMI, full bottle", args.duration))
    emit(**rows[-1])
    hours = sum(r["sim_time_s"] for r in rows) / 3600.0
    alarms = sum(r["false_alarms"] for r in rows)
    emit(figure="false alarms per hour of task motion", hours=round(hours, 4),
         false_alarms=alarms, per_hour=alarms / hours if hours else None)


if __name__ == "__main__":
    main()
