"""Speed of the (5.1) ensemble (pytest-benchmark; ``make bench``).

The size/error/time study and the fast/reference ratio measured in one run are written
to ``reports/accuracy/ensembles.md`` by ``python -m tests.benchmarks.ensembles_report``.
"""

import math

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter.ensemble import FAST, REFERENCE, average_separation

FIG15 = dict(
    xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
)


@pytest.mark.parametrize("tol", [FAST, REFERENCE], ids=["fast", "reference"])
def test_bench_ensemble_4x4(benchmark, tol):
    ens = benchmark.pedantic(
        average_separation,
        args=(ContactParams(**FIG15), np.radians([48.0, 90.0]), 4, 4),
        kwargs=tol,
        rounds=2,
        iterations=1,
        warmup_rounds=1,
    )
    assert np.all(np.isfinite(ens.mean[1:]))
