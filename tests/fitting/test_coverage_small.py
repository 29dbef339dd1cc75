"""A small coverage run that can fail (issue 15): eq. (3.2)'s answer on synthetic
inverted pairs with the tracker's error model (tests/benchmarks/coverage_study.py,
whose 200-case runs are reports/fitting/coverage.md, ``make coverage``).

40 cases take a few seconds.  At n = 40 a true 68.3 % coverage falls in [0.5, 0.85]
with probability 0.98 (binomial), and a true 95 % in [0.85, 1] with probability 0.96.
The camera scale's systematic part dominates these intervals (7.5e-4 in ξ0 against
6e-5 from the noise and 1.1e-4 from t0, medians): without it they held the truth in 7
of the 40 cases (measured), and this test fails.
"""

from tests.benchmarks.coverage_study import estimator_32


def test_the_exact_estimate_of_xi0_holds_the_truth_at_its_stated_rate():
    rows = [r for seed in range(40) for r in estimator_32(seed) if "exact" in r.param]
    assert len(rows) == 40
    held68 = sum(r.lo68 <= r.truth <= r.hi68 for r in rows) / len(rows)
    held95 = sum(r.lo95 <= r.truth <= r.hi95 for r in rows) / len(rows)
    assert 0.5 <= held68 <= 0.85, held68
    assert held95 >= 0.85, held95
