"""Fall laws after an inversion, and synthetic falls made with them.

Both experiments are one-dimensional falls dx/dt = k·m(x) from rest at x0 after the
inversion instant t0 (assumed instantaneous; its uncertainty is the σ_t0 of the
estimators):

* sphere–plane (eq. 3.1): x = δ/a, k = U0/a, m = U/U0 the normal mobility — the
  lubrication law m = x/(1 + x) of (3.1), or Brenner's (1961) exact m = 1/f
  (:func:`sedtrack.model.sphere_plane.normal_mobility`);
* inverted pair (eq. 3.2): x = ξ, k = 2(1 − λ²γ)u1⁰/((1 + λ)a1) (eq. 2.12 at θ = π), m = L —
  the leading-order L = L1 ξ of (3.2) (with L1 absorbed into k), or the exact L(ξ):
  :func:`sedtrack.model.hydrodynamics.relative_mobility` (for λ = 1 it is checked in the tests
  against the equal-sphere L = x11a − x12a of :mod:`sedtrack.model.approaching_spheres`).

The fall is k(t − t0) = G(x) − G(x0) with G(x) = ∫ dx/m(x).  A :class:`FallLaw`
tabulates G once on a grid in u = ln x (six-point Gauss–Legendre panels,
piecewise-cubic Hermite interpolation with the exact derivative dG/du = x/m(x)), together
with its inverse, so a whole track costs two spline evaluations — the reason the
whole-track fits are fast.  Below the grid G is continued by its near-contact form
u/m1 (m ≈ m1 x); the constant cancels in every difference.  The interpolation is
checked against the closed form of the lubrication law in
``tests/estimators/test_falls.py``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.interpolate import CubicHermiteSpline

#: Grid of u = ln x: spacing below and above x = 0.01, and Gauss–Legendre points per
#: panel.  The Hermite error is about du⁴/384·|d⁴G/du⁴| with d⁴G/du⁴ ≈ x far from contact,
#: so the fine spacing keeps it below 1e-10 up to x = 5.
_DU_NEAR, _DU_FAR, _U_SWITCH = 0.05, 0.01, math.log(0.01)
_GAUSS = np.polynomial.legendre.leggauss(6)
#: Below this gap Brenner's series is replaced by its Cox–Brenner (1967) form
#: a/δ + (1/5) ln(a/δ) + 0.971, whose relative error there is far below anything a
#: track can see.
BRENNER_ASYMPTOTE_BELOW = 1e-5


@dataclass(frozen=True)
class FallLaw:
    """A tabulated fall law dx/dT = m(x) (T = k t): G(x) = ∫ dx/m and its inverse.

    Build with :func:`build_law` or the named laws below; ``x_min``..``x_max`` is the
    tabulated range (positions beyond ``x_max`` raise ValueError).
    """

    name: str
    x_min: float
    x_max: float
    slope0: float
    _g_of_u: CubicHermiteSpline
    _u_of_g: CubicHermiteSpline

    def potential(self, x) -> np.ndarray:
        """G(x) (up to a constant), continued below ``x_min`` by ln(x)/m1."""
        u = np.log(np.asarray(x, dtype=float))
        if np.any(u > math.log(self.x_max) + 1e-12):
            raise ValueError(f"{self.name}: x beyond the tabulated x_max = {self.x_max:g}")
        u0 = math.log(self.x_min)
        below = u < u0
        out = self._g_of_u(np.where(below, u0, u))
        return np.where(below, out + (u - u0) / self.slope0, out)

    def elapsed(self, x0, x) -> np.ndarray:
        """Dimensionless time T = k t to go from x0 to x: G(x) − G(x0)."""
        return self.potential(x) - self.potential(x0)

    def position(self, x0: float, big_t, clip: bool = False) -> np.ndarray:
        """x after dimensionless time T ≥ 0 from x0 (x0 itself for T ≤ 0).

        Beyond ``x_max`` raise ValueError, or with ``clip`` return ``x_max`` (used inside
        fits, where a trial step may overshoot; the residual then steers it back).
        """
        g = self.potential(x0) + np.clip(np.asarray(big_t, dtype=float), 0.0, None)
        g0 = float(self._g_of_u(math.log(self.x_min)))
        g_max = float(self._g_of_u(math.log(self.x_max)))
        if not clip and np.any(g > g_max + 1e-9):
            raise ValueError(f"{self.name}: the fall leaves the tabulated range x ≤ {self.x_max:g}")
        below = g < g0
        u = np.where(
            below,
            math.log(self.x_min) + (g - g0) * self.slope0,
            self._u_of_g(np.clip(g, g0, g_max)),
        )
        return np.exp(u)


def build_law(name: str, mobility, x_min: float, x_max: float) -> FallLaw:
    """Tabulate the law dx/dT = ``mobility``(x) (vectorised, positive, ≈ m1·x near 0)."""
    u_lo, u_hi = math.log(x_min), math.log(x_max)
    near = np.arange(u_lo, min(_U_SWITCH, u_hi), _DU_NEAR)
    far = np.arange(near[-1] + _DU_FAR if near.size else u_lo, u_hi + _DU_FAR, _DU_FAR)
    u_nodes = np.concatenate([near, far])
    x_nodes = np.exp(u_nodes)
    nodes, weights = _GAUSS
    left, right = u_nodes[:-1], u_nodes[1:]
    half = 0.5 * (right - left)
    u_q = (0.5 * (left + right))[:, None] + half[:, None] * nodes[None, :]
    x_q = np.exp(u_q)
    integrand = x_q / np.asarray(mobility(x_q.ravel()), dtype=float).reshape(x_q.shape)
    increments = (integrand * weights[None, :]).sum(axis=1) * half
    m_nodes = np.asarray(mobility(x_nodes), dtype=float)
    if not np.all(np.isfinite(m_nodes)) or np.any(m_nodes <= 0):
        raise ValueError(f"{name}: the mobility must be finite and positive on the grid")
    slope0 = float(m_nodes[0] / x_nodes[0])
    g_nodes = u_nodes[0] / slope0 + np.concatenate([[0.0], np.cumsum(increments)])
    dg_du = x_nodes / m_nodes
    g_of_u = CubicHermiteSpline(u_nodes, g_nodes, dg_du)
    u_of_g = CubicHermiteSpline(g_nodes, u_nodes, 1.0 / dg_du)
    return FallLaw(name, float(x_nodes[0]), float(x_nodes[-1]), slope0, g_of_u, u_of_g)


@functools.cache
def plane_lubrication() -> FallLaw:
    """The lubrication law of eq. (3.1), U/U0 = δ/(a + δ); x = δ/a."""
    return build_law("sphere-plane lubrication δ/(a+δ)", lambda h: h / (1.0 + h), 1e-9, 20.0)


def _brenner_mobility(h: np.ndarray) -> np.ndarray:
    from sedtrack.model.sphere_plane import LUBRICATION_CONSTANT, normal_mobility

    h = np.asarray(h, dtype=float)
    out = np.empty_like(h)
    near = h < BRENNER_ASYMPTOTE_BELOW
    hn = h[near]
    out[near] = 1.0 / (1.0 / hn + 0.2 * np.log(1.0 / hn) + LUBRICATION_CONSTANT)
    if np.any(~near):
        out[~near] = normal_mobility(h[~near], rtol=1e-12)
    return out


@functools.cache
def plane_brenner() -> FallLaw:
    """Brenner's (1961) exact normal mobility of a sphere below a plane; x = δ/a."""
    return build_law("sphere-plane Brenner (1961)", _brenner_mobility, 1e-9, 20.0)


@functools.cache
def pair_leading_order() -> FallLaw:
    """The near-contact law of eq. (3.2), dξ/dT ∝ ξ (L = L1 ξ, L1 folded into the rate)."""
    return build_law("two-sphere leading order L = L1 ξ", lambda x: x, 1e-9, 3.0)


def exact_pair_mobility(lam: float, gamma: float):
    """(L(ξ) vectorised, source name) for the exact inverted-pair law at size ratio λ, γ."""
    from sedtrack.model.hydrodynamics import relative_mobility

    def mob(xi):
        return np.asarray(relative_mobility(lam, gamma, 2.0 + np.asarray(xi)))[0]

    return mob, "sedtrack.model.hydrodynamics.relative_mobility"


@functools.cache
def pair_exact(lam: float, gamma: float) -> FallLaw:
    """The exact inverted-pair law dξ/dT = L(ξ) (:func:`exact_pair_mobility`)."""
    mob, source = exact_pair_mobility(lam, gamma)
    return build_law(f"two-sphere exact L(ξ), λ = {lam:g} [{source}]", mob, 1e-9, 3.0)


def pair_rate(lam: float, gamma: float, u1_m_s: float, a1_m: float) -> float:
    """k = 2(1 − λ²γ)u1⁰/((1 + λ)a1), the rate of dξ/dt = k L(ξ) (eq. 2.12 at θ = π)."""
    return 2.0 * (1.0 - lam**2 * gamma) * u1_m_s / ((1.0 + lam) * a1_m)


# --------------------------------------------------------------------------- synthetic


@dataclass(frozen=True)
class SyntheticFall:
    """A sampled fall: frame times, the exact law, and the tracking noise to add.

    Attributes
    ----------
    x0 : starting position (δ0/a, or ξ0).
    rate : k in dx/dt = k m(x) (1/s).
    t0 : inversion instant (s).
    fps : frame rate (1/s); frames at t_first + j/fps.
    duration : seconds of video after t0.
    pre : seconds of video before t0.
    """

    x0: float
    rate: float
    t0: float
    fps: float
    duration: float
    pre: float = 1.0

    def __post_init__(self):
        for field, lo in (("x0", 0.0), ("rate", 0.0), ("fps", 0.0), ("duration", 0.0)):
            v = getattr(self, field)
            if not (math.isfinite(v) and v > lo):
                raise ValueError(f"SyntheticFall.{field} = {v!r}: must be finite and > {lo:g}")
        if not (math.isfinite(self.t0) and math.isfinite(self.pre) and self.pre >= 0):
            raise ValueError("SyntheticFall.t0 must be finite and pre >= 0")

    def times(self) -> np.ndarray:
        """Frame times (s)."""
        n = int(math.floor((self.pre + self.duration) * self.fps)) + 1
        return self.t0 - self.pre + np.arange(n) / self.fps

    def positions(self, law: FallLaw, t=None) -> np.ndarray:
        """Exact x at ``t`` (default: the frame times)."""
        t = self.times() if t is None else np.asarray(t, dtype=float)
        return law.position(self.x0, self.rate * (t - self.t0))


def plane_table(t, z1_m, x1_m: float = 0.0, y1_m: float = 0.0) -> pd.DataFrame:
    """A pair table (schema PAIR) for a plane fall: sphere 1 only, the rest NaN."""
    from sedtrack.files.schema import PAIR

    t = np.asarray(t, dtype=float)
    nan = np.full_like(t, np.nan)
    df = pd.DataFrame(
        {
            "t": t,
            "x1": np.full_like(t, x1_m),
            "y1": np.full_like(t, y1_m),
            "z1": np.asarray(z1_m, dtype=float),
            "x2": nan,
            "y2": nan,
            "z2": nan,
            "theta": nan,
            "gap": nan,
            "xi": nan,
            "phi1": nan,
            "phi2": nan,
            "quality": np.zeros(t.shape, dtype=np.int64),
        }
    )
    return PAIR.validate(df)


def inverted_pair_table(t, xi, a1_m: float, a2_m: float) -> pd.DataFrame:
    """A pair table for an inverted pair along the vertical: light sphere fixed at 0."""
    from sedtrack.files.schema import PAIR

    t = np.asarray(t, dtype=float)
    xi = np.asarray(xi, dtype=float)
    gap = xi * (a1_m + a2_m) / 2.0
    zeros = np.zeros_like(t)
    df = pd.DataFrame(
        {
            "t": t,
            "x1": zeros,
            "y1": zeros,
            "z1": -(a1_m + a2_m) - gap,
            "x2": zeros,
            "y2": zeros,
            "z2": zeros,
            "theta": np.full_like(t, math.pi),
            "gap": gap,
            "xi": xi,
            "phi1": zeros,
            "phi2": zeros,
            "quality": np.zeros(t.shape, dtype=np.int64),
        }
    )
    return PAIR.validate(df)
