"""Near-contact accuracy of the resistance functions in the hard band 2.0001 ≤ s ≤ 2.1.

X^C (rotation about the line of centres) is summed from the exact bispherical solution
  (:func:`sedtrack.model.hydrodynamics.resistance.axial_rotation_exact`): it must agree with the
  twin-multipole X^C series where that converges fast (s ≥ 2.2) and tend to the
  closed-form contact values λ³ζ(3, λ/(1+λ))/(1+λ)³ and −8λ³ζ(3)/(1+λ)⁶ (J&O 1984).

The other families use the matched near-contact expansion of
:mod:`sedtrack.model.hydrodynamics.series` (the remainder's lubrication structure fitted to
the converged series on 22.5/K ≤ ξ ≤ 45/K).
It is checked here against exact solutions it never saw: the X^C series run through the
same expansion against the bispherical sum (any λ), and x11a ± x12a at λ = 1 against
Stimson & Jeffery and Brenner/Maude; plus a K-convergence study and its hand-over.
A tail fitted to the coefficients r_m (a power series in 1/m, with or without an
oscillating part) was tried first and not kept: r_m carry a slowly oscillating part
∝ exp(κ m^(1/3)) (κ ≈ −0.7 + 6.2i at λ = 0.1), whose fitted continuation missed the
true tail (K = 450 against K = 1800) by 2–70 % and made some functions worse.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import zeta

from sedtrack.model import approaching_spheres, stimson_jeffery
from sedtrack.model.hydrodynamics.lubrication import amplitudes
from sedtrack.model.hydrodynamics.mobility import invert_resistance
from sedtrack.model.hydrodynamics.resistance import (
    AXIAL_NAMES,
    _table,
    axial_rotation_exact,
    near_contact_forms,
    resistance_functions,
)
from sedtrack.model.hydrodynamics.series import (
    MATCH_WINDOW,
    match_weight,
    power_sum,
    remainder_coefficients,
    remainder_expansion,
    series_value,
)
from sedtrack.model.hydrodynamics.twin_multipole import twin_multipole_coefficients


def _series(lam: float, name: str, s: np.ndarray, terms: int = 450) -> np.ndarray:
    """One resistance function from its twin-multipole series alone."""
    pref, family, at_inv, parity, amps = _table(lam)[name]
    fam = getattr(twin_multipole_coefficients(lam, terms), family)
    return pref * series_value(fam.inv if at_inv else fam.lam, parity, amps, s)


@pytest.mark.parametrize("lam", (0.01, 0.1, 0.3, 1.0, 10.0, 100.0))
def test_axial_rotation_exact_matches_series_away_from_contact(lam):
    """Bispherical X^C = twin-multipole X^C for ξ ≥ 0.2, where the series converges
    like 0.91^m or faster (450 terms: below 1e-17).

    Tolerance 1e-12 relative: measured ≤ 3.4e-15 for 0.1 ≤ λ ≤ 10 and ≤ 5e-14 at
    λ = 0.01, 100 (round-off of the recurrences with extreme μ/ν).
    """
    xi = np.array([0.2, 0.5, 1.0, 2.0, 5.0])
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, xi), strict=True):
        series = _series(lam, name, 2.0 + xi)
        assert np.max(np.abs(exact / series - 1.0)) <= 1e-12, name


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_axial_rotation_exact_contact_values(lam):
    """The X^C near-contact constants, taken from the exact sum at ξ = 1e-6 and 2e-6,
    equal the closed-form contact values (Jeffrey & Onishi 1984) to 1e-9 relative.

    The two-point fit of A + Bξ (after the known h3 ξ ln ξ⁻¹) leaves the neglected
    O(ξ² ln ξ⁻¹) term: measured 1.5e-12 (λ = 1) and 2.3e-10 (λ = 0.1, 10); bound 1e-9.
    """
    forms = near_contact_forms(lam)
    inv = 1.0 / lam
    expected = {
        "X11C": lam**3 / (1 + lam) ** 3 * zeta(3, lam / (1 + lam)),
        "X22C": inv**3 / (1 + inv) ** 3 * zeta(3, inv / (1 + inv)),
        "X12C": -8 * lam**3 * zeta(3) / (1 + lam) ** 6,
    }
    for name, value in expected.items():
        got = forms[name].pref * forms[name].constant
        assert abs(got / value - 1.0) <= 1e-9, name


def test_axial_rotation_exact_sum_against_brute_force():
    """The closed-form tail of the csch³ sums: against direct summation of 2·10⁶ terms
    (enough that the rest is below 1e-300) at three gaps, λ = 0.3; tolerance 1e-13
    relative (round-off of ~10⁴-term sums).
    """
    lam, xi = 0.3, np.array([1e-5, 1e-2, 1.0])
    p = 1.0 + lam
    r = p * (1.0 + 0.5 * xi)
    c = np.sqrt((r * r - p * p) * (r * r - (1.0 - lam) ** 2)) / (2.0 * r)
    alpha, beta = np.arcsinh(c), np.arcsinh(c / lam)
    n = np.arange(2_000_000)[None, :]
    step = (alpha + beta)[:, None]
    arg = np.minimum(n * step + alpha[:, None], 700.0)
    brute = np.sinh(alpha) ** 3 * np.sum(np.sinh(arg) ** -3.0, axis=1)
    x11, _, _ = axial_rotation_exact(lam, xi)
    assert np.max(np.abs(x11 / brute - 1.0)) <= 1e-13


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_resistance_uses_exact_axial_rotation_in_the_hard_band(lam):
    """resistance_functions returns the exact X^C for 1e-6 ≤ ξ < 2 (to round-off: the
    sums are blocked differently for other sets of points, 1e-14 relative), and
    the X^C amplitude h3 of lubrication.py is that of the exact solution: the form with
    the fitted constants matches the exact sum at ξ = 1e-7 to 1e-9 (measured ≤ 2.3e-10).
    """
    xi = np.array([1e-4, 1e-3, 1e-2, 0.1])
    res = resistance_functions(lam, 2.0 + xi)
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, xi), strict=True):
        assert np.allclose(getattr(res, name), exact, rtol=1e-14, atol=0.0), name
    assert amplitudes(lam).xc11[2] == pytest.approx(-(lam**2) / (4 * (1 + lam)))
    tiny = np.array([1e-7])
    forms = near_contact_forms(lam)
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, tiny), strict=True):
        value = forms[name].value(1.0 / tiny, -np.log(tiny), -tiny * np.log(tiny), tiny)
        assert abs(value[0] / exact[0] - 1.0) <= 1e-9, name


HARD_BAND_XI = np.array([1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2])


@pytest.mark.parametrize("lam,bound", [(0.1, 3e-5), (1.0, 1e-7), (10.0, 3e-5)])
def test_matched_expansion_against_exact_axial_rotation(lam, bound):
    """X^C from its twin-multipole series through the matched expansion (K = 450) against
    the exact bispherical sum in the hard band 1e-4 ≤ ξ ≤ 3e-2: an oracle independent of
    both the series and the fit.

    Measured: plain truncated sums 1.7e-4 (λ = 0.1, 10: X12C) and 2.6e-6 (λ = 1);
    matched 1.3e-5 and 4.2e-8.  Bounds: 3e-5 and 1e-7 (×2.3 the measurement), and at
    least ten times closer than the plain sum for every function whose plain error
    exceeds 1e-6 (measured 12–115 times).
    """
    coeffs = twin_multipole_coefficients(lam)
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, HARD_BAND_XI), strict=True):
        pref, family, at_inv, parity, amps = _table(lam)[name]
        fam = getattr(coeffs, family)
        c = fam.inv if at_inv else fam.lam
        expansion = remainder_expansion(c, parity, amps)
        matched = pref * series_value(c, parity, amps, 2.0 + HARD_BAND_XI, expansion=expansion)
        plain = pref * series_value(c, parity, amps, 2.0 + HARD_BAND_XI)
        err_matched = np.max(np.abs(matched / exact - 1.0))
        err_plain = np.max(np.abs(plain / exact - 1.0))
        assert err_matched <= bound, name
        if err_plain > 1e-6:
            assert err_matched <= 0.1 * err_plain, name


def _equal_sphere_errors(terms: int, matched: bool) -> tuple[float, float]:
    """Largest relative errors of x11a + x12a (Stimson–Jeffery) and x11a − x12a (approach)."""
    s = 2.0 + HARD_BAND_XI
    mob = invert_resistance(1.0, resistance_functions(1.0, s, terms, matched=matched))
    sj = np.max(np.abs((mob["x11a"] + mob["x12a"]) * stimson_jeffery.drag_factor(s) - 1.0))
    ap = np.max(
        np.abs(
            (mob["x11a"] - mob["x12a"]) / approaching_spheres.relative_mobility(HARD_BAND_XI) - 1.0
        )
    )
    return sj, ap


def test_matched_expansion_converges_faster_in_K():
    """Convergence in K against the exact equal-sphere solutions, hard band, λ = 1.

    Measured (Stimson–Jeffery; approach): plain K = 150, 300, 450: 5.4e-5, 3.0e-6,
    1.1e-7; 1.7e-8, 1.8e-9, 4.8e-10.  Matched: 2.3e-6, 1.0e-7, 2.0e-8; 6.2e-10,
    8.2e-11, 9.5e-12.  Test: at every K the matched error is at most a quarter of the
    plain one, and at K = 450 below 5e-8 and 3e-11 (×2.5 the measurement).
    """
    for terms in (150, 300, 450):
        plain, matched = _equal_sphere_errors(terms, False), _equal_sphere_errors(terms, True)
        assert matched[0] <= 0.25 * plain[0], terms
        assert matched[1] <= 0.25 * plain[1], terms
    assert matched[0] <= 5e-8
    assert matched[1] <= 3e-11


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_matched_expansion_hand_over(lam):
    """At ξ_m = 22.5/K the expansion hands over to the truncated sum: on its window
    [ξ_m, 2ξ_m] it reproduces the sum to ≤ 1e-11 of the remainder's scale (measured
    3e-12 at λ = 0.1, 10 and 5e-14 at λ = 1: the fit residual), and d/dξ jumps by ≤ 1e-8
    of scale/ξ_m across ξ_m (central differences, h = 1e-6 ξ_m; measured ≤ 1.5e-9).
    """
    coeffs = twin_multipole_coefficients(lam)
    terms = coeffs.terms
    xi_m = MATCH_WINDOW[0] / terms
    window = np.geomspace(xi_m, 2.0 * xi_m, 57)
    h = 1e-6 * xi_m
    for name, (_, family, at_inv, parity, amps) in _table(lam).items():
        fam = getattr(coeffs, family)
        c = fam.inv if at_inv else fam.lam
        expansion = remainder_expansion(c, parity, amps)
        r = remainder_coefficients(c, parity, amps)
        scale = np.max(np.abs(power_sum(r, 2.0 / (2.0 + window))))
        diff = expansion.value(window) - power_sum(r, 2.0 / (2.0 + window))
        assert np.max(np.abs(diff)) <= 1e-11 * scale, name
        around = np.array([xi_m - h, xi_m + h])
        slope_exp = np.diff(expansion.value(around))[0] / (2 * h)
        slope_sum = np.diff(power_sum(r, 2.0 / (2.0 + around)))[0] / (2 * h)
        assert abs(slope_exp - slope_sum) <= 1e-8 * scale / xi_m, name


def test_match_weight_range_and_continuity():
    """The matched expansion is used fully where its window top 45/K is at most the small
    sphere's radius ε = 2λ/(1+λ) (λ ≤ 1), not at all from 2ε, linearly in between; the
    weight is symmetric in λ ↔ 1/λ and Lipschitz in λ (so the blended reference path,
    a convex combination of two forms continuous in λ, is continuous in λ)."""
    assert match_weight(0.1, 450) == match_weight(10.0, 450) == 1.0
    assert match_weight(0.01, 450) == match_weight(100.0, 450) == 0.0
    assert 0.0 < match_weight(0.04, 450) < 1.0
    assert match_weight(0.04, 450) == pytest.approx(match_weight(25.0, 450))
    lams = np.geomspace(0.01, 0.1, 2001)
    weights = np.array([match_weight(lam, 450) for lam in lams])
    # on the blend dw/dλ = (45/K)(1/2)/λ² = 0.05/λ² ≤ 76 (λ ≥ 0.026): bound 100
    assert np.max(np.abs(np.diff(weights)) / np.diff(lams)) <= 100.0
