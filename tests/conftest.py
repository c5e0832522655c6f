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
