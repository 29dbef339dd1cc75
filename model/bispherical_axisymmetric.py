"""Axisymmetric bispherical-coordinate series shared by three classical two-body problems.

In bispherical coordinates (η, μ) a sphere of radius a whose centre is a distance l from
the symmetry plane η = 0 is the surface η = α with cosh α = l/a.  The drag on the sphere
for three axisymmetric motions is (4/3) sinh α Σ_{n≥1} c_n B_n with
c_n = n(n+1)/((2n−1)(2n+3)), k = 2n+1 and

* two equal spheres translating together along their line of centres (Stimson &
  Jeffery 1926):   B_n = 1 − (4 sinh²(kα/2) − k² sinh²α) / (2 sinh kα + k sinh 2α);
* a sphere moving normal to a no-slip plane at η = 0 (Brenner 1961):
  B_n = (2 sinh kα + k sinh 2α) / (4 sinh²(kα/2) − k² sinh²α) − 1;
* two equal spheres approaching each other with equal and opposite velocities
  (Brenner 1961; Maude 1961):
  B_n = (4 cosh²(kα/2) + k² sinh²α) / (2 sinh kα − k sinh 2α) − 1.

Numerics.  Every bracket is rewritten as (numerator − denominator)/(…) with the
difference written as a sum of positive parts, all factors scaled by e^{−kα} so nothing
overflows, and the two small-α differences 2 sinh(kα/2) − k sinh α and
2 sinh kα − k sinh 2α summed as Taylor series where kα < 2.  The series are summed until
the tail bound t_N/(1 − e^{−α}) (valid once N ≥ 2/α, where the term ratio is below
e^{−α}) falls below ``rtol`` times each partial sum.
"""

from __future__ import annotations

import math

import numpy as np

#: Default relative tolerance of the series sums (a few ulps above double round-off).
RTOL = 1e-14
#: Terms are summed in blocks of this size until the tail bound is met.
_BLOCK = 256
#: Hard cap on the number of terms (reached only for gaps far below 1e-9 radii).
_MAX_TERMS = 2_000_000


def check_finite_above(name: str, value: float, lower: float) -> float:
    """Return ``value`` as float if finite and > ``lower``, else raise ValueError naming it."""
    v = float(value)
    if not math.isfinite(v) or v <= lower:
        raise ValueError(f"{name} must be finite and > {lower:g}, got {value!r}")
    return v


def _taylor_difference(k: np.ndarray, alpha: float, base: float) -> np.ndarray:
    """D = Σ_{j≥1} α^{2j+1} ((k²/base²)^j − 1) / (2j+1)!, for kα/base < 1.

    With base = 2, k·D(k, 2β) = 2 sinh(kβ) − k sinh 2β (see :func:`_scaled_difference`).
    """
    total = np.zeros_like(k)
    a2 = alpha * alpha
    apow = alpha  # α^(2j+1)
    kpow = np.ones_like(k)  # (k²/base²)^j
    ratio = k * k / (base * base)
    fact = 1.0  # (2j+1)!
    for j in range(1, 40):
        apow *= a2
        kpow = kpow * ratio
        fact *= (2 * j) * (2 * j + 1)
        term = apow * (kpow - 1.0) / fact
        total += term
        if np.all(np.abs(term) <= 1e-17 * np.abs(total)):
            break
    return total


def _scaled_difference(k: np.ndarray, alpha: float, half: bool) -> np.ndarray:
    """e^{−y}·(2 sinh y − k sinh 2β) with y = kβ, without cancellation.

    ``half``: β = α/2 (y = kα/2; the wall problem's 2 sinh(kα/2) − k sinh α), else β = α
    (y = kα; the approaching spheres' 2 sinh kα − k sinh 2α).  For y ≥ 1 the direct form
    (1 − e^{−2y}) − k sinh 2β·e^{−y} loses at most about one digit; below, the difference
    is 2k Σ_{j≥1} β^{2j+1}(k^{2j} − 4^j)/(2j+1)!, summed as its series.
    """
    beta = alpha / 2.0 if half else alpha
    y = k * beta
    out = -np.expm1(-2.0 * y) - k * math.sinh(2.0 * beta) * np.exp(-y)
    small = y < 1.0
    if np.any(small):
        ks = k[small]
        # 2 sinh(kβ) − k sinh(2β) = 2 Σ_j β^{2j+1}(k^{2j+1} − k 2^{2j})/(2j+1)!
        #                         = 2k Σ_{j≥1} (2β)^{2j+1}/2 ((k/2)^{2j} − 1)/(2j+1)!
        series = _taylor_difference(ks, 2.0 * beta, 2.0)
        out[small] = ks * series * np.exp(-y[small])
    return out


def bispherical_terms(alpha: float, n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Terms c_n·B_n of the three series of the module docstring at orders ``n``.

    Parameters
    ----------
    alpha : float
        Bispherical coordinate of the sphere surface, α > 0.
    n : ndarray of int
        Orders, n ≥ 1.

    Returns
    -------
    together, wall, approach : ndarray
        Stimson & Jeffery (spheres moving together), Brenner (sphere normal to a
        wall), and two equal spheres approaching each other; each without the
        prefactor (4/3) sinh α.
    """
    n = np.asarray(n, dtype=float)
    k = 2.0 * n + 1.0
    x = k * alpha
    e = np.exp(-x)
    eh = np.exp(-x / 2.0)
    sh = math.sinh(alpha)
    sh2 = math.sinh(2.0 * alpha)
    coef = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0))
    # Scaled by e^{-x}: N − D for the first two problems (a sum of positive parts) ...
    diff = e * (2.0 * (1.0 - e) + k * sh2 + k * k * sh * sh)
    num = (1.0 - e * e) + k * sh2 * e  # 2 sinh x + k sinh 2α
    den = _scaled_difference(k, alpha, half=True) * ((1.0 - e) + k * sh * eh)
    # ... and for the approaching spheres, 4cosh²(x/2) + k² sinh²α − (2 sinh x − k sinh 2α).
    diff_app = e * (2.0 * (1.0 + e) + k * sh2 + k * k * sh * sh)
    den_app = _scaled_difference(k, alpha, half=False)
    # Beyond x ≈ 745 every scaled factor underflows to 0 and the terms are exactly 0.
    live = diff > 0.0
    together = coef * diff / num
    wall = np.where(live, coef * diff / np.where(live, den, 1.0), 0.0)
    approach = np.where(live, coef * diff_app / np.where(live, den_app, 1.0), 0.0)
    return together, wall, approach


def bispherical_sums(alpha: float, rtol: float = RTOL, n_terms: int | None = None):
    """Sum the three series at one α; return ``(together, wall, approach, terms_used)``.

    Each sum is without the prefactor (4/3) sinh α.  With ``n_terms`` given exactly that
    many terms are summed (convergence studies); otherwise terms are added until the
    tail bound is below ``rtol`` for every sum.
    """
    if n_terms is not None:
        if int(n_terms) != n_terms or n_terms < 1:
            raise ValueError(f"n_terms = {n_terms!r}: must be a whole number >= 1")
        parts = bispherical_terms(alpha, np.arange(1, int(n_terms) + 1))
        return (*(float(np.sum(p)) for p in parts), int(n_terms))
    sums = np.zeros(3)
    start = 1
    min_terms = 2.0 / alpha
    q = -math.expm1(-alpha)  # 1 − e^{−α}
    while start <= _MAX_TERMS:
        n = np.arange(start, start + _BLOCK)
        parts = bispherical_terms(alpha, n)
        # Tail after term N is below t_N/(1 − e^{−α}) once N ≥ 2/α (ratio < e^{−α}).
        ok = n >= min_terms
        for total, p in zip(sums, parts, strict=True):
            ok &= p / q <= rtol * (total + np.cumsum(p))
        if np.any(ok):
            stop = int(np.argmax(ok)) + 1
            out = [float(total + np.sum(p[:stop])) for total, p in zip(sums, parts, strict=True)]
            return (*out, start + stop - 1)
        sums += [float(np.sum(p)) for p in parts]
        start += _BLOCK
    raise ValueError(f"series did not converge within {_MAX_TERMS} terms at alpha={alpha!r}")


def alpha_from_gap(gap):
    """α = arccosh(1 + gap), accurate for tiny gaps.

    ``gap`` is the clearance to the symmetry plane in radii: δ/a for a sphere above a
    wall, (s − 2)/2 = ξ/2 for two equal spheres at centre distance s = r/a.
    """
    g = np.asarray(gap, dtype=float)
    out = np.log1p(g + np.sqrt(g * (2.0 + g)))
    return float(out) if np.ndim(gap) == 0 else out
