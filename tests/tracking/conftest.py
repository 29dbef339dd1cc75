"""Shared fixtures of the tracking tests: frames drawn by :mod:`tests.tracking.frames`."""

import numpy as np
import pytest

from tests.tracking.frames import pair_sequence


@pytest.fixture(scope="session")
def rolling_pair():
    """40 side-view frames, touching (gap 0.4 px), noise 5, striped: (frames, truth)."""
    return pair_sequence(40, gap=0.4, noise=5.0, seed=100)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
