"""The fit machinery on toy models with known truth: intervals, starts, profiles, failures."""

from __future__ import annotations

import lmfit
import numpy as np
import pytest
from scipy import stats

from sedtrack.fits.engine import ONE_SIGMA, FitSettings, fit, multistart, profile, wrap
from tests.fitting.toys import (
    TRUTH,
    covariance_coverage,
    line_params,
    line_residual,
    profile_coverage,
    wave_data,
    wave_params,
    wave_residual,
)


def line_data(seed=3, n=30):
    t = np.linspace(0, 3, n)
    return t, 1.0 - 0.5 * t + np.random.default_rng(seed).normal(0, 0.2, n)


def ols(t, y, level):
    """Ordinary least squares in closed form: estimates, standard errors, t-quantile."""
    X = np.column_stack([np.ones_like(t), t])
    beta, rss, *_ = np.linalg.lstsq(X, y, rcond=None)
    dof = t.size - 2
    cov = rss[0] / dof * np.linalg.inv(X.T @ X)
    return beta, np.sqrt(np.diag(cov)), cov, stats.t.ppf(0.5 + level / 2, dof)


def test_linear_model_intervals_match_closed_form():
    t, y = line_data()
    res = fit(line_residual, line_params(), (t, y))
    beta, se, cov, q = ols(t, y, ONE_SIGMA)
    assert res.converged and not res.warnings
    # Levenberg-Marquardt solves a linear least-squares problem to round-off; lmfit's
    # stderr comes from a finite-difference Jacobian, exact for a linear model up to
    # its ~1e-8 relative step: 1e-6 leaves margin
    for name, b, s in zip("ab", beta, se, strict=True):
        e = res[name]
        assert e.value == pytest.approx(b, rel=1e-6, abs=1e-9)
        assert e.stderr == pytest.approx(s, rel=1e-6)
        assert (e.lower, e.upper) == pytest.approx((b - q * s, b + q * s), rel=1e-6)
    table = res.table()
    assert list(table["name"]) == ["a", "b"] and list(table.columns[:3]) == [
        "name",
        "value",
        "stderr",
    ]
    assert res.correlations.loc["a", "b"] == pytest.approx(
        cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]), rel=1e-6
    )


def test_profile_of_a_linear_model_equals_its_covariance_interval():
    t, y = line_data()
    best = fit(line_residual, line_params(), (t, y), FitSettings(level=0.95))
    beta, se, _, q = ols(t, y, 0.95)
    prof = profile(line_residual, best, "b", beta[1] + se[1] * np.linspace(-4, 4, 17), (t, y))
    assert not prof.warnings
    assert prof.threshold == pytest.approx(q**2, rel=1e-12)
    # exact for a linear model: Δχ²/s² = ((b − b̂)/se)²; brentq locates it to ~1e-12, the
    # refits are exact linear solves: 1e-6 relative to the half-width is ample
    assert prof.lower == pytest.approx(beta[1] - q * se[1], abs=1e-6 * se[1])
    assert prof.upper == pytest.approx(beta[1] + q * se[1], abs=1e-6 * se[1])
    assert prof.estimate(best).method == "profile"


def test_a_local_fit_stays_in_the_wrong_minimum_and_multistart_escapes_it():
    t, y = wave_data(seed=1)
    stuck = fit(wave_residual, wave_params(phi=-np.pi / 2), (t, y))
    assert stuck.converged  # the optimiser is content ...
    assert abs(wrap(stuck["phi"].value, 2 * np.pi) - TRUTH["phi"]) > 1  # ... and wrong
    starts = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    best = multistart(wave_residual, wave_params(), "phi", starts, (t, y), period=2 * np.pi)
    assert best.chisqr < stuck.chisqr / 10
    phi = best["phi"]
    assert 0 <= phi.value < 2 * np.pi
    assert phi.lower - 3 * phi.stderr < TRUTH["phi"] < phi.upper + 3 * phi.stderr
    assert list(best.starts.columns) == ["start", "value", "chisqr", "converged"]
    assert best.starts["chisqr"].max() > 10 * best.starts["chisqr"].min()  # two minima seen
    assert not any("second minimum" in w for w in best.warnings)


def test_equally_good_minima_are_reported():
    # sin(2x): φ and φ + π fit exactly alike, the data cannot tell them apart
    t, y = wave_data(seed=2, harmonic=0.0, multiple=2)
    best = multistart(
        wave_residual,
        wave_params(),
        "phi",
        np.linspace(0, 2 * np.pi, 8, endpoint=False),
        (t, y, 0.0, 2),
        period=2 * np.pi,
    )
    assert any("second minimum" in w for w in best.warnings)


def test_a_fit_that_does_not_converge_says_so():
    t, y = wave_data(seed=1)
    res = fit(wave_residual, wave_params(), (t, y), FitSettings(max_nfev=5))
    assert not res.converged
    assert any("did not converge" in w for w in res.warnings)


@pytest.mark.parametrize("lo, hi, side", [(-0.4, np.inf, "lower"), (-np.inf, -0.6, "upper")])
def test_a_fit_ending_on_a_bound_is_not_converged(lo, hi, side):
    # the line's least-squares slope is -0.441 ± 0.047 (line_data, closed form); a bound
    # at -0.4 from above or -0.6 from below holds the fit there (the residual is convex in
    # b): the fit must say so, not report success
    t, y = line_data()
    p = line_params()
    p["b"].set(value=0.0 if side == "lower" else -1.0, min=lo, max=hi)
    res = fit(line_residual, p, (t, y))
    assert res.at_bound == ("b",)
    assert not res.converged
    assert any(f"b ended at its {side} bound" in w for w in res.warnings)


def test_a_bound_the_optimum_stays_clear_of_is_not_flagged():
    t, y = line_data()
    p = line_params()
    # the optimum, -0.441 ± 0.047, is 7 SE from either bound
    p["b"].set(value=-0.3, min=-0.9, max=-0.1)
    res = fit(line_residual, p, (t, y))
    assert res.converged and res.at_bound == ()
    (a, b), *_ = ols(t, y, ONE_SIGMA)
    assert res["b"].value == pytest.approx(b, abs=1e-6)  # lmfit's own tolerance ~1e-8


def test_unidentifiable_parameters_have_no_covariance_intervals():
    t = np.linspace(0, 1, 20)
    y = 2 * t

    def residual(p, t, y):
        return (p["a"] + p["b"]) * t - y  # only a + b is determined

    p = lmfit.Parameters()
    p.add("a", 0.5)
    p.add("b", 0.5)
    p.add("c", 3.0, vary=False)
    res = fit(residual, p, (t, y))
    assert any("covariance could not be estimated" in w for w in res.warnings)
    assert np.isnan(res["a"].stderr) and np.isnan(res["a"].lower)
    assert res.fixed == ["c"] and res["c"].method == "fixed"


def test_open_profile_bounds_are_warned():
    t, y = line_data()
    best = fit(line_residual, line_params(), (t, y))
    b, se = best["b"].value, best["b"].stderr
    prof = profile(line_residual, best, "b", [b - 0.5 * se, b + 0.5 * se], (t, y))
    assert np.isnan(prof.lower) and np.isnan(prof.upper)
    assert sum("open" in w for w in prof.warnings) == 2


def binomial_acceptance(n, level, alpha=0.01):
    """The counts a correct interval procedure gives with probability ≥ 1 − alpha."""
    return stats.binom.ppf(alpha / 2, n, level), stats.binom.isf(alpha / 2, n, level)


def test_covariance_intervals_cover_at_their_nominal_level():
    n = 200
    hits = covariance_coverage(n)
    lo, hi = binomial_acceptance(n, ONE_SIGMA)
    # 200 seeded repeats, the 99% binomial acceptance band of the nominal 68.27%
    assert all(lo <= h <= hi for h in hits.values()), (hits, lo, hi)


@pytest.mark.slow
def test_profile_intervals_of_a_weak_parameter_cover():
    n = 40
    counts = profile_coverage(n)
    lo, hi = binomial_acceptance(n, ONE_SIGMA)
    assert lo <= counts["profile"] <= hi, (counts, lo, hi)
    assert counts["lopsided"] > n / 2  # the profile sees what the covariance cannot


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="level"):
        FitSettings(level=1.5)
    with pytest.raises(ValueError, match="max_nfev"):
        FitSettings(max_nfev=0)
    with pytest.raises(ValueError, match="starts"):
        multistart(line_residual, line_params(), "b", [], ())


def test_wrap_moves_by_whole_periods():
    assert wrap(7.0, 2.0) == pytest.approx(1.0)
    assert wrap(-0.1, 1.0, origin=-1.0) == pytest.approx(-0.1)
    assert wrap(0.0, 1.0, origin=-1.0) == pytest.approx(-1.0)  # [origin, origin + period)


def test_a_profile_that_stops_beyond_the_threshold_gives_the_same_interval_cheaper():
    t, y = line_data()
    best = fit(line_residual, line_params(), (t, y))
    b, se = best["b"].value, best["b"].stderr
    grid = b + se * np.linspace(-6, 6, 25)
    full = profile(line_residual, best, "b", grid, (t, y))
    short = profile(line_residual, best, "b", grid, (t, y), stop_beyond=True, xtol=1e-3 * se)
    # each side stops at the first grid value past the 1σ threshold (|b − b̂| = q·se, q ≈ 1.02
    # here): 3 values each side of b̂ (0.5, 1.0 → inside; 1.5 → beyond), plus b̂ itself
    assert len(short.curve) == 7 < len(full.curve) == 25
    # the crossing located to xtol = 1e-3 se instead of round-off
    assert short.lower == pytest.approx(full.lower, abs=1e-3 * se)
    assert short.upper == pytest.approx(full.upper, abs=1e-3 * se)
    with pytest.raises(ValueError, match="xtol"):
        profile(line_residual, best, "b", grid, (t, y), xtol=0.0)


def test_multistart_sets_other_parameters_with_each_start():
    t, y = wave_data(seed=1)
    seen = []

    def recording(p, t, y):  # the parameters each evaluation starts from
        seen.append((p["phi"].value, p["tau"].value, p["a"].value))
        return wave_residual(p, t, y)

    res = multistart(
        recording,
        wave_params(),
        "phi",
        [-np.pi / 2, 1.2],
        (t, y),
        period=2 * np.pi,
        others=[{"tau": 3.0, "a": 1.5}, {"tau": 5.0}],
    )
    second = next(v for v in seen if v[0] == 1.2)
    # lmfit's first evaluation of each fit is at its start: phi, and the others' values
    assert seen[0] == pytest.approx((-np.pi / 2, 3.0, 1.5))
    assert second == pytest.approx((1.2, 5.0, 1.0))  # a keeps the params' own start
    assert res["phi"].value == pytest.approx(TRUTH["phi"], abs=0.05)
    with pytest.raises(ValueError, match="others"):
        multistart(wave_residual, wave_params(), "phi", [0.0, 1.0], (t, y), others=[{}])
