"""Counter-keyed randomness: a draw is a pure function of (seed, counter), so a system keeps
no generator and simulating the same diagram twice gives the same draws (DESIGN §3)."""

import numpy as np

__all__ = ["draws_at"]


def draws_at(seed: int, counter: int) -> np.random.Generator:
    """The generator of draw number ``counter`` of stream ``seed``:
    ``Generator(Philox(key=seed, counter=counter))`` — independent streams for distinct
    counters; the same numbers whenever it is asked again."""
    return np.random.Generator(np.random.Philox(key=int(seed), counter=int(counter)))
