"""Simulation: progress, metrics, and the self-contained HTML replay."""

import base64
import re

import pytest
from pydrake.geometry import Meshcat

from assistive_drake.build import build_diagram
from assistive_drake.simulate import simulate, write_html, write_metrics


@pytest.fixture(scope="module")
def recorded_run(drinking, tmp_path_factory):
    meshcat = Meshcat()
    built = build_diagram(drinking, meshcat)
    result = simulate(built, 0.3, progress=False)
    html = write_html(built, tmp_path_factory.mktemp("replay") / "replay.html")
    return built, result, html


def test_metrics(recorded_run):
    _, result, _ = recorded_run
    m = result.metrics
    assert m["sim_time_s"] == pytest.approx(0.3)
    assert m["wall_time_s"] > 0
    assert m["realtime_factor"] == pytest.approx(m["sim_time_s"] / m["wall_time_s"])
    assert m["bottle_mass_kg"] == pytest.approx(0.30)


def test_html_is_self_contained_and_animated(recorded_run):
    _, _, html = recorded_run
    text = html.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500].lower()
    # No network needed to open it: no external scripts, styles or fetches.
    assert not re.search(r"<script[^>]+src\s*=\s*[\"']?(https?:)?//", text, re.I)
    assert not re.search(r"<link[^>]+href\s*=\s*[\"']?(https?:)?//", text, re.I)
    # The scene and the recording are embedded as base64 msgpack commands for the viewer.
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)',
                       text)
    assert blobs
    commands = b"".join(base64.b64decode(b) for b in blobs)
    assert b"set_animation" in commands  # the animation itself
    for model in (b"arm7", b"hand5", b"bottle", b"seated_user", b"table"):
        assert b"/drake/visualizer/" + model in commands, model


def test_bottle_rests_and_arm_holds_for_two_seconds(drinking):
    result = simulate(build_diagram(drinking), 2.0, progress=False, record=False)
    m = result.metrics
    assert m["bottle_displacement_m"] < 1e-3
    assert m["tcp_drift_m"] < 5e-3


def test_run_is_reproducible(drinking):
    a = simulate(build_diagram(drinking), 0.2, progress=False, record=False).metrics
    b = simulate(build_diagram(drinking), 0.2, progress=False, record=False).metrics
    for key in ("tcp_drift_m", "bottle_displacement_m", "arm_joint_drift_max_rad"):
        assert a[key] == b[key]


def test_bad_duration(drinking):
    with pytest.raises(ValueError, match="duration must be > 0"):
        simulate(build_diagram(drinking), -1.0, progress=False, record=False)


def test_write_metrics(tmp_path):
    path = write_metrics({"b": 1, "a": 2.5}, tmp_path / "x" / "metrics.json")
    assert path.read_text().startswith('{\n  "a": 2.5')
