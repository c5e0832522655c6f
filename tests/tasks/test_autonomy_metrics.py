"""autonomy_metrics on a scripted trial: two objects, the planner's transitions and a state
log written by hand — reach and grasp+lift, wrong-object grasps, pushes before a grasp, the
user's share, the free path."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from assistive_drake.parts.logs import LogTrace
from assistive_drake.planner import Transition
from assistive_drake.resources import models_dir
from assistive_drake.robot_plant import make_parser
from assistive_drake.tasks.autonomy_metrics import autonomy_metrics


@pytest.fixture(scope="module")
def plant():
    plant = MultibodyPlant(0.001)
    parser = make_parser(plant)
    for name in ("bottle", "glass"):
        parser.AddModels(str(models_dir() / f"{name}.sdf"))
    plant.Finalize()
    return plant


def states(plant, bottle_xy, glass_xy):
    """(n_x, samples) from per-sample horizontal positions of the two bodies."""
    context = plant.CreateDefaultContext()
    columns = []
    for (bx, by), (gx, gy) in zip(bottle_xy, glass_xy):
        for name, (x, y) in (("bottle_link", (bx, by)), ("glass_link", (gx, gy))):
            body = plant.GetBodyByName(name)
            plant.SetFreeBodyPose(context, body, RigidTransform([x, y, 0.75]))
        columns.append(plant.GetPositionsAndVelocities(context).copy())
    return np.array(columns).T


def frames(plant):
    return {n: plant.GetFrameByName("center", plant.GetModelInstanceByName(n))
            for n in ("bottle", "glass")}


def test_a_wrong_grasp_a_push_and_the_share(plant):
    t = np.arange(0.0, 10.0, 0.5)  # 20 samples
    n = t.size
    bottle = [(0.0, 0.0)] * n
    # The glass is pushed 3 cm before its (wrong) grasp at 4 s, then carried.
    glass = [(0.2, 0.0)] * 4 + [(0.23, 0.0)] * 4 + [(0.5, 0.5)] * (n - 8)
    mode = np.zeros(n)
    mode[8:] = 2.0                                  # a skill from 4 s on
    share = np.where(np.arange(n) < 4, 0.8, 0.3)    # the user dominant for 4 of 8 MOVE samples
    p = np.zeros((7, n))
    p[4] = np.linspace(0.0, 0.19, n)                # 0.01 m per sample, in x
    log = LogTrace(t, {"state": states(plant, bottle, glass), "mode": mode[None, :],
                       "user_share": share[None, :], "X_WT": p})
    transitions = [Transition(4.0, "MOVE", "grasp", "user: trigger (glass)"),
                   Transition(4.8, "grasp", "lift", "sensor: grasp_valid (VALID)"),
                   Transition(7.0, "lift", "MOVE_WITH_OBJECT", "sensor: position")]
    m = autonomy_metrics(plant, frames(plant), "bottle", log, transitions)
    assert m["reach_s"] == 4.0 and m["grasp_lift_s"] == pytest.approx(3.0)
    assert m["wrong_object_attempts"] == 1 and m["wrong_object_grasps"] == 1
    assert m["objects_pushed"] == 1 and not m["target_pushed_while_aligning"]
    assert m["push_m"]["glass"] == pytest.approx(0.03, abs=1e-6)   # the carry is not a push
    assert m["user_dominant_fraction"] == 0.5
    assert m["user_share_mean"] == pytest.approx((4 * 0.8 + 4 * 0.3) / 8)
    assert m["path_length_m"] == pytest.approx(0.07, abs=1e-9)     # samples 0..7: 7 steps


def test_one_object_unnamed_grasps_are_the_targets(plant):
    """Without candidates the planner names no object: its grasps are the target's, and the
    carry after the valid grasp is not a push."""
    t = np.arange(0.0, 5.0, 0.5)
    n = t.size
    bottle = [(0.0, 0.0)] * 3 + [(0.015, 0.0)] * 2 + [(0.6, 0.4)] * (n - 5)
    log = LogTrace(t, {"state": states(plant, bottle, [(0.2, 0.0)] * n),
                       "mode": np.zeros((1, n)), "X_WT": np.zeros((7, n))})
    transitions = [Transition(2.5, "MOVE", "close", "user: trigger"),
                   Transition(3.3, "close", "hold", "sensor: grasp_valid (VALID)"),
                   Transition(3.4, "hold", "MOVE_WITH_OBJECT", "sensor: timeout")]
    m = autonomy_metrics(plant, {"bottle": frames(plant)["bottle"]}, "bottle", log,
                         transitions)
    assert m["wrong_object_grasps"] == 0 and m["reach_s"] == 2.5
    assert m["target_pushed_while_aligning"] and m["max_push_m"] == pytest.approx(0.015)
    assert m["user_dominant_fraction"] == 1.0  # no shared autonomy


def test_no_valid_grasp(plant):
    t = np.arange(0.0, 2.0, 0.5)
    log = LogTrace(t, {"state": states(plant, [(0, 0)] * 4, [(0.2, 0)] * 4),
                       "mode": np.zeros((1, 4)), "X_WT": np.zeros((7, 4))})
    transitions = [Transition(1.0, "MOVE", "grasp", "user: trigger (bottle)"),
                   Transition(1.8, "grasp", "open_failed", "sensor: grasp_invalid")]
    m = autonomy_metrics(plant, frames(plant), "bottle", log, transitions)
    assert m["reach_s"] is None and m["grasp_lift_s"] is None
    assert m["wrong_object_attempts"] == 0 and m["objects_pushed"] == 0
