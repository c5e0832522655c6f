"""The gripper driver: exported ports per kind, one-line errors, the command and the force
loop in the station alone (the gripper welded where the slip rig's lift holds it)."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake import load_scenario
from assistive_drake.cli import main
from assistive_drake.drivers.gripper import (GRIPPER_KINDS, FixedGripParams, GripperDriver,
                                             SlipAdaptiveGripParams, SqueezeGripParams)
from assistive_drake.scenario import ScenarioError
from assistive_drake.station import make_station

KINDS = {"slip_adaptive": SlipAdaptiveGripParams, "fixed": FixedGripParams,
         "squeeze": SqueezeGripParams}
OUTPUTS = {"gripper.force": 1, "gripper.true_force": 1, "gripper.desired_force": 1,
           "gripper.slip_velocity": 1, "gripper.true_slip_velocity": 1,
           "gripper.finger_command": 4, "gripper.state": 4}
BASE = ("diagram: slip\ndirectives:\n- add_directives:\n"
        "    file: package://assistive_drake/slip.dmd.yaml\n")


@pytest.fixture(scope="module")
def slip_scenario():
    return load_scenario("slip")


def _weld_gripper(plant, parser):
    """Instead of the slip rig's lift: the gripper's mount welded at the lift's base."""
    plant.WeldFrames(plant.GetFrameByName("lift_base"),
                     plant.GetFrameByName("mount", plant.GetModelInstanceByName("gripper2")))


def _station(scenario, kind, **params):
    gripper = GripperDriver(model_instance="gripper2", **{kind: KINDS[kind](**params)})
    scenario = dataclasses.replace(scenario, drivers=dataclasses.replace(
        scenario.drivers, gripper=gripper))
    return make_station(scenario, pre_finalize=_weld_gripper)


def _sizes(ports):
    return {p.get_name(): p.size() for p in ports}


@pytest.mark.parametrize("kind", GRIPPER_KINDS)
def test_exported_ports_per_kind(slip_scenario, kind):
    station = _station(slip_scenario, kind)
    d = station.diagram
    outputs = _sizes(d.get_output_port(i) for i in range(d.num_output_ports()))
    inputs = _sizes(d.get_input_port(i) for i in range(d.num_input_ports()))
    assert OUTPUTS.items() <= outputs.items()
    assert ("gripper.estimates" in outputs) == (kind == "slip_adaptive")
    if kind == "slip_adaptive":
        assert outputs["gripper.estimates"] == 5
    assert inputs["gripper.command"] == 1
    # The driver feeds the fingers' PD set points; no other gripper input is a driver port.
    assert not [name for name in inputs if name.startswith("gripper.")
                and name != "gripper.command"]
    controller = station.system("grasp_controller")
    expected = {"slip_adaptive": "SlipAdaptiveGraspController", "fixed": "GripperForceController",
                "squeeze": "GripperForceController"}[kind]
    assert type(controller).__name__.startswith(expected)
    if kind != "slip_adaptive":  # fixed: the paper's 1.05 N; squeeze: the effort limit
        assert controller.force == {"fixed": 1.05, "squeeze": 20.0}[kind]
    for name in ("finger_force_sensor", "slip_sensor", "gripper_drive"):
        assert station.system(name).get_name() == name


def _write(tmp_path, drivers: str):
    path = tmp_path / "bad.scenario.yaml"
    path.write_text(BASE + drivers)
    return path


@pytest.mark.parametrize("drivers, fragment", [
    ("drivers: {gripper: {gentle: {}}}\n", r"drivers\.gripper\.gentle"),
    ("drivers: {gripper: {slip_adaptive: {}, fixed: {}}}\n",
     "drivers.gripper: expected exactly one of slip_adaptive, fixed, squeeze, got "
     "slip_adaptive, fixed"),
    ("drivers: {gripper: {model_instance: gripper2}}\n",
     "drivers.gripper: expected exactly one of slip_adaptive, fixed, squeeze, got none"),
    ("drivers: {gripper: {fixed: {law: {force_N: 0.0}}}}\n",
     r"drivers\.gripper\.fixed\.law\.force_N: expected a force > 0 N"),
    ("drivers: {gripper: {squeeze: {drive: {max_speed: -1}}}}\n",
     r"drivers\.gripper\.squeeze\.drive\.max_speed"),
])
def test_bad_driver_is_a_one_line_error(tmp_path, capsys, drivers, fragment):
    path = _write(tmp_path, drivers)
    with pytest.raises(ScenarioError, match=fragment) as info:
        load_scenario(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
    assert main(["run", str(path), "--no-html", "--no-progress",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ")


def test_two_kinds_built_directly_are_refused(slip_scenario):
    gripper = GripperDriver(slip_adaptive=SlipAdaptiveGripParams(), fixed=FixedGripParams())
    scenario = dataclasses.replace(slip_scenario, drivers=dataclasses.replace(
        slip_scenario.drivers, gripper=gripper))
    with pytest.raises(ScenarioError, match="expected exactly one of .* got slip_adaptive, "
                                            "fixed"):
        make_station(scenario, pre_finalize=_weld_gripper)


def test_wrong_sensor_joint_is_a_scenario_error(slip_scenario):
    params = dict(force_sensor=dataclasses.replace(
        SlipAdaptiveGripParams().force_sensor, joint="thumb"))
    with pytest.raises(ScenarioError, match="drivers.gripper.slip_adaptive: .*no joint 'thumb'"):
        _station(slip_scenario, "slip_adaptive", **params)


def _simulate(station, command: float, duration: float):
    context = station.diagram.CreateDefaultContext()
    station.set_default_parameters(station.plant.GetMyMutableContextFromRoot(context))
    station.input("gripper.command").FixValue(context, [command])
    simulator = Simulator(station.diagram, context)
    simulator.AdvanceTo(duration)
    return context


def test_command_adds_to_the_laws_closing_velocity(slip_scenario):
    """At t = 0 the law's output is still 0: the first set-point step is the command's."""
    station = _station(slip_scenario, "fixed")
    context = _simulate(station, 0.01, 0.001)
    q_d = station.output("gripper.finger_command").Eval(context)
    assert q_d[2:] == pytest.approx([0.01, 0.01], rel=1e-9)  # q̇_d, m/s
    assert q_d[:2] == pytest.approx([1e-5, 1e-5], rel=1e-9)  # q_d, m


def test_fixed_grasp_holds_its_force_on_the_standing_bottle(slip_scenario):
    """The force loop closes through the plant: the pads press 1.05 N on the bottle, and the
    sensor reads it within its noise; nothing slips (the bottle stands on the table)."""
    station = _station(slip_scenario, "fixed")
    context = _simulate(station, 0.0, 0.8)
    true = station.output("gripper.true_force").Eval(context)[0]
    measured = station.output("gripper.force").Eval(context)[0]
    assert true == pytest.approx(1.05, abs=0.03)
    assert measured == pytest.approx(true, abs=0.05)  # σ = 10 mN
    assert station.output("gripper.desired_force").Eval(context)[0] == 1.05
    assert abs(station.output("gripper.true_slip_velocity").Eval(context)[0]) < 1e-3
    assert np.isfinite(station.output("gripper.slip_velocity").Eval(context)[0])
