"""Two equal spheres moving together along their line of centres (Stimson & Jeffery 1926).

Two spheres of radius a, centres a distance r apart, translate with the same velocity U
along their line of centres.  In bispherical coordinates the spheres are η = ±α with

    cosh α = r / (2a) = s / 2,      s = r / a  (= 2r/(a1 + a2) for a1 = a2, the paper's s),

and the force on each is F = 6πμaU·λ_SJ with (Stimson & Jeffery 1926; Happel & Brenner
1965, §6.3)

    λ_SJ = (4/3) sinh α Σ_{n≥1} n(n+1)/((2n−1)(2n+3))
                        · [1 − (4 sinh²((n+½)α) − (2n+1)² sinh²α)
                               / (2 sinh((2n+1)α) + (2n+1) sinh 2α)],

summed by :mod:`sedtrack.model.bispherical_axisymmetric`.  Equal forces on equal spheres give
equal velocities, so in the Jeffrey & Onishi (1984) normalisation of the paper's eqs.
(2.2)–(2.3)

    U / U0 = x11a + x12a = 1 / λ_SJ,      U0 = F / (6πμa).

Terms needed (:func:`terms_needed`) grow like ln(1/rtol)/(2α) ∝ ξ^{−1/2}; their counts per
gap are tabulated in reports/numerics/choices.md.
``tests/classical/test_stimson_jeffery.py`` requires that truncating there matches four
times as many terms to 1e-10.
"""

from __future__ import annotations

import math

import numpy as np

from .bispherical_axisymmetric import (
    RTOL,
    alpha_from_gap,
    bispherical_sums,
    check_finite_above,
)


def equal_sphere_series(s, column: int, rtol: float, n_terms: int | None):
    """(4/3) sinh α × series ``column`` (0 together, 2 approaching) at s = r/a > 2."""
    check_finite_above("rtol", rtol, 0.0)
    arr = np.asarray(s, dtype=float)
    flat = arr.reshape(-1)
    for v in flat:
        check_finite_above("s", v, 2.0)
    out = np.empty(flat.shape)
    for i, v in enumerate(flat):
        alpha = alpha_from_gap((float(v) - 2.0) / 2.0)
        out[i] = 4.0 / 3.0 * math.sinh(alpha) * bispherical_sums(alpha, rtol, n_terms)[column]
    return float(out[0]) if np.ndim(s) == 0 else out.reshape(arr.shape)


def drag_factor(s, rtol: float = RTOL, n_terms: int | None = None):
    """Stimson–Jeffery drag factor λ_SJ(s) = F / (6πμaU) on each of two equal spheres.

    Parameters
    ----------
    s : float or array_like
        Centre-to-centre distance over the radius, r/a > 2 (the paper's s for a1 = a2).
    rtol : float
        Relative tolerance of the series sum.
    n_terms : int, optional
        Sum exactly this many terms instead (convergence studies).

    Returns
    -------
    float or ndarray
        λ_SJ, which tends to 0.6451… at contact and to 1 as s → ∞.

    Raises
    ------
    ValueError
        If any s is not finite or s ≤ 2 (the message names ``s``).
    """
    return equal_sphere_series(s, 0, rtol, n_terms)


def mobility_sum(s, rtol: float = RTOL):
    """x11a + x12a = U/U0 = 1/λ_SJ for equal spheres under equal forces along the line.

    Jeffrey & Onishi (1984) normalisation, as in the paper's eqs. (2.2)–(2.3);
    about 1.5500 at contact, 1 + 3/(2s) − 1/s³ + O(s⁻⁴) far away.
    """
    return 1.0 / drag_factor(s, rtol)


def terms_needed(s: float, rtol: float = RTOL) -> int:
    """Number of series terms the adaptive sum uses at ``s`` for tolerance ``rtol``."""
    v = check_finite_above("s", s, 2.0)
    check_finite_above("rtol", rtol, 0.0)
    return bispherical_sums(alpha_from_gap((v - 2.0) / 2.0), rtol)[-1]


def far_field_mobility_sum(s):
    """Far-field form of x11a + x12a: 1 + 3/(2s) − 1/s³ (error O(s⁻⁴)).

    The terms of the two-sphere reflection expansion (Batchelor 1976; Jeffrey & Onishi
    1984); the tests check each against the exact series rather than trusting them.
    """
    arr = np.asarray(s, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 2.0):
        raise ValueError(f"s must be finite and > 2, got {s!r}")
    out = 1.0 + 1.5 / arr - 1.0 / arr**3
    return float(out) if np.ndim(s) == 0 else out
