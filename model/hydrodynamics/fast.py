"""Fast path: per-λ piecewise-polynomial interpolants of all seventeen mobility functions.

The reference path (:func:`model.hydrodynamics.mobility_functions`) sums ~450-term series
and inverts 4×4 matrices; hot loops instead build one :class:`FastMobility` per λ and
evaluate all functions fused (one matrix product per point).  Variables, in which every
function is smooth on its panels:

* near contact, 1e-12 ≤ ξ < 1: t = ln ξ (the functions are rational in ln ξ⁻¹ plus
  powers of ξ), one panel below ξ = 1e-6 (where the reference switches to the
  lubrication forms, so no panel straddles the switch): ``LUBRICATION_PANELS`` equal
  panels below it and ``NEAR_PANELS`` above it;
* far, s ≥ 3: x = 2/s ∈ (0, 2/3], where the functions are analytic (the series of
  :mod:`.twin_multipole` converge up to x = 1), ``FAR_PANELS`` panels; functions that
  vanish as s → ∞ are interpolated divided by their leading power of x (FAR_POWERS).

On each panel the functions are interpolated at Chebyshev points and stored as
polynomials in the panel's local variable z ∈ [−1, 1].  Gaps below 1e-12 fall back to
the reference path (lubrication forms, cheap).  The tests check agreement with the
reference to 1e-8 relative on random points of every panel.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev

from model.hydrodynamics.mobility import (
    MOBILITY_NAMES,
    MobilityFunctions,
    mobility_functions,
    validate_lam,
    validate_s,
)
from model.hydrodynamics.resistance import XI_LUBRICATION
from model.hydrodynamics.twin_multipole import DEFAULT_TERMS

#: Smallest gap covered by the interpolants (below it: the reference lubrication forms).
XI_MIN = 1e-12
#: Panels in ln ξ below and above XI_LUBRICATION, and in 2/s between 0 and 2/3.
LUBRICATION_PANELS = 6
NEAR_PANELS = 12
FAR_PANELS = 2
#: Leading power of x = 2/s of each function that vanishes far apart (x12a ~ 3x/4, …);
#: the far panels interpolate f/x^p so that relative accuracy holds as s → ∞.  y11b and
#: y22b (~x⁷) are left out: the reference has only absolute accuracy (~1e-17) there.
FAR_POWERS = {"x12a": 1, "y12a": 1, "y12b": 2, "y21b": 2,
              "x12c": 3, "y12c": 3, "y21c": 3}
_FAR_POWER_INT = np.array([FAR_POWERS.get(k, 0) for k in MOBILITY_NAMES])
_FAR_POWER_VECTOR = _FAR_POWER_INT.astype(float)
#: Polynomial degree on every panel.
DEGREE = 18


@dataclass(frozen=True)
class FastMobility:
    """Interpolants of the seventeen mobility functions for one λ.

    Attributes
    ----------
    lam : float
    t_edges : ndarray
        Panel edges in t = ln ξ (near contact).
    x_edges : ndarray
        Panel edges in x = 2/s (far).
    coeffs : ndarray, shape (panels, DEGREE + 1, 17)
        Monomial coefficients in the local variable z of each panel: near panels first.
    """

    lam: float
    terms: int
    t_edges: np.ndarray
    x_edges: np.ndarray
    coeffs: np.ndarray

    def values(self, s) -> np.ndarray:
        """All seventeen functions at ``s`` as an array of shape (17,) + shape(s)."""
        arr = validate_s(s)
        flat = arr.ravel()
        out = np.empty((flat.size, len(MOBILITY_NAMES)))
        xi = flat - 2.0
        n_t = self.t_edges.size - 1
        near = np.flatnonzero((xi < 1.0) & (xi >= XI_MIN))
        if near.size:
            t = np.log(xi[near])
            idx = np.clip(np.searchsorted(self.t_edges, t, side="right") - 1, 0, n_t - 1)
            out[near] = self._evaluate(idx, t, self.t_edges)
        far = np.flatnonzero(xi >= 1.0)
        if far.size:
            x = 2.0 / flat[far]
            n_x = self.x_edges.size - 1
            idx = np.clip(np.searchsorted(self.x_edges, x, side="right") - 1, 0, n_x - 1)
            table = np.cumprod(np.repeat(x[:, None], _FAR_POWER_INT.max(), axis=1), axis=1)
            table = np.concatenate([np.ones((x.size, 1)), table], axis=1)  # x⁰ … x^pmax
            out[far] = (self._evaluate(idx + n_t, x, self.x_edges, offset=n_t)
                        * table[:, _FAR_POWER_INT])
        tiny = np.flatnonzero(xi < XI_MIN)
        if tiny.size:
            ref = mobility_functions(self.lam, flat[tiny], self.terms)
            out[tiny] = np.array([getattr(ref, k) for k in MOBILITY_NAMES]).T
        return out.T.reshape((len(MOBILITY_NAMES),) + arr.shape)

    def _evaluate(self, idx, v, edges, offset: int = 0) -> np.ndarray:
        """Polynomials at v (rows: points), grouped by panel: one matrix product per panel."""
        order = np.argsort(idx, kind="stable")
        sorted_idx = idx[order]
        panels = np.unique(sorted_idx)
        starts = np.searchsorted(sorted_idx, panels, side="left")
        stops = np.searchsorted(sorted_idx, panels, side="right")
        out = np.empty((v.size, self.coeffs.shape[2]))
        degree = self.coeffs.shape[1]
        for panel, a, b in zip(panels, starts, stops, strict=True):
            rows = order[a:b]
            lo, hi = edges[panel - offset], edges[panel - offset + 1]
            z = (2.0 * v[rows] - lo - hi) / (hi - lo)
            out[rows] = np.vander(z, degree, increasing=True) @ self.coeffs[panel]
        return out

    def scalar(self, s: float) -> np.ndarray:
        """All seventeen functions at one float ``s`` (the hot-loop form; no validation)."""
        xi = s - 2.0
        if xi < 1.0:
            if xi < XI_MIN:
                return self.values(s)
            v = math.log(xi)
            edges = self.t_edges
            idx = min(max(bisect.bisect_right(edges, v) - 1, 0), edges.size - 2)
            panel = idx
        else:
            v = 2.0 / s
            edges = self.x_edges
            idx = min(max(bisect.bisect_right(edges, v) - 1, 0), edges.size - 2)
            panel = idx + self.t_edges.size - 1
        lo, hi = edges[idx], edges[idx + 1]
        z = (2.0 * v - lo - hi) / (hi - lo)
        out = np.power(z, _POWERS[: self.coeffs.shape[1]]) @ self.coeffs[panel]
        if xi >= 1.0:
            out *= np.power(v, _FAR_POWER_VECTOR)
        return out

    def __call__(self, s) -> MobilityFunctions:
        """The seventeen functions at ``s`` (float or array), as the reference returns them."""
        if isinstance(s, float | int) and math.isfinite(s) and s > 2.0:
            return MobilityFunctions(*self.scalar(float(s)).tolist())
        vals = self.values(s)
        if vals.ndim == 1:
            return MobilityFunctions(*vals.tolist())
        return MobilityFunctions(*vals)


_POWERS = np.arange(64, dtype=float)


def _panel_coefficients(lam: float, terms: int, edges: np.ndarray, to_s, from_s,
                        far: bool) -> np.ndarray:
    """Monomial (in z) coefficients of the interpolants on the panels between ``edges``.

    The nodes are Chebyshev points mapped to s; the fit uses the variable recomputed
    from the rounded s (near contact s = 2 + ξ rounds ξ ~ 1e-12 by 1e-4 relative).
    """
    nodes = chebyshev.chebpts1(DEGREE + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    s = to_s(lo + (hi - lo) * (nodes[None, :] + 1.0) / 2.0).ravel()
    z = ((2.0 * from_s(s).reshape(lo.shape[0], -1) - lo - hi) / (hi - lo))
    ref = mobility_functions(lam, s, terms)
    vals = np.array([getattr(ref, k) for k in MOBILITY_NAMES]).T
    if far:
        vals = vals / (2.0 / s[:, None]) ** _FAR_POWER_VECTOR[None, :]
    out = np.empty((edges.size - 1, DEGREE + 1, len(MOBILITY_NAMES)))
    for p in range(edges.size - 1):
        block = vals[p * (DEGREE + 1): (p + 1) * (DEGREE + 1)]
        out[p] = _CHEB_TO_MONOMIAL @ chebyshev.chebfit(z[p], block, DEGREE)
    return out


#: Chebyshev-to-monomial coefficient map of degree DEGREE (column k: T_k in powers of z).
_CHEB_TO_MONOMIAL = np.array([np.pad(chebyshev.cheb2poly(row), (0, DEGREE - k))
                              for k, row in enumerate(np.eye(DEGREE + 1))]).T


def build_fast_mobility(lam, terms: int = DEFAULT_TERMS) -> FastMobility:
    """Build the interpolants for one λ (≈ 17 reference evaluations per panel)."""
    lam = validate_lam(lam)
    t_edges = np.concatenate([
        np.linspace(math.log(XI_MIN), math.log(XI_LUBRICATION), LUBRICATION_PANELS + 1)[:-1],
        np.linspace(math.log(XI_LUBRICATION), 0.0, NEAR_PANELS + 1)])
    x_edges = np.linspace(0.0, 2.0 / 3.0, FAR_PANELS + 1)
    near = _panel_coefficients(lam, terms, t_edges, lambda t: 2.0 + np.exp(t),
                               lambda s: np.log(s - 2.0), far=False)
    far = _panel_coefficients(lam, terms, x_edges, lambda x: 2.0 / x, lambda s: 2.0 / s,
                              far=True)
    coeffs = np.concatenate([near, far])
    for arr in (t_edges, x_edges, coeffs):
        arr.setflags(write=False)
    return FastMobility(lam, terms, t_edges, x_edges, coeffs)


@lru_cache(maxsize=32)
def fast_mobility(lam: float, terms: int = DEFAULT_TERMS) -> FastMobility:
    """Cached :func:`build_fast_mobility` (one build per λ per process)."""
    return build_fast_mobility(lam, terms)
