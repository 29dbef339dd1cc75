"""Fast path: per-λ piecewise-polynomial interpolants of all seventeen mobility functions.

The reference path (:func:`sedtrack.model.hydrodynamics.mobility_functions`) sums ~450-term series
and inverts 4×4 matrices; hot loops instead build one :class:`FastMobility` per λ and
evaluate all functions fused: at one s, the powers of the panel's local variable times the
panel's coefficient matrix; at many, the points sorted by panel and each panel's run
evaluated in blocked matrix products.  Variables, in which every function is smooth on
its panels:

* near contact, 1e-12 ≤ ξ < 1: t = ln ξ (the functions are rational in ln ξ⁻¹ plus
  powers of ξ), one panel below ξ = 1e-6 (where the reference switches to the
  lubrication forms, so no panel straddles the switch): ``LUBRICATION_PANELS`` equal
  panels below it and ``NEAR_PANELS`` above it;
* far, s ≥ 3: x = 2/s ∈ (0, 2/3], where the functions are analytic (the series of
  :mod:`.twin_multipole` converge up to x = 1), ``FAR_PANELS`` panels; functions that
  vanish as s → ∞ are interpolated divided by their leading power of x (FAR_POWERS).

On each panel the functions are interpolated at Chebyshev points and stored as
polynomials in the panel's local variable z ∈ [−1, 1].  Gaps below 1e-12 fall back to
the reference path (lubrication forms, cheap).  tests/hydrodynamics/test_fast.py requires
a relative difference from the reference ≤ 1e-8 on random points of every panel.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev

from .mobility import (
    MOBILITY_NAMES,
    MobilityFunctions,
    mobility_functions,
    validate_lam,
    validate_s,
)
from .resistance import XI_LUBRICATION
from .table_cache import cached_table, table_key
from .twin_multipole import DEFAULT_TERMS

#: Smallest gap covered by the interpolants (below it: the reference lubrication forms).
XI_MIN = 1e-12
#: Panels in ln ξ below and above XI_LUBRICATION, and in 2/s between 0 and 2/3.
LUBRICATION_PANELS = 6
NEAR_PANELS = 12
FAR_PANELS = 2
#: Leading power of x = 2/s of each function that vanishes far apart (x12a ~ 3x/4, …);
#: the far panels interpolate f/x^p so that relative accuracy holds as s → ∞.  y11b and
#: y22b (~x⁷) are left out: the reference has only absolute accuracy there (round-off of
#: the larger functions).
FAR_POWERS = {"x12a": 1, "y12a": 1, "y12b": 2, "y21b": 2, "x12c": 3, "y12c": 3, "y21c": 3}
_FAR_POWER_INT = np.array([FAR_POWERS.get(k, 0) for k in MOBILITY_NAMES])
_FAR_POWER_VECTOR = _FAR_POWER_INT.astype(float)
#: Polynomial degree on every panel.
DEGREE = 18
#: Points per matrix product in :meth:`FastMobility.values`.  OpenBLAS threads a gemm only
#: above m·n·k = 4 · 65536 multiply-adds (its default GEMM_MULTITHREAD_THRESHOLD); a block
#: of 17 · 19 · 512 ≈ 1.7e5 stays below, so the product runs on the calling thread and the
#: time does not depend on the BLAS thread count (the hydrodynamics report times both).
BLOCK = 512
#: Rows of the functions that the far panels store divided by x^p, and their p.
_FAR_ROWS = tuple((row, int(p)) for row, p in enumerate(_FAR_POWER_INT) if p)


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

    Notes
    -----
    A point's panel is found by one search over the interior edges of all panels in the
    key v (t = ln ξ < 0 near contact, x = 2/s > 0 far), with 0 separating the two ranges;
    on it z = (2v − lo − hi)/(hi − lo) and the functions are Σ_k z^k coeffs[panel, k].
    """

    lam: float
    terms: int
    t_edges: np.ndarray
    x_edges: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self) -> None:
        """Evaluation tables derived from the fields (the fields stay as given)."""
        lo = np.concatenate([self.t_edges[:-1], self.x_edges[:-1]])
        hi = np.concatenate([self.t_edges[1:], self.x_edges[1:]])
        inner = np.concatenate([self.t_edges[1:-1], [0.0], self.x_edges[1:-1]])
        mirror = (-1.0) ** np.arange(self.coeffs.shape[1])[:, None]  # p(z) = p_mirrored(−z)
        derived = {
            "_near_panels": self.t_edges.size - 1,
            "_inner": inner,
            "_inner_list": inner.tolist(),
            "_lo": lo,
            "_hi": hi,
            "_lo_list": lo.tolist(),
            "_hi_list": hi.tolist(),
            "_blocks": tuple(np.ascontiguousarray(c) for c in self.coeffs),
            "_blocks_mirrored": tuple(np.ascontiguousarray(c * mirror) for c in self.coeffs),
            "_blocks_t": tuple(np.ascontiguousarray(c.T) for c in self.coeffs),
            "_powers": np.arange(self.coeffs.shape[1], dtype=float),
        }
        for name, value in derived.items():
            object.__setattr__(self, name, value)

    def values(self, s) -> np.ndarray:
        """All seventeen functions at ``s`` as an array of shape (17,) + shape(s)."""
        arr = validate_s(s)
        flat = arr.ravel()
        xi = flat - 2.0
        covered = xi >= XI_MIN
        if covered.all():
            out = self._interpolate(flat, xi)
        else:
            out = np.empty((len(MOBILITY_NAMES), flat.size))
            inside = np.flatnonzero(covered)
            if inside.size:
                out[:, inside] = self._interpolate(flat[inside], xi[inside])
            tiny = np.flatnonzero(~covered)
            ref = mobility_functions(self.lam, flat[tiny], self.terms)
            out[:, tiny] = [getattr(ref, k) for k in MOBILITY_NAMES]
        return out.reshape((len(MOBILITY_NAMES),) + arr.shape)

    def _interpolate(self, s: np.ndarray, xi: np.ndarray) -> np.ndarray:
        """The interpolants at 1-D ``s`` (all ξ ≥ XI_MIN), shape (17, s.size).

        Points are put in panel order (a stable sort of the panel index as int16, which
        numpy does by radix sort; skipped when already sorted), so each panel is a
        contiguous run evaluated by matrix products of at most BLOCK points against its
        coefficients.
        """
        far = xi >= 1.0
        v = np.where(far, 2.0 / s, np.log(xi))
        panel = np.searchsorted(self._inner, v, side="right")
        order = None
        if np.any(panel[1:] < panel[:-1]):
            order = np.argsort(panel.astype(np.int16), kind="stable")
            panel, v = panel[order], v[order]
        lo, hi = self._lo[panel], self._hi[panel]
        z = (2.0 * v - lo - hi) / (hi - lo)
        powers = np.empty((self._powers.size, z.size))
        powers[0] = 1.0
        powers[1] = z
        for k in range(2, self._powers.size):
            np.multiply(powers[k - 1], z, out=powers[k])
        counts = np.bincount(panel, minlength=len(self._blocks))
        stops = np.cumsum(counts)
        res = np.empty((self.coeffs.shape[2], z.size))
        for p in np.flatnonzero(counts):
            for a in range(stops[p] - counts[p], stops[p], BLOCK):
                b = min(a + BLOCK, stops[p])
                np.matmul(self._blocks_t[p], powers[:, a:b], out=res[:, a:b])
        first_far = stops[self._near_panels - 1]
        if first_far < z.size:
            x = v[first_far:]
            x_powers = [x]  # x¹, x², … by repeated products
            while len(x_powers) < _FAR_POWER_INT.max():
                x_powers.append(x_powers[-1] * x)
            for row, p in _FAR_ROWS:
                res[row, first_far:] *= x_powers[p - 1]
        if order is None:
            return res
        out = np.empty_like(res)
        out[:, order] = res
        return out

    def scalar(self, s: float) -> np.ndarray:
        """All seventeen functions at one float ``s`` (the hot-loop form; no validation)."""
        xi = s - 2.0
        if xi < 1.0:
            if xi < XI_MIN:
                return self.values(s)
            v = math.log(xi)
        else:
            v = 2.0 / s
        panel = bisect.bisect_right(self._inner_list, v)
        lo, hi = self._lo_list[panel], self._hi_list[panel]
        z = (2.0 * v - lo - hi) / (hi - lo)
        # Powers of |z| (a negative base takes numpy's slow pow path); the sign goes into the
        # mirrored coefficients, exactly.
        if z < 0.0:
            out = ((-z) ** self._powers).dot(self._blocks_mirrored[panel])
        else:
            out = (z**self._powers).dot(self._blocks[panel])
        if xi >= 1.0:
            out *= v**_FAR_POWER_VECTOR
        return out

    def __call__(self, s) -> MobilityFunctions:
        """The seventeen functions at ``s`` (float or array), as the reference returns them."""
        if isinstance(s, float | int) and math.isfinite(s) and s > 2.0:
            return MobilityFunctions(*self.scalar(float(s)).tolist())
        vals = self.values(s)
        if vals.ndim == 1:
            return MobilityFunctions(*vals.tolist())
        return MobilityFunctions(*vals)


def _panel_coefficients(
    lam: float, terms: int, edges: np.ndarray, to_s, from_s, far: bool
) -> np.ndarray:
    """Monomial (in z) coefficients of the interpolants on the panels between ``edges``.

    The nodes are Chebyshev points mapped to s; the fit uses the variable recomputed
    from the rounded s (near contact s = 2 + ξ rounds ξ ~ 1e-12 by 1e-4 relative).
    """
    nodes = chebyshev.chebpts1(DEGREE + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    s = to_s(lo + (hi - lo) * (nodes[None, :] + 1.0) / 2.0).ravel()
    z = (2.0 * from_s(s).reshape(lo.shape[0], -1) - lo - hi) / (hi - lo)
    ref = mobility_functions(lam, s, terms)
    vals = np.array([getattr(ref, k) for k in MOBILITY_NAMES]).T
    if far:
        vals = vals / (2.0 / s[:, None]) ** _FAR_POWER_VECTOR[None, :]
    out = np.empty((edges.size - 1, DEGREE + 1, len(MOBILITY_NAMES)))
    for p in range(edges.size - 1):
        block = vals[p * (DEGREE + 1) : (p + 1) * (DEGREE + 1)]
        out[p] = _CHEB_TO_MONOMIAL @ chebyshev.chebfit(z[p], block, DEGREE)
    return out


#: Chebyshev-to-monomial coefficient map of degree DEGREE (column k: T_k in powers of z).
_CHEB_TO_MONOMIAL = np.array(
    [np.pad(chebyshev.cheb2poly(row), (0, DEGREE - k)) for k, row in enumerate(np.eye(DEGREE + 1))]
).T


def _edges() -> tuple[np.ndarray, np.ndarray]:
    """Panel edges in t = ln ξ (near contact) and in x = 2/s (far)."""
    t_edges = np.concatenate(
        [
            np.linspace(math.log(XI_MIN), math.log(XI_LUBRICATION), LUBRICATION_PANELS + 1)[:-1],
            np.linspace(math.log(XI_LUBRICATION), 0.0, NEAR_PANELS + 1),
        ]
    )
    return t_edges, np.linspace(0.0, 2.0 / 3.0, FAR_PANELS + 1)


def _coefficients(lam: float, terms: int, t_edges: np.ndarray, x_edges: np.ndarray) -> np.ndarray:
    """The coefficient table of every panel, near panels first (the costly part of a build)."""
    near = _panel_coefficients(
        lam, terms, t_edges, lambda t: 2.0 + np.exp(t), lambda s: np.log(s - 2.0), far=False
    )
    far = _panel_coefficients(lam, terms, x_edges, lambda x: 2.0 / x, lambda s: 2.0 / s, far=True)
    return np.concatenate([near, far])


def _assemble(lam: float, terms: int, t_edges, x_edges, coeffs) -> FastMobility:
    for arr in (t_edges, x_edges, coeffs):
        arr.setflags(write=False)
    return FastMobility(lam, terms, t_edges, x_edges, coeffs)


def build_fast_mobility(lam, terms: int = DEFAULT_TERMS) -> FastMobility:
    """Build the interpolants for one λ (≈ 17 reference evaluations per panel)."""
    lam = validate_lam(lam)
    t_edges, x_edges = _edges()
    return _assemble(lam, terms, t_edges, x_edges, _coefficients(lam, terms, t_edges, x_edges))


@lru_cache(maxsize=32)
def fast_mobility(lam: float, terms: int = DEFAULT_TERMS) -> FastMobility:
    """:func:`build_fast_mobility`, once per λ per process and once per machine: the
    coefficient table is read from the disk cache of :mod:`.table_cache` when it holds
    this λ, order and code, else built and stored (the same bits either way)."""
    lam = validate_lam(lam)
    t_edges, x_edges = _edges()
    panels = t_edges.size - 1 + x_edges.size - 1
    coeffs = cached_table(
        table_key(lam, terms, (panels, DEGREE)),
        (panels, DEGREE + 1, len(MOBILITY_NAMES)),
        lambda: _coefficients(lam, terms, t_edges, x_edges),
    )
    return _assemble(lam, terms, t_edges, x_edges, coeffs)
