"""Every shipped scenario, with the faults it can take, built once and simulated twice gives
the same metrics: no system keeps state or randomness outside the context."""

import dataclasses
import json

import pytest

from assistive_drake import build_diagram, load_scenario
from assistive_drake.scenario_files import available_scenarios
from assistive_drake.safety import FaultConfig
from assistive_drake.simulate import simulate
from assistive_drake.validation import ScenarioError

CANDIDATE_FAULTS = [FaultConfig("hmi_loss", at=0.2, value=0.5),
                    FaultConfig("torque_loss", joint=3, at=0.3, value=0.3),
                    FaultConfig("camera_blackout", at=0.4, until=0.6)]
TIMING = {"wall_time_s", "realtime_factor", "build_time_s"}


def with_faults(name):
    """The scenario with every candidate fault its diagram has a place for."""
    s = load_scenario(name)
    s = dataclasses.replace(s, recording=dataclasses.replace(s.recording, html=False))
    faults = list(CANDIDATE_FAULTS)
    while True:
        candidate = dataclasses.replace(s, faults=list(s.faults) + faults)
        try:
            return build_diagram(candidate), faults
        except ScenarioError as e:
            needed = [f for f in faults if f"{f.kind} needs" in str(e)]
            if not needed and "need drivers.arm.kernel" in str(e):  # a held arm
                needed = [f for f in faults if f.has_joint]
            if not needed:
                raise
            faults.remove(needed[0])


@pytest.mark.slow
@pytest.mark.parametrize("name", available_scenarios())
def test_the_same_built_diagram_simulated_twice_gives_the_same_metrics(name):
    built, faults = with_faults(name)
    first, second = (simulate(built, 1.0, progress=False, record=False).metrics
                     for _ in range(2))
    print(f"\n{name}: faults {[f.kind for f in faults]}")
    for key in set(first) | set(second):
        if key not in TIMING:  # as JSON, where NaN equals NaN
            assert json.dumps(first.get(key)) == json.dumps(second.get(key)), key
