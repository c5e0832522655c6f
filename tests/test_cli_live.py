"""``run NAME --live``: Meshcat's server while the run goes at the asked realtime rate, its
URL printed and serving the viewer, Ctrl-C stops cleanly and writes what was simulated, and a
port in use is a one-line error (exit 2)."""

import json
import signal
import socket
import time
import urllib.request

import pytest

from assistive_drake.cli import main


def test_a_port_in_use_is_a_one_line_error(tmp_path, capsys):
    busy = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    busy.bind(("127.0.0.1", 0))
    busy.listen(1)
    port = busy.getsockname()[1]
    try:
        assert main(["run", "reach", "--live", "--port", str(port), "--duration", "0.1",
                     "--no-progress", "--out", str(tmp_path)]) == 2
    finally:
        busy.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot start Meshcat on port {port}" in err[0], err


@pytest.mark.slow
def test_live_serves_the_viewer_keeps_the_rate_and_ctrl_c_writes_the_run(tmp_path, live_run):
    launched = time.perf_counter()
    proc, url = live_run("reach", "--rate", "1.0", "--duration", "60")
    page = urllib.request.urlopen(url, timeout=10).read().decode()
    assert "meshcat" in page.lower()
    time.sleep(4.0)
    proc.send_signal(signal.SIGINT)
    paced_s = time.perf_counter() - launched
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    assert "interrupted, what was simulated is written" in out
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["interrupted"] is True
    # Some of the run was simulated, and no more than the wall time it had at 1x (how much
    # a loaded machine manages in 4 s is not this test's business: CI once made 1.1 s).
    assert 0.0 < metrics["sim_time_s"] < 1.05 * paced_s
    print(f"\nlive reach: {metrics['sim_time_s']:.2f} s simulated, realtime factor "
          f"{metrics['realtime_factor']:.3f}")
    # Paced: never faster than the asked rate (unpaced, reach runs at ~2x here); how close
    # to it a shared machine gets is a benchmark's business, not a test's.
    assert metrics["realtime_factor"] <= 1.05
    assert (tmp_path / "out" / "replay.html").stat().st_size > 10000
