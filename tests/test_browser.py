"""Every replay in a real browser: headless Chromium, its network off (a proxy that does not
exist; the replay is self-contained), opens (a) ``replay.html`` of a short run, (b) the
``--live`` URL during a run. Each screenshot must show the scene — the arm's orange in the
region where the camera sees it, not a blank or an error page — and the replay's DOM must
have the animation controls. Without Chromium the tests fail with that reason (``tools/test.sh``
installs it); they never skip."""

import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
from PIL import Image

from assistive_drake.cli import main


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail("Chromium is not installed (apt-get install chromium; bash tools/test.sh installs it)")


def browse(url: str, tmp_path, *args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [chromium(), "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--window-size=800,600",
         "--virtual-time-budget=10000", "--proxy-server=127.0.0.1:9",
         f"--user-data-dir={tmp_path / 'profile'}", *args, url],
        capture_output=True, text=True, timeout=180, cwd=tmp_path)


def arm_pixels(png) -> int:
    """The arm's orange links (arm7.sdf) where the default camera sees the arm."""
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)[60:260, 300:520]
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.sum((r > 200) & (g > 70) & (g < 170) & (b < 90)))


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    assert main(["run", "reach", "--duration", "0.5", "--no-progress", "--out",
                 str(out)]) == 0
    return out / "replay.html"


@pytest.mark.slow
def test_the_replay_renders_the_scene_offline(replay, tmp_path):
    shot = tmp_path / "replay.png"
    result = browse(replay.as_uri(), tmp_path, f"--screenshot={shot}")
    assert result.returncode == 0 and shot.exists(), result.stderr[-2000:]
    pixels = arm_pixels(shot)
    print(f"\nreplay: {pixels} orange arm pixels")
    assert pixels > 150


@pytest.mark.slow
def test_the_replay_has_its_animation_controls(replay, tmp_path):
    dom = browse(replay.as_uri(), tmp_path, "--dump-dom").stdout
    assert "Animations" in dom and ">play<" in dom and ">pause<" in dom
    assert "timeScale" in dom


@pytest.mark.slow
def test_the_live_url_shows_the_running_scene(tmp_path, live_run):
    proc, url = live_run("reach", "--duration", "120", "--no-html")
    time.sleep(1.0)
    shot = tmp_path / "live.png"
    result = browse(url, tmp_path, f"--screenshot={shot}")
    assert result.returncode == 0 and shot.exists(), result.stderr[-2000:]
    pixels = arm_pixels(shot)
    print(f"\nlive: {pixels} orange arm pixels")
    assert pixels > 150
    assert proc.poll() is None  # still running
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out[-2000:]
