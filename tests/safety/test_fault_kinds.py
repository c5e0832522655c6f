"""The fault kinds beyond the arm's encoders and motors, each from a scenario file: a
torque-sensor bias (what the observer and the monitor read), HMI packet loss (the last
packet, then a stale link that commands nothing) and a camera blackout (the tracker loses
the face and holds; it never follows a black image). A fault the diagram has nowhere to put
is a one-line error."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from assistive_drake import build_diagram, load_scenario
from assistive_drake.cli import main
from assistive_drake.validation import ScenarioError


def scenario_file(tmp_path, text):
    path = tmp_path / "f.scenario.yaml"
    path.write_text(text + "recording: {html: false}\n")
    return load_scenario(str(path))


def start(scenario):
    built = build_diagram(scenario)
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    return built, context, simulator


def test_a_torque_sensor_bias_is_what_the_arm_reads(tmp_path):
    s = scenario_file(tmp_path, "base: reach\nfaults:\n"
                      "- {kind: torque_bias, joint: 2, at: 0.2, value: 1.5}\n")
    built, context, simulator = start(s)
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    applied = station.plant.get_net_actuation_output_port(station.arm)
    pc = station.plant.GetMyContextFromRoot(context)
    for t, bias in ((0.1, 0.0), (0.3, 1.5)):
        simulator.AdvanceTo(t)
        reading = station.output("arm.motor_torque").Eval(sc) - applied.Eval(pc)
        np.testing.assert_allclose(reading, np.eye(7)[2] * bias, atol=1e-12)
    # The observer takes the bias for an external torque on that joint (−1.5 N·m).
    simulator.AdvanceTo(0.6)
    tau_ext = station.output("arm.external_torque").Eval(sc)
    print(f"\nbias 1.5 N·m on joint 2: external torque read {tau_ext[2]:+.2f} N·m")
    assert tau_ext[2] == pytest.approx(-1.5, abs=0.15)


@pytest.mark.slow
def test_hmi_packet_loss_uses_the_last_packet_then_stops_the_arm(tmp_path):
    # The ideal HMI drives toward the bottle from t = 0; from 0.5 s every packet is lost.
    s = scenario_file(tmp_path, "base: drinking\nhmi: {participant: null, ideal: {}}\nfaults:\n"
                      "- {kind: hmi_loss, at: 0.5, until: 1.5}\n")
    built, context, simulator = start(s)
    planner = built.parts["planner"]
    link = built.diagram.GetSubsystemByName("hmi_link")
    pc, lc = planner.GetMyContextFromRoot(context), link.GetMyContextFromRoot(context)
    simulator.AdvanceTo(0.45)
    moving = planner.get_output_port_V_WT_commanded().Eval(pc).copy()
    assert np.linalg.norm(moving) > 0.01 and link.get_output_port_stale().Eval(lc)[0] == 0
    simulator.AdvanceTo(0.7)   # within the timeout: the last packet still drives
    assert link.get_output_port_stale().Eval(lc)[0] == 0
    np.testing.assert_allclose(planner.get_output_port_V_WT_commanded().Eval(pc)[3:5],
                               link.get_output_port_velocity().Eval(lc), atol=1e-12)
    simulator.AdvanceTo(1.0)   # 0.5 s without a packet: stale, nothing commanded
    assert link.get_output_port_stale().Eval(lc)[0] == 1
    np.testing.assert_array_equal(planner.get_output_port_V_WT_commanded().Eval(pc),
                                  np.zeros(6))
    simulator.AdvanceTo(1.5)
    V_WT = built.station.output("arm.V_WT").Eval(
        built.station.diagram.GetMyContextFromRoot(context))
    assert np.linalg.norm(V_WT[3:]) < 0.005   # the arm has stopped
    simulator.AdvanceTo(1.7)   # the link is back
    assert link.get_output_port_stale().Eval(lc)[0] == 0
    lost, stale = link.get_output_port_link_stats().Eval(lc)
    print(f"\nlost {lost:.0f} packets, stale for {stale:.0f} periods")
    assert lost == 50 and 30 <= stale <= 40


def loss_counts(link, seconds=10.0):
    context = link.CreateDefaultContext()
    link.get_input_port_velocity().FixValue(context, [0.1, 0.0])
    link.get_input_port_trigger().FixValue(context, [0.0])
    Simulator(link, context).AdvanceTo(seconds)
    return link.get_output_port_link_stats().Eval(context).copy()


def test_partial_packet_loss_is_seeded_and_the_same_system_loses_the_same_packets_twice():
    from assistive_drake.safety import FaultConfig, HmiLinkFaults
    # One system simulated twice: with its generator on the object (as before) it lost 50
    # and then 44 packets; keyed by (seed, packet number) the losses repeat.
    link = HmiLinkFaults([FaultConfig("hmi_loss", at=0.0, value=0.3)], 2, 0.02, seed=4)
    first, second = loss_counts(link), loss_counts(link)
    np.testing.assert_array_equal(first, second)
    assert 0.25 * 501 < first[0] < 0.35 * 501   # 30 % of 501 packets
    # 0.3⁴ of the 0.25 s gaps (13 packets in a row) practically never happen: never stale.
    assert first[1] == 0
    other = HmiLinkFaults([FaultConfig("hmi_loss", at=0.0, value=0.3)], 2, 0.02, seed=5)
    assert loss_counts(other)[0] != first[0]   # another seed, other packets


@pytest.mark.slow
def test_a_camera_blackout_loses_the_face_and_holds_the_target(tmp_path):
    s = scenario_file(tmp_path, "base: drinking_face\nfaults:\n"
                      "- {kind: camera_blackout, at: 1.0, until: 1.6}\n")
    built, context, simulator = start(s)
    tracker = built.diagram.GetSubsystemByName("face_tracker")
    tc = tracker.GetMyContextFromRoot(context)
    simulator.AdvanceTo(0.9)
    assert tracker.get_output_port_valid().Eval(tc)[0] == 1
    before = tracker.GetOutputPort("p_WMouth").Eval(tc).copy()
    simulator.AdvanceTo(1.5)
    image = built.station.output("left_camera.rgb_image").Eval(
        built.station.diagram.GetMyContextFromRoot(context))
    assert not image.data[:, :, :3].any()
    assert tracker.get_output_port_valid().Eval(tc)[0] == 0
    np.testing.assert_array_equal(tracker.GetOutputPort("p_WMouth").Eval(tc), before)
    simulator.AdvanceTo(2.2)
    assert tracker.get_output_port_valid().Eval(tc)[0] == 1


@pytest.mark.parametrize("text, fragment", [
    ("base: reach\nfaults:\n- {kind: hmi_loss, at: 1.0}\n", "hmi_loss needs an HMI"),
    ("base: drinking\nhmi: {participant: null, ideal: {}}\n"
     "faults:\n- {kind: camera_blackout, camera: nose, at: 1.0}\n",
     "camera_blackout needs the camera 'nose'"),
    ("base: reach\nfaults:\n- {kind: torque_bias, joint: 1, at: 1.0}\n",
     "torque_bias needs a value"),
    ("base: reach\nfaults:\n- {kind: hmi_loss, at: 1.0, value: 2}\n", "faults[0].value"),
    ("base: reach\nfaults:\n- {kind: torque_bias, joint: 1, at: 1.0, camera: left, value: 1}\n",
     "only camera_blackout names a camera"),
    ("base: reach\nhealth: {}\nfaults:\n- {kind: actuator_limp, joint: 1}\n",
     "faults[0].at: actuator_limp needs the time it starts"),
    ("base: reach\nhealth: {}\nfaults:\n- {kind: encoder_freeze, at: 1.0}\n",
     "faults[0].joint: encoder_freeze needs the arm joint"),
])
def test_misplaced_faults_are_one_line_errors_exit_2(tmp_path, capsys, text, fragment):
    path = tmp_path / "bad.scenario.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--no-html", "--no-progress", "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0], err


def test_every_arm_fault_kind_runs_from_a_scenario_file(tmp_path):
    """All of them in one file, each on its own joint, the monitor watching."""
    path = tmp_path / "f.scenario.yaml"
    path.write_text("base: reach\nhealth: {}\nfaults:\n"
                    "- {kind: encoder_freeze, joint: 1, at: 0.1}\n"
                    "- {kind: encoder_freeze, joint: 4, at: 0.1, value: 0.5}\n"
                    "- {kind: encoder_offset, joint: 2, at: 0.1, value: 0.01}\n"
                    "- {kind: actuator_limp, joint: 6, at: 0.1, until: 0.2}\n"
                    "- {kind: torque_loss, joint: 0, at: 0.1, value: 0.5}\n"
                    "- {kind: torque_bias, joint: 3, at: 0.1, value: 0.5}\n")
    assert main(["run", str(path), "--no-html", "--no-progress", "--duration", "0.3",
                 "--out", str(tmp_path / "o")]) == 0
