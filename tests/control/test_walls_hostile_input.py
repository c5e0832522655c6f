"""Safety: the walls hold, torques stay finite and limited, whatever the HMI sends.

Hypothesis draws commanded-velocity sequences up to 1 m/s with bursts, sign flips, NaN/Inf
and dropouts; the arm (with the whole control kernel, 1 kHz, on a 1 ms plant) starts a few
centimetres from a box wall, the table wall and a head keep-out sphere.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from assistive_drake.control import ArmControlKernelParams
from assistive_drake.control.virtual_environment import walls_from_params
from assistive_drake.typed_yaml import replace_nested

from kernel_fixtures import REST_Q, kernel_rig, robot_plant, tcp_pose

EFFORT = np.array([320, 320, 176, 176, 110, 40, 40.0])
SEGMENT_S = 0.05
SEGMENTS = 8  # 0.4 s of hostile input per example


class Replay(LeafSystem):
    """Outputs ``sequence[k]`` during [k·SEGMENT_S, (k+1)·SEGMENT_S); set between runs."""

    def __init__(self):
        super().__init__()
        self.sequence = np.zeros((1, 6))
        self.DeclareVectorOutputPort("V_WT_commanded", 6, self._calc)

    def _calc(self, context, output):
        k = min(int(context.get_time() / SEGMENT_S), len(self.sequence) - 1)
        output.SetFromVector(self.sequence[k])


def _tight_walls():
    p = tcp_pose(robot_plant(), REST_Q)[0].translation()
    return replace_nested(ArmControlKernelParams(), {
        "walls.box_min": list(p + [-0.03, -0.03, -0.5]),
        "walls.box_max": list(p + [0.03, 0.5, 0.03]),
        "walls.table_z": float(p[2] - 0.03),
        "walls.head_center": list(p + [0.0, 0.23, 0.0]),  # sphere surface 3 cm away
        "walls.head_radius": 0.20})


@pytest.fixture(scope="module")
def rig():
    params = _tight_walls()
    replay = Replay()
    # The fused kernel: the one the station's arm driver uses (it equals the modular wiring
    # to 1e-10, tests/control/test_arm_control_kernel.py).
    diagram, plant, kernel, logs = kernel_rig(params, command=replay, log_period=0.001,
                                              fused=True)
    return diagram, plant, replay, logs, walls_from_params(params.walls)


special = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 1.0, -1.0, 1e6, -1e6])
component = st.one_of(st.floats(-1.0, 1.0), special)
segment = st.one_of(
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),           # ordinary, ≤ 1 m/s
    st.lists(component, min_size=3, max_size=3),                       # with NaN/Inf/bursts
    st.just([0.0, 0.0, 0.0]),                                          # dropout
)
# A push toward one of the walls (box sides, top, table, head) under the noise, so that
# the walls are really tested, not just the free space between them.
OUTWARD = [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1), (0, 1, 0)]
sequence = st.tuples(
    st.sampled_from(OUTWARD), st.floats(0.3, 1.0),
    st.lists(st.tuples(segment, st.booleans(), st.floats(-0.5, 0.5)),
             min_size=SEGMENTS, max_size=SEGMENTS))


def _velocities(draw):
    outward, push, segments = draw
    rows = []
    for linear, flip, turn in segments:
        v = np.array(linear, dtype=float) * (-1.0 if flip else 1.0)
        with np.errstate(invalid="ignore"):
            v = v + push * np.array(outward, dtype=float)
        rows.append(np.r_[turn, 0.0, 0.0, v])
    return np.array(rows)


def _run(rig, draw) -> float:
    """One hostile run; returns the worst wall penetration (m, < 0: never touched)."""
    diagram, plant, replay, logs, walls = rig
    replay.sequence = _velocities(draw)
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), REST_Q)
    Simulator(diagram, context).AdvanceTo(SEGMENT_S * SEGMENTS)
    p = logs["pose"].FindLog(context).data()[4:]
    u = logs["actuation"].FindLog(context).data()
    assert np.all(np.isfinite(u)), "non-finite torque"
    assert np.all(np.abs(u) <= EFFORT[:, None] + 1e-9), "torque limit exceeded"
    worst = max(-min(float(w.signed_distance_and_normal(p[:, k])[0])
                     for k in range(p.shape[1])) for w in walls)
    assert worst <= 0.01, f"penetrated a wall by {1e3 * worst:.1f} mm"
    return worst


@pytest.mark.slow
def test_walls_hold_under_hostile_input(rig):
    """The property, and that it means something: many runs must press on a wall."""
    worst = []

    @settings(max_examples=200, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(draw=sequence)
    def hostile(draw):
        worst.append(_run(rig, draw))

    hostile()
    touched = np.mean(np.array(worst) > 0)
    print(f"\nworst wall penetration over {len(worst)} hostile runs: "
          f"{1e3 * max(worst):.2f} mm; {100 * touched:.0f}% of runs pressed on a wall")
    assert touched >= 0.25
