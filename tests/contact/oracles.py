"""Closed forms of the paper, typed in as independent test oracles (corrected per docs/model.md).

Nothing in ``model.contact`` imports this module: the library builds the k coefficients
from the mobility map and solves each stage as a linear system; these are the paper's
printed results for the same quantities, with the misprints of docs/model.md corrected.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from sedtrack.model.contact.coefficients import MOBILITY_FIELDS


def random_mobility(rng: np.random.Generator) -> SimpleNamespace:
    """Arbitrary values for the seventeen functions (the identities are algebraic)."""
    return SimpleNamespace(**{f: float(rng.uniform(-1.5, 1.5)) for f in MOBILITY_FIELDS})


def k_printed(m, lam: float, gamma: float) -> np.ndarray:
    """k1…k9 of eq. (2.38), corrected: k3 (3/4)(1+λ)y11c, k6 6/(1+λ)² y21c, k8 y21b."""
    p = 1 + lam
    k1 = 1.5 * m.y11b + m.y12b * 6 * lam**3 * gamma / p**2
    k2 = -1.5 * m.y11b + 6 / p**2 * m.y12b + 0.75 * m.y11c + 6 * lam / p**3 * m.y12c
    k3 = -1.5 * m.y11b + 6 / p**2 * m.y12b + 0.75 * p * m.y11c
    k4 = 6 / p**2 * m.y21b + 1.5 * lam * gamma * m.y22b
    k5 = -6 / p**2 * m.y21b + 1.5 / lam**2 * m.y22b + 6 / p**3 * m.y21c + 0.75 / lam**2 * m.y22c
    k6 = -6 / p**2 * m.y21b + 1.5 / lam**2 * m.y22b + 6 / p**2 * m.y21c
    k7 = (m.y11a - 2 / p * (1 - lam**3 * gamma) * m.y12a - lam**2 * gamma * m.y22a) / p
    k8 = (
        -m.y11a
        + 4 / p * m.y12a
        + 1.5 * m.y11b
        + 6 * lam / p**2 * m.y21b
        - m.y22a / lam
        - 6 / p**2 * m.y12b
        - 1.5 / lam * m.y22b
    ) / p
    k9 = (-m.y11a + 4 / p * m.y12a + 1.5 * p * m.y11b - m.y22a / lam - 6 / p * m.y12b) / p
    return np.array([[k1, k2, k3], [k4, k5, k6], [k7, k8, k9]])


def relative_L(m, lam: float, gamma: float) -> float:
    """(1 − λ²γ)L of eq. (2.13)."""
    return m.x11a - 2 * (1 - lam**3 * gamma) / (1 + lam) * m.x12a - lam**2 * gamma * m.x22a


def alphas(k: np.ndarray, lam: float) -> SimpleNamespace:
    """α1…α9 of eq. (2.37) with α3 = k6 − k3 (docs/model.md)."""
    k1, k2, k3, k4, k5, k6, k7, k8, k9 = k.ravel()
    return SimpleNamespace(
        a1=(1 + lam) * k7 - k1 - lam * k4,
        a2=k2 + lam * k5 - (1 + lam) * k8,
        a3=k6 - k3,
        a4=k2 - k5,
        a5=k3 + lam * k6 - (1 + lam) * k9,
        a6=k1 - k7,
        a7=k8 - k2,
        a8=k3 - k9,
        a9=k4 - k1,
    )


def big_c(lam: float, gamma: float, L1: float) -> float:
    """C = 2λ²(1−λ²γ)L1/(1+λ)³ (eqs. 2.19, 2.32)."""
    return 2 * lam**2 * (1 - lam**2 * gamma) * L1 / (1 + lam) ** 3


def large_rolling(a, lam, gamma, L1, xi, beta, theta):
    """(f_t, f_n): eq. (2.35) and the corrected (2.36)."""
    p = 1 + lam
    s, c = math.sin(theta), math.cos(theta)
    lg = 1 - lam**2 * gamma
    num = (
        p**3 * a.a1 + 2 * beta**2 * p * (a.a1 * a.a8 + a.a5 * a.a6) / xi
    ) * s - 2 * beta * a.a5 * lam * lg * L1 * c
    den = (
        p**3 * a.a2
        + p**3 * beta**2 * a.a5 / lam**2
        + 2 * beta**2 * p * (a.a2 * a.a8 + a.a5 * a.a7) / xi
    )
    f_t = num / den
    f_n = (
        2 * lam**2 * lg * L1 * c
        - 2 * lam * p * beta * a.a6 * s / xi
        + beta * (p**3 / lam + 2 * lam * p * a.a7 / xi) * f_t
    ) / (p**3 + 2 * p * beta**2 * a.a8 / xi)
    return f_t, f_n


def large_slipping_fn(a, lam, gamma, L1, xi, beta, theta, mu):
    """f_n of eq. (2.41) (σ = +1; f_t = μf f_n)."""
    p = 1 + lam
    lg = 1 - lam**2 * gamma
    num = mu * (
        2 * lg * lam**2 * L1 * math.cos(theta) - 2 * beta * lam * p * a.a6 * math.sin(theta) / xi
    )
    den = p**3 * (1 - beta * mu / lam) - 2 * beta * lam * p * (mu * a.a7 - beta * a.a8 / lam) / xi
    return num / den / mu


def theta_slip_large(a, lam, gamma, L1, xi, beta, mu):
    """θs of eq. (2.39) with c1, c3, c4 of (2.40) and the corrected c2."""
    p = 1 + lam
    lg = 1 - lam**2 * gamma
    d = (
        p**3 * a.a2
        + p**3 * a.a5 * beta**2 / lam**2
        + 2 * p * beta**2 * (a.a2 * a.a8 + a.a5 * a.a7) / xi
    )
    dn = p**3 + 2 * beta**2 * p * a.a8 / xi
    pp = p**3 * a.a1 + 2 * p * beta**2 * (a.a1 * a.a8 + a.a5 * a.a6) / xi
    e = 2 * lam * p * a.a7 / xi + p**3 / lam
    c1 = 2 * beta * a.a5 * lam * lg * L1 * dn
    c2 = 2 * lam * lg * L1 * (lam * d - beta**2 * a.a5 * e)
    c3 = dn * pp
    c4 = (2 * beta * lam * p * a.a6 / xi) * d - beta * pp * e
    return math.atan2(c1 + mu * c2, c3 + mu * c4)


def held_rigid(a, lam, beta, theta):
    """(f_n^L, f_t^L + f_t^S): eqs. (2.49)-(2.50), α3 = k6 − k3."""
    s = math.sin(theta)
    den = a.a3 * a.a7 - a.a4 * a.a8
    f_n_large = lam * (a.a4 * a.a6 - a.a9 * a.a7) * s / (beta * den)
    return f_n_large, (a.a3 * a.a6 - a.a9 * a.a8) * s / den


def theta_slip_held(a, lam, gamma, L1, mu, printed=False):
    """θs of eq. (2.51), corrected: the numerator is C, not C μf.

    From f_t = μf f_n with f_t = P sinθ (2.50), b = Q sinθ (2.49) and the sliding normal
    balance f_n − μf b = C cosθ (2.48): tanθs = C μf/(P − μf² Q) = C/(P/μf − μf Q), and
    the printed bracket equals P/μf − μf Q (since α8 Q = α7 P − α6).  ``printed=True``
    gives the printed form, tan θs = C μf/(P/μf − μf Q), for the test that tells them apart.
    """
    ratio = (a.a3 * a.a6 - a.a9 * a.a8) / (a.a3 * a.a7 - a.a4 * a.a8)
    den = ratio * (a.a8 - a.a7 * mu**2) / (a.a8 * mu) + a.a6 / a.a8 * mu
    return math.atan(big_c(lam, gamma, L1) * (mu if printed else 1.0) / den)


def held_sliding(a, lam, gamma, L1, beta, theta, mu):
    """(f_t, f_n^L): the corrected (2.52) and (2.53) (σ = +1)."""
    s, c = math.sin(theta), math.cos(theta)
    f_t = mu * (a.a8 * big_c(lam, gamma, L1) * c - mu * a.a6 * s) / (a.a8 - a.a7 * mu**2)
    return f_t, lam * (a.a7 * f_t - a.a6 * s) / (beta * a.a8)


def theta_slip_small(a, lam, gamma, L1, mu):
    """tan θs = 2λ²(1−λ²γ)L1 μf α2/((1+λ)³α1): small bumps alone (β1 = 0)."""
    return math.atan(big_c(lam, gamma, L1) * mu * a.a2 / a.a1)
