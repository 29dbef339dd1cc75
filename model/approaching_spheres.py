"""Two equal spheres approaching each other along their line of centres (Brenner 1961).

Two spheres of radius a at centre distance r = s·a move towards each other with equal and
opposite velocities ±U (equal and opposite forces).  With cosh α = s/2 the force on each
is F = 6πμaU·λ_A (Brenner 1961; Maude 1961)

    λ_A = (4/3) sinh α Σ_{n≥1} n(n+1)/((2n−1)(2n+3))
              · [(4 cosh²((n+½)α) + (2n+1)² sinh²α) / (2 sinh((2n+1)α) − (2n+1) sinh 2α) − 1],

summed by :mod:`sedtrack.model.bispherical_axisymmetric`.  In the Jeffrey & Onishi normalisation
of eqs. (2.2)–(2.3), equal and opposite forces give U/U0 = x11a − x12a = 1/λ_A, which for
a1 = a2 is the relative mobility L of eq. (2.13) at any γ:

    L(ξ) = x11a − x12a = 1/λ_A,     ξ = s − 2.

This gives the exact L(ξ) for λ = 1 independently of the twin-multipole functions of
:mod:`sedtrack.model.hydrodynamics`.  The tests check it against the lubrication structure of
Jeffrey & Onishi (1984), L = 2ξ/(1 + (9/10) ξ ln(1/ξ) + O(ξ)) (their g1 = 1/4 and
g2 = 9/40 for λ = 1, so L1 = 2 as eq. 2.16 requires), and against the far field
1 − 3/(2s) + 1/s³.
"""

from __future__ import annotations

import numpy as np

from .bispherical_axisymmetric import RTOL
from .stimson_jeffery import equal_sphere_series


def drag_factor(s, rtol: float = RTOL, n_terms: int | None = None):
    """λ_A(s) = F/(6πμaU) on each of two equal spheres approaching with speeds ±U.

    Parameters
    ----------
    s : float or array_like
        Centre distance over radius, r/a > 2.
    rtol, n_terms
        As in :func:`sedtrack.model.stimson_jeffery.drag_factor`.

    Raises
    ------
    ValueError
        If any s is not finite or s ≤ 2 (the message names ``s``).
    """
    return equal_sphere_series(s, 2, rtol, n_terms)


def relative_mobility(xi, rtol: float = RTOL):
    """L(ξ) = x11a − x12a = 1/λ_A for equal spheres, ξ = s − 2 > 0 (eq. 2.13 at λ = 1).

    L → 2ξ as ξ → 0 (L1 = 2, eq. 2.16) and L → 1 − 3/(2s) + 1/s³ far away.
    """
    x = np.asarray(xi, dtype=float)
    if x.size == 0 or not np.all(np.isfinite(x)) or np.any(x <= 0):
        raise ValueError(f"xi must be finite and > 0, got {xi!r}")
    return 1.0 / drag_factor(x + 2.0 if np.ndim(xi) else float(x) + 2.0, rtol)
