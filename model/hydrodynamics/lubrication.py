"""Near-contact (lubrication) amplitudes of the resistance functions.

The coefficients g_i(λ) of ξ⁻¹, ln ξ⁻¹ and ξ ln ξ⁻¹ in the resistance functions are those
of Jeffrey & Onishi (1984): X^A eqs. (3.19), Y^A (4.16), Y^B (5.6), Y^C (7.10), with the
corrections of Townsend (2018, arXiv:1802.08226, eqs. 10–12, 30).  The ξ ln ξ⁻¹ amplitude
of X^C is that of the near-contact forms of Jeffrey & Onishi as corrected by Townsend
(2018, eqs. 26–27), −λ²/(4(1+λ)) for X11C; that of X21C
follows from the equal and opposite gap torque, so it is −8/(1+λ)³ times it.

Each amplitude triple (h1, h2, h3) belongs to one *series* (see :mod:`.series`): the
even or odd part of one recurrence output.  The tests check every triple against the
large-m behaviour of the computed coefficients, which is an independent check of both.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Amplitudes:
    """(h1, h2, h3) of every series for one λ; ``*_inv`` are the same at 1/λ."""

    xa: tuple[float, float, float]
    ya: tuple[float, float, float]
    yb: tuple[float, float, float]
    yc_even: tuple[float, float, float]
    yc_odd: tuple[float, float, float]
    xc11: tuple[float, float, float]
    xc21: tuple[float, float, float]


def amplitudes(lam: float) -> Amplitudes:
    """Lubrication amplitudes of all series for size ratio ``lam`` (J&O 1984, Townsend 2018)."""
    t = float(lam)
    p3 = (1.0 + t) ** 3
    p2 = (1.0 + t) ** 2
    p1 = 1.0 + t
    xa = (
        2.0 * t**2 / p3,
        t * (1.0 + 7.0 * t + t**2) / (5.0 * p3),
        (1.0 + 18.0 * t - 29.0 * t**2 + 18.0 * t**3 + t**4) / (42.0 * p3),
    )
    ya = (
        0.0,
        4.0 * t * (2.0 + t + 2.0 * t**2) / (15.0 * p3),
        2.0 * (16.0 - 45.0 * t + 58.0 * t**2 - 45.0 * t**3 + 16.0 * t**4) / (375.0 * p3),
    )
    yb = (
        0.0,
        -t * (4.0 + t) / (5.0 * p2),
        -(32.0 - 33.0 * t + 83.0 * t**2 + 43.0 * t**3) / (250.0 * p2),
    )
    yc_even = (0.0, 2.0 * t / (5.0 * p1), (8.0 + 6.0 * t + 33.0 * t**2) / (125.0 * p1))
    yc_odd = (0.0, t**2 / (10.0 * p1), t * (43.0 - 24.0 * t + 43.0 * t**2) / (500.0 * p1))
    h11 = -(t**2) / (4.0 * p1)
    xc11 = (0.0, 0.0, h11)
    xc21 = (0.0, 0.0, -8.0 * h11 / p3)
    return Amplitudes(xa, ya, yb, yc_even, yc_odd, xc11, xc21)
