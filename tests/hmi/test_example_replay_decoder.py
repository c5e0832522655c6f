"""examples/replay_decoder.py, the way a lab connects its own decoder: stdlib only, under 60
lines, and every packet it sends is one the UDP HMI accepts, with the file's values."""

import socket
import subprocess
import sys
from pathlib import Path

from assistive_drake.hmi import parse_packet

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_example_is_small_and_stdlib_only():
    text = (EXAMPLES / "replay_decoder.py").read_text()
    assert len(text.splitlines()) < 60
    imports = {line.split()[1] for line in text.splitlines() if line.startswith("import ")}
    assert imports <= {"argparse", "csv", "socket", "struct", "time"}
    assert not any(line.startswith("from ") for line in text.splitlines())


def test_the_replayed_packets_are_accepted_and_carry_the_file(tmp_path):
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.settimeout(5.0)
    proc = subprocess.Popen([sys.executable, str(EXAMPLES / "replay_decoder.py"),
                             str(EXAMPLES / "decoder_output.csv"), "--port",
                             str(receiver.getsockname()[1])], stdout=subprocess.PIPE, text=True)
    packets = []
    try:
        while True:
            data = receiver.recv(2048)
            fields, reason = parse_packet(data, 0.5)
            assert reason is None, reason
            packets.append(fields)
            if fields[1] >= 2.0:  # the file's last row
                break
    finally:
        out, _ = proc.communicate(timeout=10)
        receiver.close()
    assert proc.returncode == 0 and f"sent {len(packets)} packets" in out
    assert [p[0] for p in packets] == list(range(len(packets)))
    assert 60 <= len(packets) <= 110  # ~50 Hz for 2 s
    for sequence, stamp, v, trigger in packets:
        assert v[1] == (-0.05 if stamp < 1.48 else 0.0) or 1.48 <= stamp <= 1.52
        assert not trigger or 1.78 <= stamp <= 1.88
    assert any(p[3] for p in packets)
