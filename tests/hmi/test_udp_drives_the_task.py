"""A decoder process drives the drinking task over UDP (``hmi: {udp: {...}}``): a scripted
client on loopback moves the TCP the commanded way; a burst of malformed packets and a 1 s
silence stop the arm, tell the user (the planner's suggestion −3) and are counted."""

import socket
import struct

import numpy as np
import pytest

from assistive_drake import build_diagram, load_scenario
from assistive_drake.hmi import pack_packet
from assistive_drake.tasks.task_metrics import _link_metrics
from assistive_drake.typed_yaml import replace_nested


@pytest.fixture
def task(tmp_path):
    path = tmp_path / "udp.scenario.yaml"
    path.write_text("base: drinking\nhmi: {participant: null, udp: {port: 0}}\n"
                    "recording: {html: false}\n")
    built = build_diagram(load_scenario(str(path)))
    source = built.parts["hmi"].systems["hmi"]
    yield built, source
    source.close()


@pytest.mark.slow
def test_a_loopback_client_drives_the_tcp_then_silence_stops_it(task):
    built, source = task
    station, planner = built.station, built.parts["planner"]
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    sc, pc = station.diagram.GetMyContextFromRoot(context), planner.GetMyContextFromRoot(context)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    address = ("127.0.0.1", source.port)
    simulator.AdvanceTo(0.3)
    assert planner.get_output_port_suggestion().Eval(pc)[0] == -3  # nothing came yet
    p0 = station.output("arm.X_WT").Eval(sc)[4:].copy()
    command = np.array([0.0, -0.05, 0.0])
    for k in range(50):  # 1 s of 50 Hz packets, interleaved with the simulation
        client.sendto(pack_packet(k, command, timestamp=0.02 * k), address)
        simulator.AdvanceTo(0.3 + 0.02 * (k + 1))
    moved = station.output("arm.X_WT").Eval(sc)[4:] - p0
    print(f"\nTCP moved {np.round(1e3 * moved, 1)} mm for 1 s at {command} m/s")
    assert moved[1] < -0.035 and abs(moved[0]) < 0.01 and abs(moved[2]) < 0.01
    assert planner.get_output_port_suggestion().Eval(pc)[0] != -3
    # A burst of malformed packets, then nothing for 1 s.
    good = pack_packet(50, command)
    burst = [b"", good[:-1], b"XXXX" + good[4:], pack_packet(51, [0.0, np.nan, 0.0]),
             pack_packet(52, [5.0, 0.0, 0.0]), good, good] * 5
    for data in burst:
        client.sendto(data, address)
    client.close()
    simulator.AdvanceTo(1.3 + 1.0)
    V_WT = station.output("arm.V_WT").Eval(sc)
    assert np.linalg.norm(V_WT[3:]) < 0.002  # stopped
    np.testing.assert_array_equal(planner.get_output_port_V_WT_commanded().Eval(pc),
                                  np.zeros(6))
    assert planner.get_output_port_suggestion().Eval(pc)[0] == -3
    stats = source.stats_dict(source.GetMyContextFromRoot(context))
    print(stats)
    assert stats["accepted"] == 51  # the 50, and the burst's first good one
    assert stats["bad_size"] == 10 and stats["bad_magic"] == 5 and stats["non_finite"] == 5
    assert stats["out_of_range"] == 5 and stats["duplicate"] == 9
    assert stats["stale"] >= 35  # bins after the 0.25 s timeout
    m = _link_metrics(built.parts["hmi"], context)["hmi_packets"]
    assert m["accepted"] == 51 and m["dropped"] == 34 and m["stale_bins"] == stats["stale"]


def test_run_drinking_hmi_udp_on_a_busy_port_is_a_one_line_error(tmp_path, capsys):
    from assistive_drake.cli import main
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    try:
        assert main(["run", "drinking", "--hmi", "udp", "--udp-port",
                     str(busy.getsockname()[1]), "--no-html", "--no-progress",
                     "--duration", "0.1", "--out", str(tmp_path)]) == 2
    finally:
        busy.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "hmi.udp: UdpHmiSource: cannot bind UDP" in err[0], err


def test_a_loopback_client_drives_reach(tmp_path):
    path = tmp_path / "reach_udp.scenario.yaml"
    path.write_text("base: reach\nhmi: {udp: {port: 0}}\nrecording: {html: false}\n")
    built = build_diagram(load_scenario(str(path)))
    source = built.parts["hmi"].systems["hmi"]
    assert "velocity_profile" not in built.parts
    station = built.station
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    sc = station.diagram.GetMyContextFromRoot(context)
    p0 = station.output("arm.X_WT").Eval(sc)[4:].copy()
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for k in range(25):  # 0.5 s at 4 cm/s along x
            client.sendto(pack_packet(k, [0.04, 0.0, 0.0]), ("127.0.0.1", source.port))
            simulator.AdvanceTo(0.02 * (k + 1))
    finally:
        client.close()
        source.close()
    moved = station.output("arm.X_WT").Eval(sc)[4:] - p0
    assert moved[0] > 0.012 and np.all(np.abs(moved[1:]) < 0.004), moved


def test_reach_refuses_a_participant_hmi(tmp_path, capsys):
    from assistive_drake.cli import main
    path = tmp_path / "bad.scenario.yaml"
    path.write_text("base: reach\nhmi: {ideal: {}}\n")
    assert main(["run", str(path), "--no-html", "--no-progress", "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the reach diagram has no task for a participant" in err[0]
