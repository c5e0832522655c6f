"""``assistive-drake bench``: every scenario's simulated/wall ratio and the benchmarks' JSON
lines into bench.json and a bar chart; a failing benchmark is a figure and exit 1; bad
arguments exit 2 with one line."""

import json

import pytest

from assistive_drake.cli import main
from assistive_drake.experiments import bench
from assistive_drake.scenario_files import available_scenarios


@pytest.mark.slow
def test_quick_scenarios_and_decoder(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--quick", "--only", "scenarios", "decoder", "--duration", "0.2",
                 "--out", str(out)]) == 0
    figures = json.loads((out / "bench.json").read_text())
    rates = {f["figure"] for f in figures if f["figure"].endswith("_sim_over_wall")}
    assert rates == {f"{name}_sim_over_wall" for name in available_scenarios()}
    assert all(f["value"] > 0 for f in figures if "value" in f)
    assert any(f["figure"] == "kalman_step_ratio_full_vs_steady" for f in figures)
    assert (out / "bench.png").stat().st_size > 10_000
    printed = [json.loads(line) for line in capsys.readouterr().out.splitlines()
               if line.startswith("{")]
    assert printed == figures  # one JSON line per figure, as it came


def test_a_failing_benchmark_is_a_figure_and_exit_1(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(bench.BENCHMARKS, "decoder", ("bench_decoder.py", ["--no-such"],
                                                      ["--no-such"]))
    assert main(["bench", "--only", "decoder", "--out", str(tmp_path)]) == 1
    (failed,) = json.loads((tmp_path / "bench.json").read_text())
    assert failed["figure"] == "benchmark_failed" and "--no-such" in failed["error"]


def test_bad_duration_exits_2(tmp_path, capsys):
    assert main(["bench", "--duration", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--duration must be > 0" in err[0]
