import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


def pytest_configure(config):
    """pytest-xdist starts its workers after this: they start with mimalloc preloaded, as
    ``assistive-drake`` runs (:mod:`assistive_drake.allocator`; the plant's share of the
    suite is ~1/5 faster). A worker takes it out of ``LD_PRELOAD`` again, so what the tests
    start (browsers, the command, which chooses for itself) starts as it would from a
    shell. Without workers (``-n0``) nothing changes."""
    from assistive_drake.allocator import preload_value, preload_without_mimalloc
    if "PYTEST_XDIST_WORKER" in os.environ:
        kept = preload_without_mimalloc()
        if kept:
            os.environ["LD_PRELOAD"] = kept
        else:
            os.environ.pop("LD_PRELOAD", None)
        return
    value = preload_value()
    if value and getattr(config.option, "dist", "no") != "no":
        os.environ["LD_PRELOAD"] = value


@pytest.fixture(scope="session")
def scene():
    """The held drinking scene (``scene.scenario.yaml``: arm and hand held), loaded once
    (tests must not mutate it)."""
    from assistive_drake import load_scenario
    return load_scenario("scene")


@pytest.fixture(scope="session")
def drinking():
    """The drinking task's scenario, loaded once (tests must not mutate it)."""
    from assistive_drake import load_scenario
    return load_scenario("drinking")


@pytest.fixture
def live_run(tmp_path):
    """``start(*run_args)`` starts ``assistive-drake run ... --live`` in a subprocess and
    returns (process, the URL it printed); the process is killed at teardown if it still
    runs."""
    import os
    import re
    import subprocess
    import sys
    procs = []

    def start(*args):
        proc = subprocess.Popen([sys.executable, "-m", "assistive_drake.cli", "run", *args,
                                 "--live", "--no-progress", "--out", str(tmp_path / "out")],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
        procs.append(proc)
        line = ""
        while "live: open" not in line:
            line = proc.stdout.readline()
            assert line, "the run ended before it printed its URL"
        return proc, re.search(r"http://\S+", line).group(0)

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
