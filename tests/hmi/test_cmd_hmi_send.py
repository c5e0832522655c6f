"""``assistive-drake hmi-send``: stdin lines reach a real UdpHmiSource; keyboard and
joystick decoding without any library."""

import io
import struct
import sys

import numpy as np
import pytest

from assistive_drake.cli import main
from assistive_drake.commands.hmi_send import (JoystickReader, KeyboardMapper, parse_keys,
                                               parse_line)
from assistive_drake.hmi import UdpHmiParams, UdpHmiSource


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


def test_parse_line():
    assert parse_line("  # nothing") is None
    assert parse_line("1 2 3 1") == ([1.0, 2.0, 3.0], True)
    with pytest.raises(ValueError, match="finite"):
        parse_line("nan 0 0")


def test_keys_and_mapper():
    assert parse_keys(b"w\x1b[Dq \x1b[5~") == ["w", "left", "q", "space", "pgup"]
    keys = KeyboardMapper(speed=0.05, hold_s=0.5)
    keys.press("w", 0.0)
    keys.press("left", 0.1)
    keys.press("space", 0.1)
    v, trig = keys.sample(0.2)
    assert v == [0.05, 0.05, 0.0] and trig
    v, trig = keys.sample(0.55)  # x expired (pressed at 0), y still held
    assert v == [0.0, 0.05, 0.0] and not trig
    keys.press("x", 0.6)
    assert keys.sample(0.6)[0] == [0.0, 0.0, 0.0]
    keys.press("q", 0.7)
    assert keys.quit


def test_joystick_events_from_a_device_file(tmp_path):
    ev = JoystickReader.EVENT
    dev = tmp_path / "js0"
    dev.write_bytes(b"".join([
        ev.pack(0, 0, 0x82, 0),           # init axis 0 = 0
        ev.pack(10, -32767, 0x02, 1),     # stick forward: axis 1 negative → +x
        ev.pack(20, 16384, 0x02, 0),      # stick right: → −y
        ev.pack(30, 1000, 0x02, 4),       # inside the dead zone
        ev.pack(40, 1, 0x01, 0),          # button 0 pressed
        ev.pack(50, 0, 0x01, 0),          # …and released before the sample
    ]))
    stick = JoystickReader(str(dev), speed=0.1)
    try:
        stick.poll()
        v, trig = stick.sample()
        np.testing.assert_allclose(v, [0.1, -0.1 * 16384 / 32767, 0.0])
        assert trig  # a click between two samples is not lost
        assert stick.sample()[1] is False
    finally:
        stick.close()


def test_keyboard_mode_on_a_real_terminal():
    """hmi-send in a pseudo-terminal: 'w' moves +x, space triggers, 'q' quits."""
    import os
    import pty
    import socket
    import subprocess

    from assistive_drake.hmi import parse_packet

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
