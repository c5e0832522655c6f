"""The wheel carries the models and scenario files, and works outside the checkout."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                           "-w", str(out), str(ROOT)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    (path,) = out.glob("assistive_drake-*.whl")
    return path


@pytest.mark.slow
def test_wheel_contains_models_and_scenarios(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {f"assistive_drake/models/{p.name}" for p in (ROOT / "models").iterdir()
                if p.suffix in (".sdf", ".xml", ".yaml")}
    expected |= {f"assistive_drake/diagrams/{p.name}"
                 for p in (ROOT / "diagrams").glob("*.scenario.yaml")}
    assert "assistive_drake/models/package.xml" in expected
    assert "assistive_drake/models/arm7.sdf" in expected
    assert "assistive_drake/diagrams/drinking.scenario.yaml" in expected
    assert expected <= names, sorted(expected - names)
    assert "assistive_drake/cli.py" in names
    entry_points = [n for n in names if n.endswith("entry_points.txt")]
    assert entry_points
    text = zipfile.ZipFile(wheel).read(entry_points[0]).decode()
    assert "assistive-drake = assistive_drake.cli:main" in text


@pytest.mark.slow
def test_installed_wheel_loads_and_builds_outside_checkout(wheel, tmp_path):
    target = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                           "--target", str(target), str(wheel)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    code = ("import assistive_drake as a, assistive_drake.resources as r;"
            "print(r.models_dir());"
            "b = a.build_diagram(a.load_scenario('drinking'));"
            "print(b.station.plant.num_positions())")
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    models_dir, nq = proc.stdout.split()
    assert Path(models_dir).is_relative_to(target)
    assert int(nq) > 22
