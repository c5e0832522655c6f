"""``assistive-drake calibrate``: writes a loadable decoder file; user mistakes exit 2."""

import numpy as np
import pytest

from assistive_drake.cli import main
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
