"""Velocities of both spheres in the lab frame, eqs. (2.8)–(2.11) and (2.25)–(2.26).

The plane of motion is (x, z), z up, gravity along −z.  For a positive offset the heavy
sphere 1 passes on the +x side of the light sphere 2; with θ the angle of the line of
centres from gravity, the unit vector from 1 to 2 is e_r = (−sinθ, −cosθ) and the
paper's e_θ (the direction with ĝ·e_θ = +sinθ used by the contact model's load
vectors) is e_θ = (cosθ, −sinθ), so that x1 − x2 = r̂ (sinθ, cosθ) and ω̂ = (û1θ − û2θ)/r̂
is the rate of increase of θ.  Velocities are in units of u1⁰, lengths in a1.

Tangential velocities and rotation rates come from the mobility map of (2.2)–(2.5)
applied to gravity (per sinθ), friction (per f_t) and the lever of the normal force
(per b = β1 f_n/λ) (:func:`sedtrack.model.contact.coefficients.tangential_mobility` and
``load_vectors``): with f_t = b = 0 this is (2.8)–(2.11), otherwise (2.25)–(2.26).
Radial velocities carry gravity only, as in (2.25)–(2.26): at contact the normal force
moves the touching pair as one body (x11a = 2x12a/(1+λ) = x22a/λ to O(ξ)).  Their
difference is −(1−λ²γ)L cosθ with L of eq. (2.13), the radial part of (2.12).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from ..contact.coefficients import (
    MOBILITY_FIELDS,
    load_vectors,
    radial_mobility,
    tangential_mobility,
)
from ..hydrodynamics.fast import fast_mobility


def mobility_at(lam: float, s: float) -> SimpleNamespace:
    """The seventeen mobility functions at one ``s`` from the per-λ fast interpolants."""
    return SimpleNamespace(**dict(zip(MOBILITY_FIELDS, fast_mobility(lam).scalar(s), strict=True)))


def pair_velocities(
    lam: float, gamma: float, s: float, theta: float, f_t: float = 0.0, b: float = 0.0
) -> np.ndarray:
    """(û1r, û1θ, û2r, û2θ, ω̂1, ω̂2) at separation ``s`` and angle ``theta``.

    Eqs. (2.8)–(2.11) without contact forces; (2.25)–(2.26) with friction ``f_t`` and
    lever ``b`` (scaled by 6πμa1u1⁰).
    """
    mob = mobility_at(lam, s)
    return _velocities(
        tangential_mobility(mob, lam), radial_mobility(mob, lam), lam, gamma, theta, f_t, b
    )


def contact_velocities(
    lam: float, gamma: float, s: float, theta: float, f_t: float, omega1: float
) -> np.ndarray:
    """:func:`pair_velocities` on a contact model's path, which reports ω̂1 and f_t.

    The lever b = β1 f_n/λ is recovered from ω̂1 = k1 sinθ + k2 f_t + k3 b (eq. 2.27),
    whatever the stage (one bump, two bumps, or the held large bump of CSL); the
    velocities then follow from (2.25)–(2.26) with the same mobilities.
    """
    mob = mobility_at(lam, s)
    tangential = tangential_mobility(mob, lam)
    k1, k2, k3 = (tangential @ load_vectors(lam, gamma))[2]
    b = (omega1 - k1 * math.sin(theta) - k2 * f_t) / k3
    return _velocities(tangential, radial_mobility(mob, lam), lam, gamma, theta, f_t, b)


def _velocities(
    tangential: np.ndarray,
    radial: np.ndarray,
    lam: float,
    gamma: float,
    theta: float,
    f_t: float,
    b: float,
) -> np.ndarray:
    """(2.25)–(2.26) from the tangential (4×4) and radial (2×2) mobility maps."""
    u_t = tangential @ (load_vectors(lam, gamma) @ np.array([math.sin(theta), f_t, b]))
    u_r = radial @ (math.cos(theta) * np.array([1.0, lam**3 * gamma]))
    return np.array([u_r[0], u_t[0], u_r[1], u_t[1], u_t[2], u_t[3]])


def lab_velocity(radial: float, tangential: float, theta: float) -> tuple[float, float]:
    """(vx, vz) of a sphere from its components along e_r and e_θ (module docstring)."""
    c, s = math.cos(theta), math.sin(theta)
    return -radial * s + tangential * c, -radial * c - tangential * s
