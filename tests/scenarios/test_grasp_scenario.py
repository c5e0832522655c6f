"""The grasp scenario: the four situations of Fig. 4, randomized placements, the 10 cm lift."""

import argparse
import collections
import json

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.cli import main
from assistive_drake.scenario import BOTTLE_FILL_MASS_KG, ScenarioError
from assistive_drake.scenarios.grasp import (SITUATIONS, GraspPlacement, GraspScenario,
                                             apply_arguments, run_placement)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("grasp")


@pytest.fixture(scope="module")
def built(scenario):
    return build_diagram(scenario)


def test_scenario_loads_typed(scenario):
    assert isinstance(scenario, GraspScenario)
    assert scenario.diagram == "grasp"
    assert scenario.plant_config.time_step == 0.001
    s = scenario.script
    assert 0 < s.approach_end < s.close_time < s.check_time < s.lift_end < s.end
    assert scenario.simulation.duration >= s.end


def test_bottle_is_90_percent_of_the_aperture(built):
    """The bottle (7.2 cm) and the open hand's pad planes (8 cm apart), from the models."""
    from pydrake.geometry import Box, Cylinder
    plant = built.station.plant
    inspector = built.station.scene_graph.model_inspector()
    (b,) = plant.GetBodyIndices(built.station.bottle)
    shapes = [inspector.GetShape(g) for g in plant.GetCollisionGeometriesForBody(
        plant.get_body(b))]
    diameter = 2 * next(s for s in shapes if isinstance(s, Cylinder)).radius()
    context = plant.CreateDefaultContext()
    X_WT = plant.GetFrameByName("tcp", built.station.hand).CalcPoseInWorld(context)
    pads = []
    for finger in ("thumb", "index"):
        body = plant.GetBodyByName(f"{finger}_proximal_link", built.station.hand)
        (g,) = plant.GetCollisionGeometriesForBody(body)
        box = inspector.GetShape(g)
        assert isinstance(box, Box)
        X_TB = X_WT.inverse() @ plant.EvalBodyPoseInWorld(context, body) @ \
            inspector.GetPoseInFrame(g)
        pads.append(abs(X_TB.translation()[1]) - box.depth() / 2)
    aperture = sum(pads)
    assert diameter == pytest.approx(0.072)
    assert aperture == pytest.approx(0.080)
    assert diameter / aperture == pytest.approx(0.9)


def test_run_options(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "grasp", "--options"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for option in ("--offset-y", "--offset-z", "--roll", "--fill", "--grasp-force"):
        assert option in out


def test_apply_arguments(scenario):
    s = load_scenario("grasp")
    args = argparse.Namespace(offset_x=None, offset_y=0.01, offset_z=-0.002, roll=3.0,
                              pitch=None, fill="full", grasp_force=3.0)
    apply_arguments(s, args)
    assert (s.placement.offset_y, s.placement.offset_z, s.placement.roll_deg) == \
        (0.01, -0.002, 3.0)
    assert s.bottle.fill == "full" and s.script.grasp_force == 3.0
    bad = argparse.Namespace(offset_x=None, offset_y=0.5, offset_z=None, roll=None,
                             pitch=None, fill=None, grasp_force=None)
    with pytest.raises(ScenarioError, match="placement.offset_y") as info:
        apply_arguments(load_scenario("grasp"), bad)
    assert "\n" not in str(info.value)


def test_bad_scenario_values_are_one_line_errors(tmp_path):
    text = load_scenario("grasp").source
    body = open(text).read().replace("gamma_lim_deg: 10.0", "gamma_lim_deg: -1.0")
    path = tmp_path / "bad.scenario.yaml"
    path.write_text(body)
    with pytest.raises(ScenarioError, match="systems.check.gamma_lim_deg") as info:
        load_scenario(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("situation", list(SITUATIONS))
def test_each_situation_of_fig_4_is_produced_and_classified(built, situation):
    run = run_placement(built, SITUATIONS[situation], "half")
    assert run.truth.situation == situation, run.truth
    assert run.check == situation, (run.gamma_deg, run.force_error_N)
    if situation == "valid":
        assert run.truth.between_fingers and np.all(run.gamma_deg < 10)


def random_placements(rng, n):
    """``n`` placements around the four situations (``n/4`` each), with random offsets,
    rotations and bottle fills: (situation, placement, fill)."""
    ranges = {  # offset_z range (m) per situation; the other offsets and rotations are shared
        "valid": (-0.003, 0.008),
        "not_enclosed": (0.032, 0.040),
        "pushed_out": (0.065, 0.080),
        "no_contact": (0.115, 0.140),
    }
    out = []
    for i in range(n):
        situation = list(ranges)[i % 4]
        lateral = (-0.0015, 0.004) if situation == "valid" else (-0.002, 0.002)
        placement = GraspPlacement(
            offset_x=float(rng.uniform(-0.02, 0.02)), offset_y=float(rng.uniform(*lateral)),
            offset_z=float(rng.uniform(*ranges[situation])),
            roll_deg=float(rng.uniform(-2.0, 2.0)), pitch_deg=float(rng.uniform(-2.0, 2.0)))
        out.append((situation, placement, str(rng.choice(sorted(BOTTLE_FILL_MASS_KG)))))
    return out


@pytest.mark.slow
def test_randomized_placements_are_classified_right(built, scenario):
    """30 placements (offsets, rotations, fills): >= 95 % agree with the ground truth, and the
    check never reports valid when the bottle is not between the thumb and the fingers."""
    rng = np.random.default_rng(scenario.simulation.seed + 4)
    confusion = collections.Counter()
    for situation, placement, fill in random_placements(rng, 30):
        run = run_placement(built, placement, fill)
        truth = run.truth
        confusion[truth.situation, run.check] += 1
        if run.check == "valid":
            assert truth.between_fingers, (placement, fill, truth)
            assert truth.situation == "valid", (placement, fill, truth)
    right = sum(v for (t, c), v in confusion.items() if t == c)
    total = sum(confusion.values())
    print(f"\ngrasp check: {right}/{total} right; confusion (truth, check): "
          f"{dict(confusion)}")
    # Every situation was produced.
    assert {t for t, _ in confusion} == set(SITUATIONS)
    assert right / total >= 0.95


@pytest.mark.slow
def test_aligned_full_bottle_is_lifted_10_cm_without_slipping(scenario):
    """90 % of the aperture, hand aligned: valid, lifted 10 cm, slips < 5 mm (full bottle,
    the heaviest)."""
    s = load_scenario("grasp")
    s.bottle.fill = "full"
    s.recording.html = False
    built = build_diagram(s)
    m = simulate(built, progress=False, record=False).metrics
    keys = ("grasp_state", "lift_slip_m", "lift_height_m", "realtime_factor")
    print(f"\ngrasp + lift: {json.dumps({k: m[k] for k in keys})}")
    assert m["grasp_state"] == "valid"
    assert m["grasp_state_final"] == "valid"
    assert m["lift_slip_m"] < 0.005
    # The TCP rises 10 cm; the impedance spring (1500 N/m) sags under the unmodelled load.
    assert m["lift_height_m"] > 0.095


def test_cli_run_writes_the_metrics(tmp_path, capsys):
    out = tmp_path / "grasp"
    code = main(["run", "grasp", "--offset-y", "0.01", "--no-html", "--no-progress",
                 "--duration", "0.5", "--out", str(out)])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["grasp_state"] in ("no_contact", "valid", "not_enclosed", "pushed_out")
    assert "lift_slip_m" in metrics and metrics["lift_slip_m"] is None  # stopped before lift
    assert metrics["realtime_factor"] > 0
    assert metrics["placement"]["offset_y"] == 0.01
    assert (out / "figure.png").stat().st_size > 10_000


@pytest.mark.slow
def test_aligned_grasp_is_valid_with_hydroelastic_contact():
    """The same check under the models' compliant hydroelastic contact (≈ 3× slower)."""
    s = load_scenario("grasp")
    s.plant_config.contact_model = "hydroelastic_with_fallback"
    built = build_diagram(s)
    run = run_placement(built, SITUATIONS["valid"], "half")
    assert run.truth.situation == "valid"
    assert run.check == "valid", (run.gamma_deg, run.force_error_N)
