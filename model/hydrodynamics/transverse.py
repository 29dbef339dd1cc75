"""Per-λ table of the exact transverse resistance functions for the hard band.

The ten Y functions (translation normal to the line of centres, rotation about the normal
of the plane of motion) are solved exactly in bispherical coordinates
(:mod:`sedtrack.model.bispherical_transverse`; one solve per gap, its cost in
reports/accuracy/hydrodynamics.md).  Reference-path callers want many gaps per λ, so the
exact solution is taken at ``NODES`` Chebyshev points in ln ξ on [ξ_lo, ``XI_TOP``] and
interpolated (the tests compare the table with direct solves off its nodes); above
``XI_TOP`` the twin-multipole series are converged to round-off, below ξ_lo
:func:`sedtrack.model.hydrodynamics.resistance.near_contact_forms` fits the lubrication form to
this table.

ξ_lo is ``FLOOR_SCALE`` times the smaller radius in units of (a1 + a2)/2 (the form needs
a gap thin against both spheres), raised where the exact solution would need more than
``MAX_TERMS`` Legendre orders (the cost grows like 1/√ξ): for 0.1 ≤ λ ≤ 10 it is
``FLOOR_SCALE`` · ε, for λ = 0.01 and 100 the cap sets it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev

from ..bispherical_transverse import TRANSVERSE_NAMES, TransverseGeometry, transverse_exact

#: Above this gap the series are used: there they agree with the exact solution to
#: round-off (reports/numerics/choices.md, "Hand-over to the series").
XI_TOP = 0.1
#: ξ_lo = FLOOR_SCALE · ε: low enough that the near-contact form fitted on [ξ_lo, 4ξ_lo]
#: matches the exact solution closer to contact, high enough that the table's solves stay
#: cheap (reports/numerics/choices.md, "Floor of the transverse table").
FLOOR_SCALE = 5e-3
#: Cost cap on the exact solutions of the table: Legendre orders on both spheres together
#: (the time of a solve is about proportional to them: reports/accuracy/hydrodynamics.md).
MAX_TERMS = 16_000
#: Chebyshev nodes in ln ξ: a few more than the count at which the interpolation error
#: reaches the round-off floor of the exact solves (reports/numerics/choices.md,
#: "Transverse table").
NODES = 24


def smaller_radius(lam: float) -> float:
    """ε = 2 min(λ, 1/λ)/(1 + min(λ, 1/λ)): the smaller radius in units of (a1 + a2)/2."""
    small = min(lam, 1.0 / lam)
    return 2.0 * small / (1.0 + small)


def exact_floor(lam: float) -> float:
    """ξ_lo: the smallest gap the table solves exactly (see the module docstring)."""
    xi = FLOOR_SCALE * smaller_radius(lam)
    if sum(TransverseGeometry.of(lam, xi).terms()) <= MAX_TERMS:
        return xi
    lo, hi = math.log(xi), math.log(XI_TOP)  # terms() falls as ξ grows: bisect in ln ξ
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (
            (lo, mid)
            if sum(TransverseGeometry.of(lam, math.exp(mid)).terms()) <= MAX_TERMS
            else (mid, hi)
        )
    return math.exp(hi)


@dataclass(frozen=True)
class TransverseTable:
    """Chebyshev interpolants in t = ln ξ of the ten exact Y functions on [ξ_lo, XI_TOP]."""

    lam: float
    xi_lo: float
    coeffs: np.ndarray  # (NODES, 10) Chebyshev coefficients, columns in TRANSVERSE_NAMES

    def values(self, xi) -> dict[str, np.ndarray]:
        """The ten functions at gaps ``xi`` (array, ξ_lo ≤ ξ ≤ XI_TOP; else ValueError)."""
        xi = np.asarray(xi, dtype=float)
        if np.any(xi < self.xi_lo * (1 - 1e-12)) or np.any(xi > XI_TOP * (1 + 1e-12)):
            raise ValueError(
                f"xi must lie in the table's range [{self.xi_lo:.3g}, {XI_TOP:g}]"
                f" (λ = {self.lam:g}), got {xi.min():.3g} … {xi.max():.3g}"
            )
        t = np.log(xi)
        lo, hi = math.log(self.xi_lo), math.log(XI_TOP)
        z = (2.0 * t - lo - hi) / (hi - lo)
        vals = chebyshev.chebval(z, self.coeffs)
        return {name: vals[i] for i, name in enumerate(TRANSVERSE_NAMES)}


@lru_cache(maxsize=32)
def transverse_table(lam: float) -> TransverseTable:
    """Build (once per λ and process) the table of exact transverse functions."""
    xi_lo = exact_floor(float(lam))
    lo, hi = math.log(xi_lo), math.log(XI_TOP)
    z = chebyshev.chebpts1(NODES)
    exact = transverse_exact(float(lam), np.exp(lo + (hi - lo) * (z + 1.0) / 2.0))
    data = np.stack([exact[name] for name in TRANSVERSE_NAMES], axis=1)
    coeffs = chebyshev.chebfit(z, data, NODES - 1)
    coeffs.setflags(write=False)
    return TransverseTable(float(lam), xi_lo, coeffs)
