"""A small coverage run that can fail (issue 15): eq. (3.2)'s answer on synthetic
inverted pairs with the tracker's error model (tests/benchmarks/coverage_study.py,
whose 200-case runs are reports/fitting/coverage.md, ``make coverage``).

40 cases take a few seconds.  At n = 40 a true 68.3 % coverage falls in [0.5, 0.85]
with probability 0.98 (binomial), and a true 95 % in [0.85, 1] with probability 0.96.
The camera scale's systematic part dominates these intervals (7.5e-4 in ξ0 against
6e-5 from the noise and 1.1e-4 from t0, medians): without it they held the truth in 7
of the 40 cases (measured), and this test fails.
"""

import numpy as np
import pytest

from tests.benchmarks.coverage_study import estimator_32


def test_the_exact_estimate_of_xi0_holds_the_truth_at_its_stated_rate():
    rows = [r for seed in range(40) for r in estimator_32(seed) if "exact" in r.param]
    assert len(rows) == 40
    held68 = sum(r.lo68 <= r.truth <= r.hi68 for r in rows) / len(rows)
    held95 = sum(r.lo95 <= r.truth <= r.hi95 for r in rows) / len(rows)
    assert 0.5 <= held68 <= 0.85, held68
    assert held95 >= 0.85, held95


# ----------------------------------------------------------------------------- fit (c)


def _linear_point(args):
    """A smooth stand-in for one (5.1) grid point of fit (c)'s emulator (cheap): means
    and SDs linear in ξL and μf, finite everywhere."""
    xi_L, mu_f, theta = args
    t = np.asarray(theta, dtype=float)
    means = 0.008 + xi_L * (0.2 + 0.5 * np.sin(t) ** 4) + 0.01 * mu_f * np.cos(t)
    return list(means), list(0.28 * xi_L + 0 * t)


def _failing_point(args):
    """:func:`_linear_point`, failing beyond μf = 0.95 as the contact model's fast path
    does beyond some μf (NaN: the emulator's record of a failed point)."""
    xi_L, mu_f, theta = args
    if mu_f > 0.95:
        return [np.nan] * len(theta), [np.nan] * len(theta)
    return _linear_point(args)


def test_fit_c_study_emulator_fails_where_the_model_fails(monkeypatch):
    # fit (c) meets the model's failures as a penalty; an emulator that filled them in
    # (it once did, flat along μf) gave the study's fits a plateau the real fit never
    # sees, on which they stopped (3 of 40 did not converge) or piled up at its edge
    import tests.benchmarks.coverage_study as cs

    monkeypatch.setattr(cs, "_emulator_point", _failing_point)
    emulator = cs.Emulator(np.radians([45.0, 65.0, 85.0]))
    theta = np.radians([45.0, 85.0])
    for xi_L in (0.02, 0.04, 0.07):
        for mu_f in (0.75, 0.85):  # cells whose corners all worked
            assert np.isfinite(emulator.means({"xi_L": xi_L, "mu_f": mu_f}, theta)).all()
        for mu_f in (0.95, 1.0, 1.2):  # a cell with a failed corner, or failed points
            with pytest.raises(RuntimeError):
                emulator.means({"xi_L": xi_L, "mu_f": mu_f}, theta)
    with pytest.raises(RuntimeError):  # outside the grid
        emulator.means({"xi_L": 0.04, "mu_f": 1.5}, theta)


def test_fit_c_intervals_hold_the_truth_at_their_stated_rate_on_a_smooth_model(monkeypatch):
    # fit (c) as the coverage study runs it (three 10° bins of two runs, ξL and μf free,
    # the model's spread, the camera scale's systematic part) on the smooth stand-in:
    # runs drawn Gaussian about its means, so the intervals' stated rate is exact for a
    # correct fit.  μf moves the means by only 0.01 per unit: its intervals meet the
    # bound μf = 0 and the emulator's end at μf = 1.2 (a wall inside the fit's bounds,
    # as where the contact model fails), and must still hold the truth at their rate.
    import tests.benchmarks.coverage_study as cs

    monkeypatch.setattr(cs, "_emulator_point", _linear_point)
    emulator = cs.Emulator(np.radians([45.0, 65.0, 85.0]))
    truth = {**cs.TRUTH_C}
    runs = np.radians(cs.RUNS_C)
    mean, sd = (np.array(v) for v in _linear_point((truth["xi_L"], truth["mu_f"], runs)))
    held = {"xi_L": [0, 0], "mu_f": [0, 0]}
    n = 40
    for seed in range(n):
        rng = np.random.default_rng(seed)
        eps = rng.normal(0.0, cs.SCALE_SIGMA)
        xi = (2 + rng.normal(mean, sd)) * (1 + eps) - 2 + rng.normal(0.0, cs.SIGMA_RUN_C, 6)
        res = cs.fit_c_runs(xi, emulator)
        assert res.converged, (seed, res.warnings)
        for k, counts in held.items():
            row = cs._from_fit(k, truth[k], res[k])
            counts[0] += row.lo68 <= row.truth <= row.hi68
            counts[1] += row.lo95 <= row.truth <= row.hi95
    for k, (k68, k95) in held.items():
        assert 0.5 <= k68 / n <= 0.85, (k, k68)
        assert k95 / n >= 0.85, (k, k95)
