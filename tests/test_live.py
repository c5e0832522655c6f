"""Meshcat's server for ``--live``: a port out of range or in use is a one-line
``ScenarioError`` naming it."""

import socket

import pytest

from assistive_drake.live import live_meshcat
from assistive_drake.validation import ScenarioError


@pytest.mark.parametrize("port", [0, 65536])
def test_a_port_out_of_range_is_refused(port):
    with pytest.raises(ScenarioError, match=f"--port: expected 1..65535, got {port}$"):
        live_meshcat(port)


def test_a_port_in_use_is_one_line():
    busy = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    busy.bind(("127.0.0.1", 0))
    busy.listen(1)
    port = busy.getsockname()[1]
    try:
        with pytest.raises(ScenarioError) as info:
            live_meshcat(port)
    finally:
        busy.close()
    assert f"cannot start Meshcat on port {port}" in str(info.value)
    assert "\n" not in str(info.value)
