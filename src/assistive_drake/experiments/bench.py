"""Every benchmark in one run (``assistive-drake bench``), one JSON line per figure.

:func:`run_bench` runs the benchmarks of the source checkout's ``benchmarks/`` folder, each
in its own process (one after the other: their timings are ratios measured within that
process), and then every shipped scenario for a few simulated seconds (its simulated-time /
wall-time ratio), printing each figure as a JSON line as it comes (``echo``);
:func:`write_bench` writes ``DIR/bench.json`` (all of them) and ``DIR/bench.png`` (the
ratios, one bar each).

The ratios to quote are the ``RATIOS`` below: the full diagram against its physics floor
(reach, grasp, drinking), the ISAC face tracker's frame rate over OpenCV's Haar detector's,
the full Kalman decoder's step time over the steady-state one's, the study's throughput
with 2 workers over 1, and the drinking plant's and diagram's time with mimalloc over glibc's
allocator.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from matplotlib.figure import Figure

from ..build import build_diagram
from ..resources import _REPO_DIR
from ..scenario_files import available_scenarios, load_scenario
from ..simulate import simulate

__all__ = ["BENCHMARKS", "RATIOS", "benchmarks_dir", "run_bench", "write_bench"]

#: name → (script, its arguments, the same quicker); each prints JSON lines.
BENCHMARKS = {
    "speed": ("bench_speed.py", ["--scenarios", "reach", "grasp", "drinking"],
              ["--scenarios", "reach", "grasp", "drinking", "--duration", "1",
               "--repeats", "1", "--no-profile"]),
    "perception": ("bench_perception.py", [], ["--frames", "10"]),
    "decoder": ("bench_decoder.py", ["--timing-only"],
                ["--timing-only", "--bins", "2000", "--repeats", "1"]),
    "study": ("bench_study.py", [], ["--trials", "1", "--duration", "2"]),
    "face_contact": ("bench_face_contact.py", [], ["--cases", "hand_into_face"]),
    "udp_latency": ("bench_udp_latency.py", [], ["--packets", "10"]),
    "allocator": ("bench_allocator.py", [], ["--duration", "0.5", "--repeats", "1"]),
    "scenarios": (None, [], []),
}

#: The figures the bar chart shows: figure name → label.
RATIOS = {
    "reach_diagram_vs_floor": "reach: diagram / physics floor",
    "grasp_diagram_vs_floor": "grasp: diagram / physics floor",
    "drinking_diagram_vs_floor": "drinking: diagram / physics floor",
    "tracker_over_haar_fps_ratio": "face tracker fps / Haar fps",
    "kalman_step_ratio_full_vs_steady": "full Kalman / steady-state step",
    "study_throughput_2_vs_1_workers": "study: 2 workers / 1",
    "drinking_floor_mimalloc_vs_system": "drinking plant: mimalloc / glibc time",
    "drinking_diagram_mimalloc_vs_system": "drinking diagram: mimalloc / glibc time",
}


def benchmarks_dir() -> Path:
    """The source checkout's ``benchmarks/`` folder (the wheel does not ship it)."""
    return _REPO_DIR / "benchmarks"


def run_bench(names, *, quick=False, duration=None, echo=False) -> list[dict]:
    """The figures of the named benchmarks (each a dict with ``benchmark`` and ``figure``);
    a benchmark that fails gives a ``benchmark_failed`` figure with its last line."""
    figures = []

    def emit(line: dict):
        figures.append(line)
        if echo:
            print(json.dumps(line), flush=True)

    for name in names:
        script, full, short = BENCHMARKS[name]
        if script is None:
            for line in _scenario_rates(0.5 if quick and duration is None else duration or 3.0):
                emit({"benchmark": name, **line})
            continue
        proc = subprocess.Popen([sys.executable, script] + (short if quick else full),
                                cwd=benchmarks_dir(), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        for text in proc.stdout:
            text = text.strip()
            if text.startswith("{"):
                emit({"benchmark": name, **json.loads(text)})
        errors = proc.stderr.read().strip().splitlines()
        if proc.wait() != 0:
            emit({"benchmark": name, "figure": "benchmark_failed",
                  "error": errors[-1] if errors else f"exit code {proc.returncode}"})
    return figures


def _scenario_rates(duration: float):
    """Every shipped scenario for ``duration`` simulated seconds (no replay): its
    simulated-time / wall-time ratio, build excluded."""
    for name in available_scenarios():
        scenario = load_scenario(name)
        built = build_diagram(scenario)
        start = time.perf_counter()
        result = simulate(built, min(duration, scenario.simulation.duration), progress=False,
                          record=False)
        wall = time.perf_counter() - start
        yield {"figure": f"{name}_sim_over_wall", "value": result.metrics["sim_time_s"] / wall,
               "sim_s": result.metrics["sim_time_s"], "wall_s": wall}


def write_bench(figures: list[dict], out: str | Path) -> tuple[Path, Path]:
    """``out/bench.json`` (the figures) and ``out/bench.png`` (their ratios as bars; the folder
    is created); returns both paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(figures, indent=1) + "\n")
    _plot(figures, out / "bench.png")
    return out / "bench.json", out / "bench.png"


def _plot(figures: list[dict], path: Path) -> None:
    values = {f["figure"]: f["value"] for f in figures if "value" in f}
    bars = [(label, values[key]) for key, label in RATIOS.items() if key in values]
    bars += [(f["figure"].removesuffix("_sim_over_wall") + ": sim / wall", f["value"])
             for f in figures if f["figure"].endswith("_sim_over_wall")]
    fig = Figure(figsize=(8, 0.4 * max(len(bars), 1) + 1.2), layout="constrained")
    ax = fig.add_subplot()
    ax.barh([label for label, _ in bars][::-1], [v for _, v in bars][::-1], color="tab:blue")
    ax.axvline(1.0, color="k", linewidth=0.8)
    ax.set_xscale("log")  # the tracker/Haar ratio is ~30, the others ~1-3
    ax.set_xlabel("ratio (measured within one run; log scale)")
    ax.set_title("assistive-drake bench")
    fig.savefig(path, dpi=120)
