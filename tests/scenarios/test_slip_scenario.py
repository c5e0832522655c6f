"""The slip scenario: the adaptive regrasp holds both bottles with about the minimum force;
a fixed 1.05 N grasp drops the full bottle; squeezing uses far more; bias and dropouts."""

import argparse
import dataclasses
import functools
import json

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.cli import main
from assistive_drake.drivers.gripper import min_holding_force
from assistive_drake.bottle import BOTTLE_FILL_MASS_KG
from assistive_drake.scenario import ScenarioError
from assistive_drake.scenarios import slip
from assistive_drake.bottle import bottle_spatial_inertia

LIFT_START = 1.0  # the scenario lifts at 5 s; 1 s of grasp settles the 1.05 N here
DURATION = 3.2    # the 2 s lift ends at 3 s


def _options(*argv):
    parser = argparse.ArgumentParser()
    slip.add_arguments(parser)
    return parser.parse_args(list(argv))


def _with_slip_sensor(scenario, **changes):
    gripper = scenario.drivers.gripper
    params = dataclasses.replace(gripper.params, slip_sensor=dataclasses.replace(
        gripper.params.slip_sensor, **changes))
    return dataclasses.replace(scenario, drivers=dataclasses.replace(
        scenario.drivers, gripper=dataclasses.replace(gripper, **{gripper.kind: params})))


@functools.lru_cache(maxsize=None)
def run(fill, controller="adaptive", duration=DURATION, bias=0.0, dropouts=False):
    s = slip.apply_arguments(load_scenario("slip"), _options(
        "--bottle", fill, "--controller", controller, "--lift-start", str(LIFT_START),
        "--force-bias", str(bias)))
    if dropouts:  # 50 ms windows while the bottle slips and while it is held, random ones too
        s = _with_slip_sensor(s, dropout_windows=[[1.08, 1.13], [1.2, 1.25], [2.0, 2.05]],
                              dropout_rate=5.0, dropout_duration_s=0.02)
    built = build_diagram(s)
    result = simulate(built, duration, progress=False, record=False)
    return built, result.metrics, slip.run_data(built, result.simulator.get_context())


def test_loads_and_builds_with_named_systems():
    s = load_scenario("slip")
    assert type(s).__name__ == "SlipScenario" and s.drivers.arm is None
    assert s.drivers.gripper.kind == "slip_adaptive"
    assert s.plant_config.discrete_contact_approximation == "similar"
    built = build_diagram(s)
    names = [x.get_name() for x in built.diagram.GetSystems()]
    inside = [x.get_name() for x in built.station.diagram.GetSystems()]
    for where in (names, inside):
        assert len(where) == len(set(where)) and all(n and "@" not in n for n in where)
    assert {"station", "lift_trajectory", "lift_feedforward", "gripper_command"} <= set(names)
    assert {"plant", "scene_graph", "finger_force_sensor", "slip_sensor", "grasp_controller",
            "gripper_drive"} <= set(inside)
    plant = built.station.plant
    assert built.station.arm is None and plant.HasJointNamed("lift_z")
    assert {"lift.desired_state", "lift.actuation", "gripper.command"} <= set(
        built.station.input_names())
    assert type(built.driver("grasp_controller")).__name__.startswith(
        "SlipAdaptiveGraspController")
    assert set(built.parts) == {"lift_trajectory", "lift_feedforward", "gripper_command"}


@pytest.mark.parametrize("controller", ["fixed", "squeeze"])
def test_baselines_use_the_force_controller(controller):
    s = slip.apply_arguments(load_scenario("slip"), _options("--controller", controller))
    built = build_diagram(s)
    expected = 1.05 if controller == "fixed" else 20.0  # gripper2's effort limit
    assert built.driver("grasp_controller").force == expected


def test_bottle_fill_is_a_context_parameter():
    """One diagram, two contexts: the fill (mass, and so the minimum grip) is a parameter."""
    built = build_diagram(load_scenario("slip"))
    plant = built.station.plant
    (b,) = plant.GetBodyIndices(built.station.bottle)
    mu = 2 * 1.2 * 1.0 / (1.2 + 1.0)  # pads 1.2, bottle 1.0 in the SDFs, Drake's rule
    for fill in ("half", "full"):
        context = built.create_context()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        plant.get_body(b).SetSpatialInertiaInBodyFrame(plant_context,
                                                       bottle_spatial_inertia(fill))
        m = min_holding_force(built.station, plant_context)
        assert m["friction_pad_bottle"] == pytest.approx(mu)
        assert m["bottle_mass_kg"] == pytest.approx(BOTTLE_FILL_MASS_KG[fill])
        assert m["min_holding_force_N"] == pytest.approx(
            BOTTLE_FILL_MASS_KG[fill] * 9.81 / (2 * mu))
    assert built.scenario.bottle.fill == "half"  # the scenario was not touched


def test_cli_options_make_a_new_scenario():
    s = load_scenario("slip")
    state = lambda: [dataclasses.asdict(x) for x in (s.drivers, s.bottle, s.lift, s.task)]
    before = state()
    new = slip.apply_arguments(s, _options("--bottle", "full", "--controller", "fixed",
                                           "--force-bias", "0.2", "--lift-start", "2"))
    assert state() == before  # not mutated
    gripper = new.drivers.gripper
    assert (new.bottle.fill, gripper.kind) == ("full", "fixed")
    assert gripper.slip_adaptive is None and gripper.fixed.law.force_N == 1.05
    assert gripper.fixed.force_sensor.gain_bias == 0.2 and new.lift.start_s == 2.0
    # The drive and sensors of the file's kind carry over to the new one.
    assert gripper.fixed.slip_sensor == s.drivers.gripper.slip_adaptive.slip_sensor
    assert gripper.fixed.drive == s.drivers.gripper.slip_adaptive.drive
    assert slip.apply_arguments(s, _options()) is s
    with pytest.raises(SystemExit):
        _options("--controller", "gentle")
    with pytest.raises(ScenarioError, match="--force-bias"):
        slip.apply_arguments(s, _options("--force-bias", "-1.5"))


def test_bad_scenario_values(tmp_path):
    base = "diagram: slip\ndirectives:\n- add_directives:\n" \
           "    file: package://assistive_drake/slip.dmd.yaml\n"
    gripper = "drivers: {gripper: {slip_adaptive: {}}, %s}\n"
    for body, fragment in (
            ("drivers: {}\n", "drivers.gripper: the slip rig needs the gripper's driver"),
            (gripper % "arm: {hold: {}}", "drivers.arm: the slip rig has no arm"),
            ("drivers: {gripper: {slip_adaptive: {law: {gamma1: -1}}}}\n",
             "drivers.gripper.slip_adaptive.law.gamma1"),
            ("drivers: {gripper: {slip_adaptive: {slip_sensor: {deadband: -0.1}}}}\n",
             "drivers.gripper.slip_adaptive.slip_sensor.deadband"),
            ("drivers: {gripper: {fixed: {}}}\nlift: {duration_s: 0}\n", "lift.duration_s"),
            ("drivers: {gripper: {fixed: {}}}\ntask: {controller: adaptive}\n",
             "task.controller")):
        path = tmp_path / "bad.scenario.yaml"
        path.write_text(base + body)
        with pytest.raises(ScenarioError, match=fragment) as info:
            load_scenario(path)
        assert "\n" not in str(info.value)


def test_simulating_the_same_diagram_twice_gives_the_same_run():
    """No state on Python objects: the noise of both sensors is drawn per sample from the
    seed, so a second run of the same BuiltDiagram repeats the first bit for bit."""
    built = build_diagram(load_scenario("slip"))
    runs = [slip.run_data(built, simulate(built, 0.4, progress=False, record=False)
                          .simulator.get_context()) for _ in range(2)]
    for key in ("measured_force", "applied_force", "slip_velocity", "finger_command"):
        np.testing.assert_array_equal(runs[0][key], runs[1][key])
    assert np.std(runs[0]["measured_force"] - runs[0]["applied_force"]) > 0.005  # noisy


def test_cli_run_writes_metrics_and_figure(tmp_path, capsys):
    assert main(["run", "slip", "--bottle", "full", "--controller", "fixed", "--duration",
                 "0.3", "--no-html", "--no-progress", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("dropped", "final_force_N", "min_holding_force_N", "slip_distance_m",
                "slip_detected_s"):
        assert key in m
    assert m["controller"] == "fixed" and m["bottle_fill"] == "full"
    assert m["bottle_mass_kg"] == pytest.approx(BOTTLE_FILL_MASS_KG["full"])
    assert m["sim_time_s"] == pytest.approx(0.3)
    # Before the lift (5 s): nothing lifted, nothing slipped, the fingers still closing.
    assert not m["dropped"] and m["slip_detected_s"] is None
    assert abs(m["gripper_lift_m"]) < 1e-4 and abs(m["bottle_lift_m"]) < 1e-4
    assert m["max_force_N"] < 1.05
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
