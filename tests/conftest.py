import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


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
