"""The fetch scenario: the raised hand triggers, the base stops within Algorithm 2's thresholds
of its goal, the hand reaches the grasp within Algorithm 3's, the grasp is valid (the stages of
the ``fetch`` skill library); the station's drivers and the parts around it; the layout's
checks."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.hand import GraspState
from assistive_drake.scenarios.fetch import GestureWaypoint, check
from assistive_drake.validation import ScenarioError


def quick(scenario):
    """The user raises the hand at once (the scenario file waits 0.5 s first)."""
    motion = [GestureWaypoint(0.0, [0.0, 0.0]), GestureWaypoint(0.5, [2.0, 0.0]),
              GestureWaypoint(2.0, [2.0, 0.0]), GestureWaypoint(3.0, [0.0, 0.0])]
    return dataclasses.replace(scenario, script=dataclasses.replace(scenario.script,
                                                                    user_motion=motion))


@pytest.fixture(scope="module")
def run():
    built = build_diagram(quick(load_scenario("fetch")))
    return built, simulate(built, 13.6, progress=False, record=False)


@pytest.mark.slow
def test_fetch_completes(run):
    built, result = run
    m = result.metrics
    print(f"\nfetch: {m}")
    assert m["success"] and m["final_mode"] == "done"
    assert m["grasp_state"] == GraspState.VALID
    assert m["trigger_time_s"] < 1.0
    # The true errors add perception's (and the base's PD lag) to the servos' stopping
    # thresholds: Algorithm 2's 5 mm / 0.01 rad on the estimated goal; the hand settles on
    # the estimated grasp (Algorithm 3: |e| < 1 cm per axis, 0.02 rad) before it closes, and
    # its true error adds the VVS's, ≤ 5 mm on a rendered fiducial
    # (tests/perception/test_virtual_visual_servo_pose.py). Measured: estimated 5.7 mm,
    # true 11.3 mm along the approach (9.1 mm when the hand started unpowered, the base
    # then stopping 2 mm elsewhere in the camera's view).
    assert m["base_final_error_m"] < 0.01 and m["base_final_error_rad"] < 0.015
    seq = built.part("fetch_sequencer")
    context = result.simulator.get_context()
    arm_done = seq.times(seq.GetMyContextFromRoot(context))["arm_done"]
    estimated = built.logs.read(context).at(arm_done)["arm_error"]
    assert np.abs(estimated[:3]).max() < 0.01 and np.abs(estimated[3:]).max() < 0.02
    assert m["arm_final_error_m"] < 0.01 + 0.005 and m["arm_final_error_rad"] < 0.02
    assert 0 < m["task_time_s"] < 13.0
    # The kernel runs with the detector's default thresholds: its model includes the base's
    # motion, so driving, turning and braking read as no contact (without base_motion_torque
    # the residual reached 1.4× the shoulder's threshold as the base started and stopped).
    assert not m["arm_contact_detected"]
    assert m["peak_external_torque_ratio_base_moving"] < 0.3
    assert m["peak_external_torque_ratio"] < 0.9
    causes = [t.split("(")[1].split(":")[0] for t in m["transitions"]]
    assert causes == ["user", "sensor", "sensor", "sensor", "sensor"]
    modes = [t.target for t in seq.transitions(seq.GetMyContextFromRoot(
        result.simulator.get_context()))]
    assert modes == ["base_servo", "arm_pregrasp", "arm_approach", "grasp", "done"]


@pytest.mark.slow
def test_station_drives_the_robot_and_parts_sit_outside(run):
    built, _ = run
    station = built.station
    assert {"base.command", "arm.V_WT_commanded", "hand.command"} <= set(
        station.input_names())
    assert {"base.pose", "base.X_WB", "base_camera.rgb_image", "arm.X_WT",
            "hand.grasp_state"} <= set(station.output_names())
    for name in ("diff_drive_base", "base_camera", "grasp_check"):
        assert station.diagram.HasSubsystemNamed(name)
    for name in ("fetch_sequencer", "gesture_trigger", "virtual_visual_servo_pose"):
        assert built.diagram.HasSubsystemNamed(name)
        assert not station.diagram.HasSubsystemNamed(name)


@pytest.mark.slow
def test_a_push_while_the_base_drives_is_detected():
    """Default thresholds do not blind the detector: mid-drive (the base accelerating and
    turning toward the table) a 20 N push on link4 is a contact within 50 ms."""
    scenario = quick(load_scenario("fetch"))
    built = build_diagram(dataclasses.replace(
        scenario, recording=dataclasses.replace(scenario.recording, html=False)))
    station = built.station
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(1.6)  # 0.8 s into base_servo
    sc = station.diagram.GetMyMutableContextFromRoot(context)
    assert built.part("fetch_sequencer").mode(
        built.part("fetch_sequencer").GetMyContextFromRoot(context)) == "base_servo"
    assert station.output("arm.contact").Eval(sc)[0] == 0
    push = ExternallyAppliedSpatialForce()
    push.body_index = station.plant.GetBodyByName("link4", station.arm).index()
    push.p_BoBq_B = np.zeros(3)
    push.F_Bq_W = SpatialForce(np.zeros(3), np.array([20.0, 0.0, 0.0]))
    station.input("applied_spatial_force").FixValue(sc, [push])
    t_push, detected = context.get_time(), None
    while context.get_time() < t_push + 0.2 and detected is None:
        simulator.AdvanceTo(context.get_time() + 0.005)
        if station.output("arm.contact").Eval(sc)[0]:
            detected = context.get_time() - t_push
    assert detected is not None and detected <= 0.05, detected


def test_checks():
    s = load_scenario("fetch")
    bad = dataclasses.replace(s, script=dataclasses.replace(s.script, user_motion=[
        GestureWaypoint(1.0, [0.0, 0.0]), GestureWaypoint(0.5, [0.0, 0.0])]))
    with pytest.raises(ScenarioError, match="script.user_motion: expected waypoints at "
                                            "increasing times"):
        check(bad, "fetch.yaml")
    sequencer = dataclasses.replace(s.planner.sequencer, standoff=[0.88])
    with pytest.raises(ScenarioError, match="planner.sequencer.standoff"):
        check(dataclasses.replace(s, planner=dataclasses.replace(
            s.planner, sequencer=sequencer)), "fetch.yaml")
    with pytest.raises(ScenarioError, match="perception.camera"):
        check(dataclasses.replace(s, perception=dataclasses.replace(
            s.perception, camera="head_camera")), "fetch.yaml")
    with pytest.raises(ScenarioError, match="drivers.base.diff_drive: the fetch needs it"):
        check(dataclasses.replace(s, drivers=dataclasses.replace(s.drivers, base=None)),
              "fetch.yaml")
    planner = dataclasses.replace(s.planner, skills="fech")
    with pytest.raises(ScenarioError, match=r"^fetch\.yaml: planner\.skills: no skill library "
                                            r"'fech' \(shipped: assisted, fetch, manual"):
        check(dataclasses.replace(s, planner=planner), "fetch.yaml")
    planner = dataclasses.replace(s.planner, skills="assisted")  # the drinking task's
    with pytest.raises(ScenarioError, match=r"^FetchSequencer: skills\[0\] \(grasp\)\.when"
                                            r"\.holding: not supported by FetchSequencer"):
        check(dataclasses.replace(s, planner=planner), "fetch.yaml")
    with pytest.raises(ScenarioError, match="perception.fiducial_model"):
        build_diagram(dataclasses.replace(s, perception=dataclasses.replace(
            s.perception, fiducial_model="marker")))
