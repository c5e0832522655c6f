import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def drinking():
    """The drinking scenario, loaded once (tests must not mutate it)."""
    from assistive_drake import load_scenario
    return load_scenario("drinking")
