"""``assistive-drake calibrate``: writes a loadable decoder file; user mistakes exit 2."""

from pathlib import Path

import numpy as np
import pytest

from assistive_drake.cli import main
from assistive_drake.commands.calibrate import decoder_path
from assistive_drake.hmi import SimulatedParticipantParams, load_decoder


@pytest.mark.parametrize("dims,extra", [(2, []), (3, ["--no-evaluate", "--runs", "0"])])
def test_calibrate_writes_a_decoder_a_scenario_can_load(tmp_path, capsys, dims, extra):
    out = tmp_path / f"d{dims}.npz"
    assert main(["calibrate", "--dims", str(dims), "--out", str(out), "--seed", "2",
                 "--blocks", "1", "--runs", "1", "--trials", "2"] + extra) == 0
    text = capsys.readouterr().out
    assert f"wrote {out}" in text
    saved = load_decoder(out)
    assert saved.decoder.dims == dims and saved.decoder.n_units == 96
    assert saved.decoder.bin_s == 0.02 and saved.trigger is not None
    assert saved.participant() == SimulatedParticipantParams()
    assert saved.metadata["seed"] == 2
    if not extra:
        assert "held out" in text and len(saved.metadata["held_out"]["correlation"]) == dims
    assert np.all(np.abs(np.linalg.eigvals(saved.decoder.A)) < 1)


@pytest.mark.parametrize("args,fragment", [
    (["--dims", "4"], "invalid choice"),
    (["--seed", "-1"], "expected an integer >= 0"),
    (["--blocks", "0"], "expected an integer >= 1"),
])
def test_bad_arguments_exit_2(args, fragment, capsys):
    with pytest.raises(SystemExit) as info:
        main(["calibrate"] + args)
    assert info.value.code == 2 and fragment in capsys.readouterr().err


def test_help(capsys):
    with pytest.raises(SystemExit) as info:
        main(["calibrate", "--help"])
    assert info.value.code == 0 and "--dims" in capsys.readouterr().out


_QUICK = ["--seed", "2", "--blocks", "1", "--runs", "0", "--no-evaluate"]


def test_out_folder_gets_decoder_dims_file_inside(tmp_path, capsys):
    """An existing folder gets DIR/decoder_<dims>d.npz, not DIR.npz beside it."""
    folder = tmp_path / "decoders"
    folder.mkdir()
    assert main(["calibrate", "--dims", "3", "--out", f"{folder}/"] + _QUICK) == 0
    expected = folder / "decoder_3d.npz"
    assert f"wrote {expected}" in capsys.readouterr().out
    assert load_decoder(expected).decoder.dims == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["decoders"]  # nothing beside it


def test_decoder_path(tmp_path):
    assert decoder_path(None, 2) == Path("out/decoder_2d.npz")
    assert decoder_path(str(tmp_path), 2) == tmp_path / "decoder_2d.npz"  # no slash needed
    assert decoder_path(f"{tmp_path}/", 3) == tmp_path / "decoder_3d.npz"
    assert decoder_path(f"{tmp_path}/mine.npz", 3) == tmp_path / "mine.npz"


@pytest.mark.parametrize("out,fragment", [
    ("missing/d.npz", "folder {tmp}/missing does not exist"),
    ("missing/", "folder {tmp}/missing does not exist"),
    ("d.txt", "expected a .npz file or an existing folder"),
    ("decoder", "expected a .npz file or an existing folder"),
])
def test_bad_out_is_refused_in_one_line_before_calibrating(tmp_path, capsys, out, fragment):
    assert main(["calibrate", "--out", f"{tmp_path}/{out}"] + _QUICK) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and captured.err.startswith("error: --out ")
    assert fragment.format(tmp=tmp_path) in captured.err
    assert "Traceback" not in captured.err
    assert captured.out == ""  # refused before the calibration ran
    assert list(tmp_path.iterdir()) == []
