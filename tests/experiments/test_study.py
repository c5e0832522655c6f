"""Monte Carlo studies (assistive_drake.experiments.study, `assistive-drake study`): the file, the grid,
trials on 1 and 2 Dask workers, resuming after a kill, a trial that raises, a worker that
dies, the summary."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from assistive_drake.analysis.study_summary import (failure_reason, summarize, wilson_interval,
                                                    write_summary)
from assistive_drake.experiments.study import (TrialSpec, load_study, read_results, run_study,
                                              run_trial, trial_specs)
from assistive_drake.validation import ScenarioError

CLI = [sys.executable, "-m", "assistive_drake.cli"]
QUICK = """description: two cells of the ideal HMI, 2 s each
scenario: drinking
grid:
  assistance: [true, false]
  hmi: [ideal]
trials_per_cell: 2
duration: 1.0
"""


def write(tmp_path, text, name="quick"):
    path = tmp_path / f"{name}.study.yaml"
    path.write_text(text)
    return path


def test_grid_cells_and_the_decoders_a_cell_needs(tmp_path):
    study = load_study(write(tmp_path, QUICK.replace("hmi: [ideal]", "n_tuned: [8, 15]")))
    assert study.name == "quick" and study.cells() == [
        {"assistance": "on", "hmi": "participant", "n_tuned": 8},
        {"assistance": "on", "hmi": "participant", "n_tuned": 15},
        {"assistance": "off", "hmi": "participant", "n_tuned": 8},
        {"assistance": "off", "hmi": "participant", "n_tuned": 15}]
    specs, jobs = trial_specs(study, tmp_path / "out")
    assert len(specs) == 8 and [s.seed for s in specs[:2]] == [0, 1]
    assert specs[0].key == "assistance=on hmi=participant n_tuned=8 seed=0"
    # 15 units is the shipped decoders' participant; 8 needs its own decoder, 2-D and 3-D.
    assert sorted(j.dims for j in jobs) == [2, 3]
    assert all(j.participant.population.n_tuned == 8 for j in jobs)
    assert all(s.decoder == "" for s in specs if dict(s.cell)["n_tuned"] == 15)


def test_the_shipped_study_loads():
    study = load_study("drinking_units")
    assert len(study.cells()) == 6 and study.trials_per_cell >= 10
    assert {c["assistance"] for c in study.cells()} == {"on", "off"}


def test_named_assistances_and_scenes_are_cells(tmp_path):
    study = load_study(write(tmp_path, QUICK.replace(
        "[true, false]", "[manual, skills+blend]\n  scenario: [drinking_clutter, drinking]")))
    assert study.cells() == [
        {"assistance": "manual", "scenario": "drinking_clutter", "hmi": "ideal"},
        {"assistance": "manual", "scenario": "drinking", "hmi": "ideal"},
        {"assistance": "skills+blend", "scenario": "drinking_clutter", "hmi": "ideal"},
        {"assistance": "skills+blend", "scenario": "drinking", "hmi": "ideal"}]
    specs, _ = trial_specs(study, tmp_path / "out")
    assert [s.scenario for s in specs[:4]] == ["drinking_clutter"] * 2 + ["drinking"] * 2
    assert specs[0].key == "assistance=manual scenario=drinking_clutter hmi=ideal seed=0"


def test_the_autonomy_study_loads():
    study = load_study("autonomy")
    assert {c["assistance"] for c in study.cells()} == {
        "manual", "skills", "blend", "hindsight", "skills+blend", "skills+hindsight"}
    assert {c["scenario"] for c in study.cells()} == {"drinking_clutter", "drinking"}


@pytest.mark.parametrize("text,fragment", [
    (QUICK + "trails_per_cell: 3\n", "trails_per_cell: unknown key"),
    (QUICK.replace("[true, false]", "[skills, blend, one_click]"),
     "grid.assistance[2]: 'one_click' is not available"),
    (QUICK.replace("[true, false]", "[true]\n  scenario: [drinking, reach]"),
     "grid.scenario[1]: a study runs task scenarios"),
    (QUICK.replace("[true, false]", "[on, maybe]"), "grid.assistance"),
    (QUICK.replace("hmi: [ideal]", "hmi: [telepathy]"), "grid.hmi: expected one of"),
    (QUICK.replace("hmi: [ideal]", "n_tuned: [0]"), "grid.n_tuned[0]: expected"),
    (QUICK.replace("scenario: drinking", "scenario: reach"), "a study runs task scenarios"),
    (QUICK.replace("scenario: drinking", "scenario: nope"), "unknown scenario 'nope'"),
    (QUICK + "name: x\n", "name: set by load_study"),
])
def test_a_malformed_study_file_gives_one_line(tmp_path, text, fragment):
    with pytest.raises(ScenarioError) as info:
        load_study(write(tmp_path, text))
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_the_cli_refuses_a_malformed_study_with_exit_2(tmp_path):
    path = write(tmp_path, QUICK + "trails_per_cell: 3\n")
    proc = subprocess.run(CLI + ["study", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: trails_per_cell: unknown")


def test_a_trial_that_raises_is_a_failed_line(tmp_path):
    scenario = tmp_path / "broken.scenario.yaml"
    scenario.write_text("base: drinking\ntask: {object: teapot}\n")
    line = run_trial(TrialSpec(str(scenario), (("hmi", "ideal"),), 3, 1.0))
    assert line["status"] == "failed" and line["seed"] == 3
    assert "teapot" in line["error"] and "\n" not in line["error"]


def test_wilson_interval_and_summary(tmp_path):
    low, high = wilson_interval(0, 2)
    assert low == 0.0 and high == pytest.approx(0.6576, abs=1e-4)
    low, high = wilson_interval(4, 6)
    assert (low, high) == (pytest.approx(0.3000, abs=1e-4), pytest.approx(0.9032, abs=1e-4))
    lines = [{"cell": {"assistance": "on"}, "status": "ok",
              "metrics": {"success": s, "task_time_s": t, "assistive_fraction": 0.3,
                          "failed_grasps": 1, "dropped": False, "knocked_over": k}}
             for s, t, k in ((True, 40.0, False), (True, 50.0, False), (False, None, True))]
    lines.append({"cell": {"assistance": "on"}, "status": "failed", "error": "x"})
    row, = summarize(lines)
    assert (row["trials"], row["errors"], row["successes"]) == (4, 1, 2)
    assert row["success_rate"] == pytest.approx(2 / 3) and row["task_time_s"] == 45.0
    paths = write_summary(tmp_path, lines, "t")
    assert [p.name for p in paths] == ["summary.csv", "summary.md", "paper.md", "summary.png"]
    assert "| assistance=on | 4 (1 raised) | 2/3 |" in (tmp_path / "summary.md").read_text()
    paper = (tmp_path / "paper.md").read_text()
    assert "| trials that succeed | 2/3 | – | DLR: 4 of 6 |" in paper
    assert "| task time of the successes | 40–50 s (median 45) | – | DLR: 80–130 s |" in paper
    assert "| what ended the failed trials | 1 knocked over | – |" in paper
    assert failure_reason({"dropped": True}) == "dropped"
    assert failure_reason({"triggers": 3, "ignored_triggers": 3}) == \
        "out of time (every trigger away from the bottle)"
    assert failure_reason({"triggers": 3, "ignored_triggers": 1}) == "out of time"
    assert failure_reason({"task_complete": True, "triggers": 4}) == \
        "done, but the bottle not put back in place"


def _comparable(lines):
    return sorted((line["key"], json.dumps(line["metrics"], sort_keys=True))
                  for line in lines)


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study1")
    study = load_study(write(tmp, QUICK))
    return study, run_study(study, tmp / "out", workers=1, progress=False)


@pytest.mark.slow
def test_two_workers_give_the_same_trials_as_one(one_worker, tmp_path):
    study, lines = one_worker
    assert len(lines) == 4 and all(line["status"] == "ok" for line in lines)
    # Which allocator timed the trial (the workers inherit the command's preload).
    assert all(line["allocator"] in ("mimalloc", "system") for line in lines)
    two = run_study(study, tmp_path / "out", workers=2, progress=False)
    assert _comparable(two) == _comparable(lines)
    assert _comparable(read_results(tmp_path / "out" / "trials.jsonl")) == _comparable(lines)
    with pytest.raises(ScenarioError, match="--resume"):       # never overwritten
        run_study(study, tmp_path / "out", workers=1, progress=False)


@pytest.mark.slow
def test_a_killed_study_resumes_without_running_a_trial_twice(one_worker, tmp_path):
    study, lines = one_worker
    path = write(tmp_path, QUICK)
    out = tmp_path / "out"
    proc = subprocess.Popen(CLI + ["study", str(path), "--workers", "1", "--out", str(out),
                                   "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    results = out / "trials.jsonl"
    deadline = time.monotonic() + 300
    while len(read_results(results)) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) != 0
    before = results.read_text().splitlines()
    assert 2 <= len(before) < 4, "the kill must come mid-study"
    resumed = run_study(study, out, workers=1, resume=True, progress=False)
    after = results.read_text().splitlines()
    assert after[:len(before)] == before                       # kept, not run again
    assert len(after) == 4 and len({json.loads(t)["key"] for t in after}) == 4
    assert _comparable(resumed) == _comparable(lines)


def _dies(spec: TrialSpec) -> dict:
    """A trial that kills its worker process: seed 0 the first time only, seed 1 every time
    after 2 s of work (a marker file per attempt in $STUDY_DEATHS); otherwise a line
    without simulating."""
    deaths = Path(os.environ["STUDY_DEATHS"])
    attempts = len(list(deaths.glob(f"seed{spec.seed}-*")))
    (deaths / f"seed{spec.seed}-{attempts}").touch()
    if spec.seed == 1:
        time.sleep(2.0)
    if spec.seed == 1 or attempts == 0:
        os._exit(1)
    return {"key": spec.key, "cell": dict(spec.cell), "seed": spec.seed, "status": "ok",
            "metrics": {"success": True}}


@pytest.mark.slow
def test_a_killed_worker_s_trial_is_retried_once(tmp_path, monkeypatch):
    """A trial whose worker dies runs once more on a fresh worker; one that kills that one
    too is a failed line (KilledWorker) and the study goes on. Each key has one line, and
    a finished trial is not lost with the worker that ran it (its result is released once
    written, else it would run a third time and count as failed)."""
    monkeypatch.setenv("STUDY_DEATHS", str(tmp_path))
    study = load_study(write(tmp_path, QUICK.replace("assistance: [true, false]",
                                                     "assistance: [true]")))
    lines = run_study(study, tmp_path / "out", workers=1, progress=False, trial=_dies)
    by_seed = {line["seed"]: line for line in lines}
    assert sorted(by_seed) == [0, 1] and len(lines) == 2
    assert by_seed[0]["status"] == "ok"
    assert by_seed[1]["status"] == "failed" and "KilledWorker" in by_seed[1]["error"]
    assert sorted(p.name for p in tmp_path.glob("seed*")) == [
        "seed0-0", "seed0-1", "seed1-0", "seed1-1"]  # each ran twice, no more
    assert read_results(tmp_path / "out" / "trials.jsonl") == lines
