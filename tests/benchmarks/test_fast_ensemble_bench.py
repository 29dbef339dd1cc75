"""Speed of the fast (batched) (5.1) ensemble path (pytest-benchmark; ``make bench``).

The fast/reference ratio per interaction and the 64 × 64 wall time, measured in one
run, are written to ``reports/accuracy/ensembles.md`` by
``python -m tests.benchmarks.ensembles_report``.
"""

import math
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter.ensemble import average_separation

FIG15 = dict(
    xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
)
THETA = np.radians([22.0, 48.0, 70.0, 86.0, 90.0])


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_bench_subsample_8x8(benchmark, method):
    """Serial, same subsample: the per-interaction ratio of the two paths."""
    ens = benchmark.pedantic(
        average_separation,
        args=(ContactParams(**FIG15), THETA, 8, 8),
        kwargs={"method": method},
        rounds=1,
        iterations=1,
    )
    assert np.all(np.isfinite(ens.mean))


def test_bench_fast_64x64(benchmark):
    """The issue's target: 64 × 64 on the fast path, a process pool on the machine's cores."""
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as ex:
        ens = benchmark.pedantic(
            average_separation,
            args=(ContactParams(**FIG15), THETA, 64, 64),
            kwargs={"executor": ex, "method": "fast"},
            rounds=1,
            iterations=1,
        )
    assert np.all(np.isfinite(ens.mean))
