"""The k coefficients of §2.2, built from the two-sphere mobility map (2.2)–(2.5).

The seventeen mobility functions (Jeffrey & Onishi 1984, normalised as in eqs.
2.2–2.5) define, in the plane of motion, a linear map from the tangential forces and
the torques on the two spheres to their tangential velocities and rotation rates, and
a second map from the radial forces to the radial velocities.  With e_φ = e_θ × e_r,
F × e_r = F_θ e_φ and L × e_r = −L e_θ, and in the paper's scaling (forces by
6πμa1u1⁰, torques by 6πμa1²u1⁰, velocities by u1⁰, rates by u1⁰/a1):

    û1θ = y11a F1θ + 2/(1+λ) y12a F2θ + 3/2 y11b L1 + 6/(1+λ)² y21b L2
    û2θ = 2/(1+λ) y12a F1θ + y22a/λ F2θ + 6/(1+λ)² y12b L1 + 3/(2λ²) y22b L2
    ω̂1  = 3/2 y11b F1θ + 6/(1+λ)² y12b F2θ + 3/4 y11c L1 + 6/(1+λ)³ y12c L2
    ω̂2  = 6/(1+λ)² y21b F1θ + 3/(2λ²) y22b F2θ + 6/(1+λ)³ y21c L1 + 3/(4λ³) y22c L2
    û1r = x11a F1r + 2/(1+λ) x12a F2r,     û2r = 2/(1+λ) x12a F1r + x22a/λ F2r.

The applied loads (2.21)–(2.24) with the small-angle approximations of §2.2
(cos β2 ≈ 1, sin β2 ≈ β1/λ, sin(β1+β2) ≈ (1+λ)β1/λ, δL ≪ a1) are sums of three
generalised load vectors on (F1θ, F2θ, L1, L2):

    gravity  sinθ · (1, λ³γ, 0, 0)
    friction f_t  · (−1, 1, 1, λ)
    lever    b    · (−1, 1, 1+λ, 0),          b = β1 f_n/λ,

so every rate is k_i sinθ + k_j f_t + k_l b with k read off the map, and
ω̂ = (û1θ − û2θ)/r̂ (r̂ = r/a1).  With r̂ = 1 + λ this reproduces eqs. (2.27)–(2.29)
term by term, hence (2.38) with its three misprints corrected (k3: (3/4)(1+λ)y11c;
k6: 6/(1+λ)² y21c; k8: 6λ/(1+λ)² y21b).  The closed forms are used only as test oracles.

Along the line of centres the relative velocity is
(û2 − û1)·e_r = −(1−λ²γ)L cosθ + G f_r, with f_r the contact force on sphere 2 along
e_r, (1−λ²γ)L from eq. (2.13) and G = x11a − 4x12a/(1+λ) + x22a/λ the relative radial
mobility of equal and opposite forces (G → (1+λ)³ξ/(2λ²) at contact: Reynolds, 2.18).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import numpy as np

#: The seventeen mobility functions of eqs. (2.2)–(2.5), in Jeffrey & Onishi's names.
MOBILITY_FIELDS = (
    "x11a",
    "x12a",
    "x22a",
    "y11a",
    "y12a",
    "y22a",
    "y11b",
    "y12b",
    "y21b",
    "y22b",
    "x11c",
    "x12c",
    "x22c",
    "y11c",
    "y12c",
    "y21c",
    "y22c",
)


class MobilityFunctions(Protocol):
    """Anything carrying the seventeen mobility functions as attributes (duck-typed)."""

    x11a: float
    x12a: float
    x22a: float
    y11a: float
    y12a: float
    y22a: float
    y11b: float
    y12b: float
    y21b: float
    y22b: float
    y11c: float
    y12c: float
    y21c: float
    y22c: float


def tangential_mobility(mob: MobilityFunctions, lam: float) -> np.ndarray:
    """4×4 map (F1θ, F2θ, L1, L2) → (û1θ, û2θ, ω̂1, ω̂2), from eqs. (2.2)–(2.5)."""
    p = 1.0 + lam
    return np.array(
        [
            [mob.y11a, 2 / p * mob.y12a, 1.5 * mob.y11b, 6 / p**2 * mob.y21b],
            [2 / p * mob.y12a, mob.y22a / lam, 6 / p**2 * mob.y12b, 1.5 / lam**2 * mob.y22b],
            [1.5 * mob.y11b, 6 / p**2 * mob.y12b, 0.75 * mob.y11c, 6 / p**3 * mob.y12c],
            [
                6 / p**2 * mob.y21b,
                1.5 / lam**2 * mob.y22b,
                6 / p**3 * mob.y21c,
                0.75 / lam**3 * mob.y22c,
            ],
        ],
        dtype=float,
    )


def radial_mobility(mob: MobilityFunctions, lam: float) -> np.ndarray:
    """2×2 map (F1r, F2r) → (û1r, û2r), from eqs. (2.2)–(2.3)."""
    p = 1.0 + lam
    return np.array([[mob.x11a, 2 / p * mob.x12a], [2 / p * mob.x12a, mob.x22a / lam]], dtype=float)


def load_vectors(lam: float, gamma: float) -> np.ndarray:
    """Columns: generalised loads of gravity (per sinθ), friction (per f_t), lever (per b).

    Eqs. (2.21)–(2.24) with the small-angle approximations of §2.2.
    """
    return np.array(
        [
            [1.0, -1.0, -1.0],
            [lam**3 * gamma, 1.0, 1.0],
            [0.0, 1.0, 1.0 + lam],
            [0.0, lam, 0.0],
        ]
    )


@dataclass(frozen=True)
class Coefficients:
    """k1…k9 of eqs. (2.27)–(2.29) and the radial mobilities, at one separation.

    ``k[i, j]``: row i of (ω̂1, ω̂2, ω̂), column j of (sinθ, f_t, b), so k1 = k[0, 0],
    k2 = k[0, 1], …, k9 = k[2, 2]; ``c.k1`` … ``c.k9`` and ``c.alpha1`` … ``c.alpha9``
    read them by name.  ``drive`` is (1−λ²γ)L (eq. 2.13) and ``resistance`` is G (see
    the module docstring); both are O(ξ) near contact.
    """

    k: np.ndarray
    drive: float
    resistance: float
    lam: float

    def __getattr__(self, name: str) -> float:
        digit = name[-1:]
        if digit.isdigit() and digit != "0" and name[:-1] in ("k", "alpha"):
            values = self.k.ravel() if name[0] == "k" else self.alphas()
            return float(values[int(digit) - 1])
        raise AttributeError(name)

    def alphas(self) -> np.ndarray:
        """α1…α9 of eq. (2.37), with α3 = k6 − k3 (printed k6 − k4; docs/model.md)."""
        k1, k2, k3, k4, k5, k6, k7, k8, k9 = self.k.ravel()
        lam = self.lam
        return np.array(
            [
                (1 + lam) * k7 - k1 - lam * k4,
                k2 + lam * k5 - (1 + lam) * k8,
                k6 - k3,
                k2 - k5,
                k3 + lam * k6 - (1 + lam) * k9,
                k1 - k7,
                k8 - k2,
                k3 - k9,
                k4 - k1,
            ]
        )


def k_coefficients(
    mob: MobilityFunctions, lam: float, gamma: float, r_hat: float | None = None
) -> Coefficients:
    """k1…k9 and the radial mobilities from the mobility functions (eqs. 2.2–2.5, 2.21–2.29).

    Parameters
    ----------
    mob : MobilityFunctions
        The seventeen functions at the separation of interest (scalars).
    lam, gamma : float
        λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ).
    r_hat : float, optional
        Centre distance over a1 used in ω̂ = (û1θ − û2θ)/r̂; default 1 + λ, the
        contact value of eq. (2.29).
    """
    r_hat = 1.0 + lam if r_hat is None else r_hat
    velocities = tangential_mobility(mob, lam) @ _constants(lam, gamma)[0]
    k = np.empty((3, 3))
    k[:2] = velocities[2:]
    k[2] = (velocities[0] - velocities[1]) / r_hat
    drive, resistance = radial_coefficients(mob, lam, gamma)
    return Coefficients(k=k, drive=drive, resistance=resistance, lam=float(lam))


@lru_cache(maxsize=64)
def _constants(lam: float, gamma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`load_vectors` and the radial force pairs of :func:`radial_coefficients`
    (equal and opposite; gravity), read-only: the hot loops reuse them."""
    out = (load_vectors(lam, gamma), np.array([-1.0, 1.0]), np.array([1.0, lam**3 * gamma]))
    for a in out:
        a.setflags(write=False)
    return out


def radial_coefficients(mob: MobilityFunctions, lam: float, gamma: float) -> tuple[float, float]:
    """(1−λ²γ)L of eq. (2.13) and G, the relative radial mobility of equal and opposite
    forces (module docstring), from the X^A functions."""
    radial = radial_mobility(mob, lam)
    # a unit force on sphere 2 along e_r and minus it on 1; gravity's pair
    _, opposite, gravity = _constants(lam, gamma)
    drive = -float(opposite @ radial @ gravity)
    resistance = float(opposite @ radial @ opposite)
    return drive, resistance
