"""The benchmarks run together: a failing benchmark is a ``benchmark_failed`` figure with its
last error line; the figures go to bench.json and their ratios to a bar chart."""

import json

from assistive_drake.experiments import bench


def test_a_failing_benchmark_is_a_figure(monkeypatch):
    monkeypatch.setitem(bench.BENCHMARKS, "decoder", ("bench_decoder.py", ["--no-such"],
                                                      ["--no-such"]))
    (failed,) = bench.run_bench(["decoder"])
    assert failed["benchmark"] == "decoder" and failed["figure"] == "benchmark_failed"
    assert "--no-such" in failed["error"]


def test_write_bench_writes_the_figures_and_their_bars(tmp_path):
    figures = [{"benchmark": "decoder", "figure": "kalman_step_ratio_full_vs_steady",
                "value": 2.0},
               {"benchmark": "scenarios", "figure": "reach_sim_over_wall", "value": 1.5}]
    json_path, png_path = bench.write_bench(figures, tmp_path / "new")
    assert json.loads(json_path.read_text()) == figures
    assert png_path == tmp_path / "new" / "bench.png" and png_path.stat().st_size > 10_000
