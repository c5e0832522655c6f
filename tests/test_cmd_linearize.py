"""``assistive-drake linearize``: its report and pole map of ``reach``, and its one-line
errors (exit 2)."""

import pytest

from assistive_drake.cli import main


@pytest.mark.slow
def test_cli_linearize_reach(tmp_path, capsys):
    out = tmp_path / "poles.png"
    assert main(["linearize", "reach", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("reach: simulating to t = 0 s to linearise the closed loop")
    header = next(line for line in text.splitlines() if line.startswith("reach at t = 0 s: "))
    n = int(header.split(": ")[1].split(" states")[0])
    assert "discrete, dt = 0.001 s" in header
    rows = [line for line in text.splitlines() if line[:6].strip().isdigit()]
    assert len(rows) == n and rows[-1].split()[0] == str(n)
    assert sum(" 0.8500000 " in row for row in rows) >= 7  # the observer, 1 − K_O·h
    assert f"{n} poles: " in text and f"wrote {out}" in text
    assert out.stat().st_size > 10_000


def test_cli_unknown_system_lists_the_names(capsys):
    assert main(["linearize", "reach", "--system", "no_such_system"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("error: no system named 'no_such_system' in diagram 'reach'; "
                          "systems: station, station/plant, ")
    assert "station/scene_graph" in err


@pytest.mark.parametrize("args,fragment", [
    (["--out", "poles.txt"], "--out poles.txt: expected a .png, .svg, .pdf file"),
    (["--at", "-1"], "expected a finite number >= 0"),
    (["--method", "exact"], "invalid choice"),
])
def test_cli_bad_arguments_exit_2(args, fragment, capsys):
    try:
        code = main(["linearize", "reach"] + args)
    except SystemExit as e:  # argparse
        code = e.code
    assert code == 2 and fragment in capsys.readouterr().err
