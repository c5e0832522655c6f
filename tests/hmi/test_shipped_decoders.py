"""The decoder files shipped in ``diagrams/decoders/`` load, and the documented command
regenerates them (see ``diagrams/decoders/README.md``).

Every shipped file ``decoder_<d>d.npz`` is made by
``assistive-drake calibrate --dims <d> --out diagrams/decoders/`` with no other option. The
slow tests run that command into a temporary folder and compare the result with the shipped
file. Integers and strings must match exactly. Floats must match to ``_RTOL`` of each array's
largest entry. On the machine that wrote the files the result is byte-identical, at any BLAS
thread count. Another CPU makes OpenBLAS pick other kernels: forcing them here
(``OPENBLAS_CORETYPE=Haswell``) moved the floats by at most 7.5e-15 of the largest entry and
changed no count. A real change (``--seed 1``) moves A by 8e-4 and the other arrays by 5–16 %.
"""

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from assistive_drake.cli import main
from assistive_drake.hmi import SimulatedParticipantParams, load_decoder
from assistive_drake.resources import diagrams_dir

DECODERS = diagrams_dir() / "decoders"
SHIPPED = sorted(p.name for p in DECODERS.glob("decoder_*.npz"))
ROOT = Path(__file__).resolve().parents[2]

# About 1e6 times the kernel-to-kernel noise, and about 1e5 times smaller than a real change.
_RTOL = 1e-9


def _dims(name: str) -> int:
    match = re.fullmatch(r"decoder_(\d)d\.npz", name)
    assert match, f"{name}: expected decoder_<dims>d.npz"
    return int(match[1])


def _command(name: str, out: str) -> list[str]:
    """The ``assistive-drake`` arguments that write ``name`` into the folder ``out``."""
    return ["calibrate", "--dims", str(_dims(name)), "--out", f"{out}/"]


def test_the_2d_and_3d_decoders_ship():
    assert {"decoder_2d.npz", "decoder_3d.npz"} <= set(SHIPPED), SHIPPED


def test_readme_gives_the_command_of_every_shipped_file():
    text = (DECODERS / "README.md").read_text()
    for name in SHIPPED:
        command = "assistive-drake " + " ".join(_command(name, "diagrams/decoders"))
        assert command in text, f"README.md lacks `{command}`"


def test_wheel_carries_the_decoders_folder():
    """The wheel's force-include carries all of diagrams/, so decoders/ goes with it."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = config["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    assert include.get("diagrams") == "assistive_drake/diagrams"


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_decoder_loads_with_a_trigger_and_its_dims(name):
    dims = _dims(name)
    saved = load_decoder(DECODERS / name)
    assert saved.decoder.dims == dims
    assert saved.decoder.n_units == 96 and saved.decoder.bin_s == 0.02
    assert saved.trigger is not None and saved.trigger.n_units == saved.decoder.n_units
    assert saved.participant() == SimulatedParticipantParams()
    assert saved.metadata["seed"] == 0 and saved.metadata["calibration"]["dims"] == dims
    assert len(saved.metadata["held_out"]["correlation"]) == dims
    assert np.all(np.abs(np.linalg.eigvals(saved.decoder.A)) < 1)


def _assert_arrays_match(key: str, shipped: np.ndarray, fresh: np.ndarray):
    assert shipped.shape == fresh.shape and shipped.dtype == fresh.dtype, key
    if shipped.dtype.kind != "f":
        assert np.array_equal(shipped, fresh), key
        return
    scale = float(np.max(np.abs(shipped))) if shipped.size else 0.0
    error = float(np.max(np.abs(shipped - fresh))) if shipped.size else 0.0
    assert error <= _RTOL * scale, (
        f"{key}: regenerated differs by {error:.3g} (largest entry {scale:.3g})")


def _assert_json_matches(where: str, shipped, fresh):
    if isinstance(shipped, float) or isinstance(fresh, float):
        assert isinstance(fresh, (int, float)) and isinstance(shipped, (int, float)), where
        assert math.isclose(shipped, fresh, rel_tol=_RTOL, abs_tol=_RTOL), (
            f"metadata{where}: {shipped!r} shipped, {fresh!r} regenerated")
    elif isinstance(shipped, dict):
        assert isinstance(fresh, dict) and shipped.keys() == fresh.keys(), f"metadata{where}"
        for k in shipped:
            _assert_json_matches(f"{where}.{k}", shipped[k], fresh[k])
    elif isinstance(shipped, list):
        assert isinstance(fresh, list) and len(shipped) == len(fresh), f"metadata{where}"
        for i, (a, b) in enumerate(zip(shipped, fresh)):
            _assert_json_matches(f"{where}[{i}]", a, b)
    else:
        assert shipped == fresh, f"metadata{where}: {shipped!r} shipped, {fresh!r} regenerated"


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_documented_command_regenerates_the_shipped_decoder(name, tmp_path, capsys):
    assert main(_command(name, str(tmp_path))) == 0
    assert f"wrote {tmp_path / name}" in capsys.readouterr().out
    assert load_decoder(tmp_path / name).decoder.dims == _dims(name)
    with np.load(DECODERS / name) as a, np.load(tmp_path / name) as b:
        shipped = {k: a[k] for k in a.files}
        fresh = {k: b[k] for k in b.files}
    assert sorted(shipped) == sorted(fresh)
    for key in sorted(shipped):
        if key == "metadata":
            _assert_json_matches("", json.loads(str(shipped[key])), json.loads(str(fresh[key])))
        else:
            _assert_arrays_match(key, shipped[key], fresh[key])
