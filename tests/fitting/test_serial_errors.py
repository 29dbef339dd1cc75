"""AR(1) errors: the ρ and τ_int estimators, the prewhitening, and the refit's intervals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg, stats

from sedtrack.fits.engine import (
    ONE_SIGMA,
    Prewhitened,
    ar1_coefficient,
    ar1_refit,
    fit,
    integrated_time,
    prewhiten,
)
from tests.fitting.rotation_scenes import ar1_noise
from tests.fitting.toys import line_params, line_residual


def ar1_series(rng, rho, n, k=1):
    """``k`` stationary AR(1) series of unit marginal variance (rows)."""
    return np.array([ar1_noise(rng.normal(0, 1, n), rho) for _ in range(k)])


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8])
def test_tau_int_of_ar1_series_within_its_sampling_error(rho):
    # 200 series of 400 points: ρ̂ has sampling sd √((1 − ρ²)/n) (Bartlett's formula for
    # AR(1)), τ̂ = (1 + ρ̂)/(1 − ρ̂) has sd 2/(1 − ρ)² times that (delta method).  The mean
    # of 200 lies within 4 standard errors of the mean of the truth (a false failure
    # 6e-5); the spread of τ̂ matches the delta method to 20% (the sd of a sample sd of
    # 200 is 5%, and the delta method's own O(1/n) error is smaller at n = 400)
    n, k = 400, 200
    series = ar1_series(np.random.default_rng(11), rho, n, k)
    rhos = np.array([ar1_coefficient(s) for s in series])
    taus = np.array([integrated_time(r) for r in rhos])
    sd_rho = np.sqrt((1 - rho**2) / n)
    sd_tau = 2 / (1 - rho) ** 2 * sd_rho
    tau = (1 + rho) / (1 - rho)
    assert rhos.mean() == pytest.approx(rho, abs=4 * sd_rho / np.sqrt(k))
    assert taus.mean() == pytest.approx(tau, abs=4 * taus.std(ddof=1) / np.sqrt(k))
    assert taus.std(ddof=1) == pytest.approx(sd_tau, rel=0.2)


def test_the_bias_correction_matters_on_one_encounters_length():
    # 60 points at ρ = 0.7: the plain least-squares lag-1 estimate reads (1 + 3ρ)/n =
    # 0.052 low (Marriott & Pope); 2000 series make its mean's standard error 0.0022, so
    # the plain estimate is more than 10 of them off and the corrected one within 4
    # (its O(n⁻²) remainder measured −0.0024 at n = 60)
    n, k, rho = 60, 2000, 0.7
    series = ar1_series(np.random.default_rng(5), rho, n, k)
    corrected = np.array([ar1_coefficient(s) for s in series])
    plain = (corrected * (n - 3) - 1) / n  # the formula inverted: the plain estimate
    d = series - series.mean(axis=1, keepdims=True)
    assert plain == pytest.approx(np.sum(d[:, :-1] * d[:, 1:], 1) / np.sum(d[:, :-1] ** 2, 1))
    se = corrected.std(ddof=1) / np.sqrt(k)
    assert abs(plain.mean() - rho) > 10 * se
    assert corrected.mean() == pytest.approx(rho, abs=4 * se)


def test_prewhitening_is_the_inverse_cholesky_factor_of_the_ar1_correlation():
    # Prais–Winsten: w = L r with L'L = C⁻¹ for C_ij = ρ^|i−j| (unit marginal variance),
    # so w'w = r'C⁻¹r exactly, and whitened AR(1) noise has identity covariance
    rho, n = 0.6, 7
    c = linalg.toeplitz(rho ** np.arange(n))
    L = np.array([prewhiten(e, rho) for e in np.eye(n)]).T  # columns: images of e_j
    np.testing.assert_allclose(L.T @ L, np.linalg.inv(c), atol=1e-12)  # round-off
    np.testing.assert_allclose(L @ c @ L.T, np.eye(n), atol=1e-12)
    r = np.random.default_rng(0).normal(size=n)
    np.testing.assert_array_equal(prewhiten(r, 0.0), r)


def test_prewhitened_residual_cuts_segments_and_refuses_a_wrong_length():
    r = np.arange(10.0)
    w = Prewhitened(lambda p: r, (4, 6), (0.5, -0.3))
    np.testing.assert_allclose(
        w(None), np.concatenate([prewhiten(r[:4], 0.5), prewhiten(r[4:], -0.3)])
    )
    with pytest.raises(ValueError, match="segments"):
        Prewhitened(lambda p: r, (4, 5), (0.5, 0.1))(None)
    with pytest.raises(ValueError, match="2 segments and 1"):
        Prewhitened(line_residual, (4, 6), (0.5,))
    with pytest.raises(ValueError, match="rho = 1"):
        integrated_time(1.0)
    with pytest.raises(ValueError, match="at least 8"):
        ar1_coefficient(np.ones(5))


def two_lines(p, t, y):
    """Two segments sharing a slope: y = a + b t on each (the rotation fit's shape)."""
    return np.concatenate([line_residual(p, t, y[0]), line_residual(p, t, y[1])])


def test_ar1_refit_is_generalised_least_squares_at_the_estimated_rho():
    # independent check: the closed-form GLS estimate and covariance, β = (X'C⁻¹X)⁻¹X'C⁻¹y,
    # cov = s²(X'C⁻¹X)⁻¹ with s² = (y − Xβ)'C⁻¹(y − Xβ)/(n − p), C block-diagonal AR(1)
    # with the refit's own ρ per segment; lmfit's finite-difference Jacobian is exact
    # for a linear model to ~1e-8 relative: 1e-6
    rng = np.random.default_rng(2)
    n = 50
    t = np.linspace(0, 3, n)
    y = np.array([1.0 - 0.5 * t + 0.2 * e for e in ar1_series(rng, 0.7, n, 2)])
    white = fit(two_lines, line_params(), (t, y))
    res, whitened = ar1_refit(two_lines, white, {"one": n, "two": n}, (t, y))
    r1, r2 = res.serial.rho
    c = linalg.block_diag(*(linalg.toeplitz(r ** np.arange(n)) for r in (r1, r2)))
    X = np.tile(np.column_stack([np.ones(n), t]), (2, 1))
    ci = np.linalg.inv(c)
    info = X.T @ ci @ X
    beta = np.linalg.solve(info, X.T @ ci @ y.ravel())
    resid = y.ravel() - X @ beta
    cov = (resid @ ci @ resid) / (2 * n - 2) * np.linalg.inv(info)
    q = stats.t.ppf(0.5 + ONE_SIGMA / 2, 2 * n - 2)
    for name, b, s in zip("ab", beta, np.sqrt(np.diag(cov)), strict=True):
        e = res[name]
        assert e.value == pytest.approx(b, rel=1e-6, abs=1e-9)
        assert e.stderr == pytest.approx(s, rel=1e-6)
        assert (e.lower, e.upper) == pytest.approx((b - q * s, b + q * s), rel=1e-6)
    assert res.serial.segments == ("one", "two") and res.serial.n == (n, n)
    assert res.serial.tau_int == pytest.approx(((1 + r1) / (1 - r1), (1 + r2) / (1 - r2)))
    assert whitened.rho == (r1, r2)
    assert "one: rho = " in res.serial.describe()


def test_ar1_refit_leaves_a_white_noise_fit_unchanged_to_within_noise():
    # independent errors: ρ̂ ≈ 0 ± 1/√n (n = 200: 0.07), so τ_int ≈ 1 within 3 of its
    # standard errors (2/√n each, 0.42), and the refit moves each estimate by a small
    # fraction of its standard error (ρ̂ of 0.1 changes the weights by ~10%: < 0.5 σ)
    n = 200
    t = np.linspace(0, 3, n)
    rng = np.random.default_rng(4)
    y = np.array([1.0 - 0.5 * t + rng.normal(0, 0.2, n) for _ in range(2)])
    white = fit(two_lines, line_params(), (t, y))
    res, _ = ar1_refit(two_lines, white, {"one": n, "two": n}, (t, y))
    for tau in res.serial.tau_int:
        assert tau == pytest.approx(1.0, abs=3 * 2 / np.sqrt(n))
    for name in "ab":
        assert abs(res[name].value - white[name].value) < 0.5 * white[name].stderr
        assert res[name].stderr == pytest.approx(white[name].stderr, rel=0.2)
    assert not res.warnings


def coverage(rho, repeats=300, n=60):
    """How often the slope's interval holds the truth: (white fit, AR(1) refit)."""
    t = np.linspace(0, 3, n)
    rng = np.random.default_rng(8)
    held = np.zeros(2, int)
    for _ in range(repeats):
        y = np.array([1.0 - 0.5 * t + 0.2 * e for e in ar1_series(rng, rho, n, 2)])
        white = fit(two_lines, line_params(), (t, y))
        res, _ = ar1_refit(two_lines, white, {"one": n, "two": n}, (t, y))
        for i, r in enumerate((white, res)):
            held[i] += r["b"].lower <= -0.5 <= r["b"].upper
    return held


def test_ar1_intervals_keep_their_coverage_where_white_ones_do_not():
    # ρ = 0.7 over two segments of 60 points (one encounter's length): the white
    # intervals are too narrow by about √τ_int = 2.4 and hold the truth far less often
    # than 0.683; the AR(1) refit's must be consistent with 0.683 at 300 repeats
    # (binomial sd 0.027: ±3 sd = 0.08; ρ̂'s own error leaves a few % short, the t
    # quantile does not make that up)
    white, ar1 = coverage(0.7) / 300
    assert white < 0.5
    assert ar1 == pytest.approx(ONE_SIGMA, abs=0.08)
