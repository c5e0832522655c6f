"""The allocator: the command preloads mimalloc once, results do not depend on it, a bad
choice is a one-line error."""

import json
import os
import platform
import subprocess
import sys

import pytest

from assistive_drake import allocator

CLI = [sys.executable, "-m", "assistive_drake.cli"]
ON_WHEEL_PLATFORM = sys.platform.startswith("linux") and platform.machine() in ("x86_64",
                                                                                "aarch64")
TIMING = {"wall_time_s", "realtime_factor", "build_time_s", "allocator"}


def _env(**values):
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", allocator.ENV, "ASSISTIVE_DRAKE_REEXECUTED")}
    return dict(env, **values)


@pytest.mark.skipif(not ON_WHEEL_PLATFORM, reason="cmeel-mimalloc has wheels for Linux only")
def test_the_dependency_provides_the_library():
    library = allocator.mimalloc_library()
    assert library is not None and library.name == "libmimalloc.so" and library.is_file()


@pytest.mark.skipif(not ON_WHEEL_PLATFORM, reason="cmeel-mimalloc has wheels for Linux only")
@pytest.mark.parametrize("choice, expected", [("auto", "mimalloc"), ("system", "system"),
                                              ("", "mimalloc")])
def test_the_command_runs_with_the_chosen_allocator(choice, expected):
    proc = subprocess.run(CLI + ["allocator"], capture_output=True, text=True,
                          env=_env(**{allocator.ENV: choice}))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] == expected


def test_a_bad_choice_is_a_one_line_error():
    proc = subprocess.run(CLI + ["list"], capture_output=True, text=True,
                          env=_env(**{allocator.ENV: "jemalloc"}))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: ASSISTIVE_DRAKE_ALLOCATOR: expected one of auto, system, got 'jemalloc'"]


def test_reexec_happens_once_and_only_when_asked(monkeypatch, tmp_path):
    calls = []
    monkeypatch.setattr(allocator.os, "execve", lambda *a: calls.append(a))
    library = tmp_path / "libmimalloc.so"
    library.write_bytes(b"")
    monkeypatch.setattr(allocator, "mimalloc_library", lambda: library)
    monkeypatch.setattr(allocator, "active_allocator", lambda: "system")
    for name in (allocator.ENV, "ASSISTIVE_DRAKE_REEXECUTED", "LD_PRELOAD"):
        monkeypatch.delenv(name, raising=False)
    allocator.reexec_with_fast_allocator()
    (executable, argv, env), = calls
    assert executable == sys.executable and argv[0] == sys.executable
    assert env["LD_PRELOAD"] == str(library) and env["ASSISTIVE_DRAKE_REEXECUTED"] == "1"
    # Once: the re-executed process does not do it again, even if the library did not load.
    monkeypatch.setenv("ASSISTIVE_DRAKE_REEXECUTED", "1")
    allocator.reexec_with_fast_allocator()
    monkeypatch.delenv("ASSISTIVE_DRAKE_REEXECUTED")
    monkeypatch.setenv(allocator.ENV, "system")
    allocator.reexec_with_fast_allocator()
    monkeypatch.setenv(allocator.ENV, "auto")
    monkeypatch.setattr(allocator, "mimalloc_library", lambda: None)
    allocator.reexec_with_fast_allocator()
    assert len(calls) == 1
    # What LD_PRELOAD held is kept, after the library, without repeating it.
    monkeypatch.setenv("LD_PRELOAD", f"libother.so {library}")
    monkeypatch.setattr(allocator, "mimalloc_library", lambda: library)
    assert allocator.preload_line() == f"LD_PRELOAD={library} libother.so"


@pytest.mark.slow
@pytest.mark.skipif(not ON_WHEEL_PLATFORM, reason="cmeel-mimalloc has wheels for Linux only")
def test_a_run_gives_the_same_numbers_with_either_allocator(tmp_path):
    metrics = {}
    for choice in ("auto", "system"):
        out = tmp_path / choice
        proc = subprocess.run(CLI + ["run", "grasp", "--duration", "1.5", "--no-html",
                                     "--no-progress", "--out", str(out)],
                              capture_output=True, text=True, env=_env(**{allocator.ENV: choice}))
        assert proc.returncode == 0, proc.stderr
        metrics[choice] = json.loads((out / "metrics.json").read_text())
    assert metrics["auto"]["allocator"] == "mimalloc"
    assert metrics["system"]["allocator"] == "system"
    same = {k: v for k, v in metrics["auto"].items() if k not in TIMING}
    assert len(same) > 5
    assert same == {k: v for k, v in metrics["system"].items() if k not in TIMING}


@pytest.mark.skipif(not ON_WHEEL_PLATFORM or "PYTEST_XDIST_WORKER" not in os.environ
                    or os.environ.get(allocator.ENV) == "system",
                    reason="the suite's workers preload mimalloc (conftest.py)")
def test_the_suite_s_workers_run_with_mimalloc_and_do_not_pass_it_on():
    assert allocator.active_allocator() == "mimalloc"
    assert str(allocator.mimalloc_library()) not in os.environ.get("LD_PRELOAD", "")
