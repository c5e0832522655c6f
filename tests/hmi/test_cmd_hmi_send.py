"""``assistive-drake hmi-send``: stdin lines reach a real UdpHmiSource, its one-line errors,
and the keyboard in a pseudo-terminal."""

import io
import os
import pty
import socket
import subprocess
import sys

import numpy as np

from assistive_drake.cli import main
from assistive_drake.hmi import UdpHmiParams, UdpHmiSource, parse_packet


def test_stdin_lines_drive_a_udp_source(monkeypatch, capsys):
    with UdpHmiSource(UdpHmiParams(port=0, timeout_s=10.0)) as src:
        ctx = src.CreateDefaultContext()
        monkeypatch.setattr(sys, "stdin", io.StringIO(
            "0.1 0 0 1\n# a comment\n\n0.0, 0.02, -0.03\n0 0.04 0 0\n"))
        assert main(["hmi-send", "--stdin", "--port", str(src.port), "--rate", "1000"]) == 0
        assert "sent 3 packets" in capsys.readouterr().err
        ctx.SetDiscreteState(src.EvalUniquePeriodicDiscreteUpdate(ctx))
        np.testing.assert_allclose(src.get_output_port_velocity().Eval(ctx), [0, 0.04, 0])
        assert src.get_output_port_trigger().Eval(ctx)[0] == 1.0  # the first line's
        stats = src.stats_dict(ctx)
        assert stats["accepted"] == 3 and sum(stats.values()) == 3


def test_bad_stdin_line_and_no_terminal(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", io.StringIO("0.1 0\n"))
    assert main(["hmi-send", "--stdin", "--port", "9"]) == 2
    assert "stdin line 1: expected 'vx vy vz [trigger]'" in capsys.readouterr().err
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))
    assert main(["hmi-send", "--port", "9"]) == 2
    assert "not a terminal" in capsys.readouterr().err
    assert main(["hmi-send", "--stdin", "--speed", "3"]) == 2
    assert "--speed" in capsys.readouterr().err


def test_keyboard_mode_on_a_real_terminal():
    """hmi-send in a pseudo-terminal: 'w' moves +x, space triggers, 'q' quits."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(60.0)  # the child imports drake first: slow on a loaded 2-core machine
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "assistive_drake.cli", "hmi-send", "--port",
         str(rx.getsockname()[1]), "--rate", "100", "--speed", "0.05", "--duration", "20"],
        stdin=slave, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(slave)
    packets = []

    def until(seen, what):
        """Reads packets until ``seen(packet)``: each key waits for its effect, not for a
        fixed time (a loaded machine may take seconds for a 10 ms send period)."""
        while True:
            try:
                packets.append(parse_packet(rx.recv(64))[0])
            except socket.timeout:
                raise AssertionError(f"no packet {what} within 60 s") from None
            if packets[-1] is not None and seen(packets[-1]):
                return

    try:
        until(lambda p: True, "at all")                   # it is running
        os.write(master, b"w")
        until(lambda p: p[2][0] == 0.05, "moving +x after 'w'")
        os.write(master, b" ")
        until(lambda p: p[3] == 1, "triggering after the space bar")
        os.write(master, b"q")
        assert proc.wait(timeout=60) == 0
        rx.settimeout(0.5)
        while True:
            try:
                packets.append(parse_packet(rx.recv(64))[0])
            except socket.timeout:
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
        rx.close()
    assert all(p is not None for p in packets)
    seqs = [p[0] for p in packets]
    assert seqs == sorted(seqs)
    assert any(p[2][0] == 0.05 for p in packets)          # +x while 'w' holds
    assert sum(p[3] for p in packets) == 1                # one trigger packet per press
    assert b"sent" in proc.stderr.read()
