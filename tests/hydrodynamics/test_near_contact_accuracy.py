"""Near-contact accuracy of the resistance functions in the hard band 2.0001 ≤ s ≤ 2.1.

X^C (rotation about the line of centres) is summed from the exact bispherical solution
  (:func:`model.hydrodynamics.resistance.axial_rotation_exact`): it must agree with the
  twin-multipole X^C series where that converges fast (s ≥ 2.2) and tend to the
  closed-form contact values λ³ζ(3, λ/(1+λ))/(1+λ)³ and −8λ³ζ(3)/(1+λ)⁶ (J&O 1984).

A fitted ξ² ln ξ⁻¹ amplitude for the other families was tried and not kept: the
remainder coefficients mostly carry a slow oscillation (∝ cos(c√m)) that spoils the
fit, and gating it on fit quality made the result jump with λ.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import zeta

from model.hydrodynamics.lubrication import amplitudes
from model.hydrodynamics.resistance import (
    AXIAL_NAMES,
    _table,
    axial_rotation_exact,
    near_contact_forms,
    resistance_functions,
)
from model.hydrodynamics.series import series_value
from model.hydrodynamics.twin_multipole import twin_multipole_coefficients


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
    expected = {"X11C": lam**3 / (1 + lam) ** 3 * zeta(3, lam / (1 + lam)),
                "X22C": inv**3 / (1 + inv) ** 3 * zeta(3, inv / (1 + inv)),
                "X12C": -8 * lam**3 * zeta(3) / (1 + lam) ** 6}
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
    assert amplitudes(lam).xc11[2] == pytest.approx(-lam**2 / (4 * (1 + lam)))
    tiny = np.array([1e-7])
    forms = near_contact_forms(lam)
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, tiny), strict=True):
        value = forms[name].value(1.0 / tiny, -np.log(tiny), -tiny * np.log(tiny), tiny)
        assert abs(value[0] / exact[0] - 1.0) <= 1e-9, name
