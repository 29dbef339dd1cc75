"""Speed of one 3D contact encounter against the axisymmetric path (pytest-benchmark).

The ratios measured in one run, the tolerance study and the 10⁴-encounter ensemble are
written to ``reports/accuracy/contact3d.md`` by ``python -m
tests.benchmarks.contact3d_report`` (``make bench``).
"""

import math

import pytest

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact3d import simulate3d, simulate_axisymmetric
from tests.benchmarks.contact3d_report import FIG4, random_cases

D = math.radians


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_bench_figure4_axisymmetric_reference(benchmark, closure):
    params = ContactParams(**FIG4, closure=closure)
    assert benchmark(simulate, params, D(10), 0.0).status == "separated"


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_bench_figure4_3d(benchmark, closure):
    params = ContactParams(**FIG4, closure=closure)
    assert benchmark(simulate_axisymmetric, params, D(10), 0.0).status == "separated"


def test_bench_random_surface_encounters(benchmark):
    cases = random_cases("paper")

    def run():
        return [
            simulate3d(p, s, t0, orientation=r, rtol=1e-5, atol=1e-8, record=False)
            for p, s, r, t0 in cases
        ]

    assert all(r.status == "separated" for r in benchmark(run))
