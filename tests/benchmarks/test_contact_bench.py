"""Speed of one contact encounter (pytest-benchmark; ``make bench``).

The tolerance/accuracy/time study, with ratios to the default solver settings in the
same run, is written to ``reports/accuracy/contact.md`` by
``python -m tests.benchmarks.contact_report``.
"""

import pytest

from sedtrack.model.encounter.ensemble import FAST
from tests.benchmarks.contact_report import encounter, ensemble


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_bench_figure4_encounter(benchmark, closure):
    result = benchmark(encounter, closure)
    assert result.status == "separated"


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_bench_figure4_tight(benchmark, method):
    result = benchmark(encounter, "paper", method, 1e-11)
    assert result.status == "separated"


@pytest.mark.parametrize("record", [True, False])
def test_bench_ensemble_8x8_record(benchmark, record):
    """The 8×8 figure-15 ensemble with the full path and with record=False (compare)."""
    xi = benchmark.pedantic(ensemble, args=(record, FAST), rounds=1, iterations=1)
    assert xi.shape[:2] == (8, 8)
