"""Speed of the two-sphere hydrodynamics (pytest-benchmark; skipped in ``make test``).

Fast path targets of issue 2: all 17 functions at one s ≤ 10 µs, 10⁴ values of s ≤ 5 ms,
interpolants for one λ ≤ 1 s.  Read them as ratios to the baseline measured in the same
run (numpy evaluation of a fixed degree-18 polynomial at 10⁴ points); the report module
``tests.benchmarks.hydrodynamics_report`` writes the same ratios into
``reports/accuracy/hydrodynamics.md``.
"""

from __future__ import annotations

import numpy as np
import pytest

from sedtrack.model.hydrodynamics import mobility_functions
from sedtrack.model.hydrodynamics.fast import build_fast_mobility, fast_mobility
from sedtrack.model.hydrodynamics.resistance import clear_caches
from sedtrack.model.hydrodynamics.twin_multipole import twin_multipole_coefficients

S_MANY = np.linspace(2.0001, 6.0, 10_000)
#: The same points in random order: the evaluation sorts them by panel first.
S_SHUFFLED = np.random.default_rng(0).permutation(S_MANY)
POLY = np.linspace(-1.0, 1.0, 19)


@pytest.mark.benchmark(group="hydrodynamics")
def test_baseline_polyval(benchmark):
    benchmark(np.polyval, POLY, S_MANY)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_scalar_hot_loop(benchmark):
    fm = fast_mobility(1.0)
    benchmark(fm.scalar, 2.05)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_scalar_far(benchmark):
    fm = fast_mobility(1.0)
    benchmark(fm.scalar, 5.0)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_scalar_dataclass(benchmark):
    fm = fast_mobility(1.0)
    benchmark(fm, 2.05)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_many(benchmark):
    fm = fast_mobility(1.0)
    benchmark(fm.values, S_MANY)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_many_shuffled(benchmark):
    fm = fast_mobility(1.0)
    benchmark(fm.values, S_SHUFFLED)


@pytest.mark.benchmark(group="hydrodynamics")
def test_fast_build_one_lambda(benchmark):
    def build():
        clear_caches()
        return build_fast_mobility(0.7)

    benchmark.pedantic(build, rounds=2, iterations=1)


@pytest.mark.benchmark(group="hydrodynamics")
def test_reference_many(benchmark):
    twin_multipole_coefficients(1.0)
    benchmark(mobility_functions, 1.0, S_MANY)
