"""The slip scenario: the adaptive regrasp holds both bottles with about the minimum force;
a fixed 1.05 N grasp drops the full bottle; squeezing uses far more; bias and dropouts."""

import argparse
import functools
import json

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.cli import main
from assistive_drake.scenario import BOTTLE_FILL_MASS_KG, ScenarioError
from assistive_drake.scenarios import slip

LIFT_START = 1.0  # the scenario lifts at 5 s; 1 s of grasp settles the 1.05 N here
DURATION = 3.2    # the 2 s lift ends at 3 s


@functools.lru_cache(maxsize=None)
def run(fill, controller="adaptive", duration=DURATION, bias=0.0, dropouts=False):
    s = load_scenario("slip")
    s.bottle.fill, s.task.controller = fill, controller
    s.systems.lift.start_s = LIFT_START
    s.systems.force_sensor.gain_bias = bias
    if dropouts:  # 50 ms windows while the bottle slips and while it is held, random ones too
        s.systems.slip_sensor.dropout_windows = [[1.08, 1.13], [1.2, 1.25], [2.0, 2.05]]
        s.systems.slip_sensor.dropout_rate = 5.0
        s.systems.slip_sensor.dropout_duration_s = 0.02
    built = build_diagram(s)
    result = simulate(built, duration, progress=False, record=False)
    return built, result.metrics, built.run_data(result.simulator.get_context())


def test_loads_and_builds_with_named_systems():
    s = load_scenario("slip")
    assert type(s).__name__ == "SlipScenario" and s.arm_model == ""
    assert s.plant_config.discrete_contact_approximation == "similar"
    built = build_diagram(s)
    names = [x.get_name() for x in built.diagram.GetSystems()]
    assert len(names) == len(set(names)) and all(n and "@" not in n for n in names)
    for expected in ("plant", "scene_graph", "finger_force_sensor", "slip_sensor",
                     "grasp_controller", "gripper_drive", "lift_trajectory"):
        assert expected in names
    plant = built.station.plant
    assert built.station.arm is None and plant.HasJointNamed("lift_z")
    assert type(built.controller).__name__.startswith("SlipAdaptiveGraspController")


@pytest.mark.parametrize("controller", ["fixed", "squeeze"])
def test_baselines_use_the_force_controller(controller):
    s = load_scenario("slip")
    s.task.controller = controller
    built = build_diagram(s)
    expected = 1.05 if controller == "fixed" else 20.0  # gripper2's effort limit
    assert built.controller.force == expected


def test_min_holding_force_is_computed_from_the_model():
    built = build_diagram(load_scenario("slip"))
    for fill in ("half", "full"):
        built.scenario.bottle.fill = fill
        context = built.create_context()
        m = slip.min_holding_force(built.station, built.station.plant.GetMyContextFromRoot(
            context))
        mu = 2 * 1.2 * 1.0 / (1.2 + 1.0)  # pads 1.2, bottle 1.0 in the SDFs, Drake's rule
        assert m["friction_pad_bottle"] == pytest.approx(mu)
        assert m["bottle_mass_kg"] == pytest.approx(BOTTLE_FILL_MASS_KG[fill])
        assert m["min_holding_force_N"] == pytest.approx(
            BOTTLE_FILL_MASS_KG[fill] * 9.81 / (2 * mu))


def test_cli_options():
    parser = argparse.ArgumentParser()
    slip.add_arguments(parser)
    s = load_scenario("slip")
    slip.apply_arguments(s, parser.parse_args(["--bottle", "full", "--controller", "fixed",
                                               "--force-bias", "0.2", "--lift-start", "2"]))
    assert (s.bottle.fill, s.task.controller) == ("full", "fixed")
    assert s.systems.force_sensor.gain_bias == 0.2 and s.systems.lift.start_s == 2.0
    with pytest.raises(SystemExit):
        parser.parse_args(["--controller", "gentle"])
    with pytest.raises(ScenarioError, match="--force-bias"):
        slip.apply_arguments(s, parser.parse_args(["--force-bias", "-1.5"]))


def test_bad_scenario_values(tmp_path):
    base = "diagram: slip\ndirectives:\n- add_directives:\n" \
           "    file: package://assistive_drake/slip.dmd.yaml\n"
    for body, fragment in (("task: {controller: gentle}\n", "task.controller: expected one of"),
                           ("arm_model: arm7\n", "arm_model: the slip rig has no arm"),
                           ("systems: {adaptive: {gamma1: -1}}\n", "systems.adaptive.gamma1"),
                           ("systems: {slip_sensor: {deadband: -0.1}}\n",
                            "systems.slip_sensor.deadband")):
        path = tmp_path / "bad.scenario.yaml"
        path.write_text(base + body)
        with pytest.raises(ScenarioError, match=fragment):
            load_scenario(path)


def test_cli_run_writes_metrics_and_figure(tmp_path, capsys):
    assert main(["run", "slip", "--bottle", "full", "--controller", "fixed", "--duration",
                 "0.3", "--no-html", "--no-progress", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("dropped", "final_force_N", "min_holding_force_N", "slip_distance_m",
                "slip_detected_s", "realtime_factor"):
        assert key in m
    assert m["controller"] == "fixed" and m["bottle_fill"] == "full"
    assert (tmp_path / "figure.png").stat().st_size > 10_000
    assert "slip rig" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("fill", ["half", "full"])
def test_adaptive_regrasp_holds_with_about_the_minimum_force(fill):
    _, m, data = run(fill)
    assert not m["dropped"]
    assert m["bottle_lift_m"] > 0.09
    assert m["slip_detected_s"] is not None and m["slip_arrested_s"] is not None
    assert m["slip_distance_m"] <= 0.005
    assert abs(m["final_force_over_min"] - 1.0) <= 0.15
    # Before the lift the grasp holds the paper's initial 1.05 N.
    before = (data["t"] > LIFT_START - 0.2) & (data["t"] < LIFT_START)
    assert np.mean(data["applied_force"][before]) == pytest.approx(1.05, abs=0.02)
    print(f"\nslip {fill}: final {m['final_force_N']:.3f} N = "
          f"{m['final_force_over_min']:.3f} × m·g/(2μ) ({m['min_holding_force_N']:.3f} N), slip "
          f"{1e3 * m['slip_distance_m']:.2f} mm, lift→detection {m['lift_to_detection_s']:.3f} s,"
          f" lift→arrest {m['lift_to_arrest_s']:.3f} s, creep after arrest "
          f"{1e3 * m['creep_after_arrest_m']:.2f} mm, RTF {m['realtime_factor']:.2f}")


@pytest.mark.slow
def test_fixed_grasp_drops_the_full_bottle():
    _, m, _ = run("full", "fixed", duration=2.0)
    assert m["dropped"] and m["bottle_lift_m"] < 0.005
    assert m["final_force_N"] == pytest.approx(1.05, abs=0.05)
    assert m["slip_distance_m"] > 0.03


@pytest.mark.slow
def test_squeeze_grasp_uses_at_least_twice_the_minimum():
    _, m, _ = run("full", "squeeze", duration=2.0)
    assert not m["dropped"]
    assert m["final_force_N"] >= 2.0 * m["min_holding_force_N"]
    assert m["final_force_N"] == pytest.approx(20.0, rel=0.02)  # the effort limit


@pytest.mark.slow
@pytest.mark.parametrize("bias", [0.2, -0.2])
def test_a_miscalibrated_force_sensor_still_yields_the_minimum_force(bias):
    _, m, _ = run("full", bias=bias)
    assert not m["dropped"] and m["slip_distance_m"] <= 0.005
    assert abs(m["final_force_over_min"] - 1.0) <= 0.15
    assert m["final_force_measured_N"] == pytest.approx((1 + bias) * m["final_force_N"],
                                                        rel=0.02)
    print(f"\nforce-sensor bias {bias:+.0%}: settles on {m['final_force_N']:.3f} N true "
          f"({m['final_force_over_min']:.3f} × min), reads {m['final_force_measured_N']:.3f} N")


@pytest.mark.slow
def test_slip_sensor_dropouts_do_not_open_the_gripper():
    built, m, data = run("full", dropouts=True)
    assert not m["dropped"] and m["slip_distance_m"] <= 0.005
    t, command = data["t"], data["finger_command"]
    missing = ~np.isfinite(data["slip_velocity"])
    assert missing.sum() >= 150  # the three windows and some random dropouts
    # Wherever a reading is missing the finger set points do not move open. The set point
    # step command[k+1] - command[k] comes from the reading logged at k - 1 (sensor, law and
    # drive each hold their output one 1 ms sample).
    steps = np.diff(command)
    from_missing = np.r_[False, missing[:-2]]
    assert np.all(steps[from_missing] >= -1e-12)
    assert np.any(steps[~from_missing] < -1e-7)  # (elsewhere the law does loosen)
    assert abs(m["final_force_over_min"] - 1.0) <= 0.15
