"""Relative mobility of two sedimenting spheres, eqs. (2.13)–(2.17).

L and M are the relative mobilities along and normal to the line of centres (2.12):

    L = (x11a − 2(1−λ³γ)/(1+λ) x12a − λ²γ x22a)/(1 − λ²γ),            (2.13)
    M = (y11a − 2(1−λ³γ)/(1+λ) y12a − λ²γ y22a)/(1 − λ²γ).            (2.14)

Near contact (2.16)–(2.17), L = L1 ξ + O(ξ² ln ξ⁻¹) and M is a ratio of quadratics in
ln ξ⁻¹.  The constants are computed here from the near-contact resistance forms
(:func:`sedtrack.model.hydrodynamics.resistance.near_contact_forms`), not typed in:

* X block.  With a1 = 1 the 2×2 resistance is 6π(σ J + A) + O(ξ ln ξ), σ = g1/ξ + g2 ln ξ⁻¹,
  J = e eᵀ, e = (−1, 1) (the singular terms of X11A, X12A, X22A are one rank-one matrix
  because λ g_i(1/λ) = g_i(λ)), and A the constant parts.  By the rank-one inverse,
  e·u = eᵀA⁻¹F/(6π(1 + σ eᵀA⁻¹e)), so with the gravity forces F = 6π u1⁰ (1, λ³γ)
  and (2.12),  L1 = eᵀA⁻¹f / ((λ²γ − 1) g1 eᵀA⁻¹e),  f = (1, λ³γ).
* Y block.  The 4×4 resistance is ℓT + C + O(ξ ℓ), ℓ = ln ξ⁻¹, T of rank two, so M is a
  ratio of two quadratics in ℓ.  M is evaluated exactly (inverting ℓT + C) at several ℓ
  and M0, M1, M2, e1, e2 follow from the linear conditions
  M(ℓ)(ℓ² + e1 ℓ + e2) = M0 ℓ² + M1 ℓ + M2; the fit residual is returned as a check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .mobility import (
    invert_resistance,
    mobility_functions,
    validate_lam,
    validate_s,
)
from .resistance import RESISTANCE_NAMES, ResistanceFunctions, near_contact_forms
from .twin_multipole import DEFAULT_TERMS

#: The relative precision :func:`combine` keeps as λ²γ → 1: a result whose rounding error,
#: amplified by 1/(1 − λ²γ), could exceed it is refused.
COMBINE_RTOL = 1e-6


def settling_contrast(lam: float, gamma: float) -> float:
    """1 − λ²γ, the heavy sphere's Stokes velocity minus the light one's over the heavy
    one's (u2⁰/u1⁰ = λ²γ), to the precision of a double even when it is tiny (exact
    rational arithmetic then, so that no digit is lost to the subtraction)."""
    product = lam * lam * gamma
    if abs(1.0 - product) > 0.5:
        return 1.0 - product
    return float(1 - Fraction(lam) ** 2 * Fraction(gamma))


def validate_gamma(lam: float, gamma) -> float:
    """Density ratio γ = (ρ2−ρ)/(ρ1−ρ): finite with λ²γ < 1 (sphere 1 falls faster)."""
    try:
        value = float(gamma)
    except (TypeError, ValueError):
        raise ValueError(
            f"gamma must be a finite number with lam**2*gamma < 1, got {gamma!r}"
        ) from None
    if not math.isfinite(value) or settling_contrast(lam, value) <= 0.0:
        raise ValueError(
            f"gamma must be finite with lam**2*gamma < 1 (else sphere 2 falls "
            f"at least as fast: swap the spheres), got gamma={gamma!r}, "
            f"lam={lam!r}"
        )
    return value


def combine(lam: float, gamma: float, f11, f12, f22, name: str = "L"):
    """(f11 − 2(1−λ³γ)/(1+λ) f12 − λ²γ f22)/(1 − λ²γ): the form of (2.13) and (2.14).

    Evaluated as printed while 1 − λ²γ ≥ 1/2 (the division then at most doubles the
    rounding error).  Nearer λ²γ = 1 the O(1) terms of the numerator cancel, and it is
    evaluated as P + λ²γ (P + Q)/(1 − λ²γ), the same expression rearranged, with P =
    f11 − 2 f12/(1+λ) and Q = 2λ f12/(1+λ) − f22 (the relative velocity's responses to
    the two spheres' weights, each small near contact).  At λ = 1, P + Q = f11 − f22 = 0
    by the spheres' symmetry and is taken as exactly 0: the result is P for every γ.
    Otherwise the rounding error of P + Q, amplified by λ²γ/(1 − λ²γ), must stay below
    :data:`COMBINE_RTOL` of the result, else a ValueError naming ``name`` (λ near 1 with
    λ²γ near 1).
    """
    eps = settling_contrast(lam, gamma)
    if eps >= 0.5:
        return (f11 - 2.0 * (1.0 - lam**3 * gamma) / (1.0 + lam) * f12 - lam**2 * gamma * f22) / (
            1.0 - lam**2 * gamma
        )
    ratio = (1.0 - eps) / eps  # λ²γ/(1 − λ²γ)
    p = f11 - 2.0 * f12 / (1.0 + lam)
    if lam == 1.0:
        return p
    out = p + ratio * (p + (2.0 * lam * f12 / (1.0 + lam) - f22))
    error = abs(ratio) * 4.0 * np.finfo(float).eps * (np.abs(f11) + 2.0 * np.abs(f12) + np.abs(f22))
    if np.any(error > COMBINE_RTOL * np.abs(out)):
        worst = float(np.max(error / np.maximum(np.abs(out), np.finfo(float).tiny)))
        raise ValueError(
            f"{name} cannot be computed to {COMBINE_RTOL:g} at lam = {lam!r}, gamma = {gamma!r}: "
            f"1 - lam**2*gamma = {eps:.3g} divides the difference of the two spheres' "
            f"responses, which is lost in rounding there (estimated relative error "
            f"{worst:.2g}); the spheres settle at almost equal speeds. Give lam = 1 "
            "(where L and M do not depend on gamma) or gamma further from 1/lam**2"
        )
    return out


def relative_mobility(lam, gamma, s, terms: int = DEFAULT_TERMS):
    """Relative mobilities (L, M) of eqs. (2.13)–(2.14).

    Parameters
    ----------
    lam : float
        Size ratio λ = a2/a1, within :data:`~sedtrack.model.contact.params.LAM_RANGE`.
    gamma : float
        Reduced density ratio γ = (ρ2−ρ)/(ρ1−ρ), with λ²γ < 1.
    s : float or array_like
        Centre separation s = 2r/(a1+a2) > 2.

    Returns
    -------
    (L, M) : floats or arrays shaped like ``s``

    Raises
    ------
    ValueError
        λ outside the validated range (:func:`~sedtrack.model.hydrodynamics.mobility.
        validate_lam`), λ²γ ≥ 1, or λ²γ so near 1 that L or M would lose their precision
        (:func:`combine`).
    """
    lam = validate_lam(lam)
    gamma = validate_gamma(lam, gamma)
    f = mobility_functions(lam, s, terms)
    return (
        combine(lam, gamma, f.x11a, f.x12a, f.x22a, "L"),
        combine(lam, gamma, f.y11a, f.y12a, f.y22a, "M"),
    )


@dataclass(frozen=True)
class NearContactConstants:
    """Constants of the near-contact forms (2.16)–(2.17) for one (λ, γ).

    ``fit_residual`` is the largest relative misfit of the (2.17) form to the exact
    inversion of the near-contact resistance at the ℓ = ln ξ⁻¹ used for the fit (a check
    that T has rank two; it is at round-off level).
    """

    lam: float
    gamma: float
    L1: float
    M0: float
    M1: float
    M2: float
    e1: float
    e2: float
    fit_residual: float

    def L(self, xi):
        """Leading-order L = L1 ξ (2.16)."""
        return self.L1 * np.asarray(xi, dtype=float)

    def M(self, xi):
        """The form (2.17) at gaps ξ."""
        ell = -np.log(np.asarray(xi, dtype=float))
        return (self.M0 * ell**2 + self.M1 * ell + self.M2) / (ell**2 + self.e1 * ell + self.e2)


def _lubrication_y_mobility(lam: float, gamma: float, forms, ell: np.ndarray) -> np.ndarray:
    """M from the 4×4 near-contact resistance ℓT + C at ℓ."""
    values = {}
    for name in RESISTANCE_NAMES:
        if name.startswith("Y"):
            values[name] = forms[name].value(0.0, ell)
        else:  # decoupled X blocks, not used: any invertible values
            values[name] = np.zeros_like(ell) if "12" in name else np.ones_like(ell)
    mob = invert_resistance(lam, ResistanceFunctions(**values))
    return combine(lam, gamma, mob["y11a"], mob["y12a"], mob["y22a"])


def near_contact_constants(lam, gamma, terms: int = DEFAULT_TERMS) -> NearContactConstants:
    """L1, M0, M1, M2, e1, e2 of (2.16)–(2.17), computed from the resistance functions."""
    lam = validate_lam(lam)
    gamma = validate_gamma(lam, gamma)
    forms = near_contact_forms(lam, terms)
    p = 1.0 + lam
    g1 = forms["X11A"].amplitudes[0]
    # constant matrix A of R/6π = σJ + A: R11/6π = X11A, R12/6π = (p/2) X12A, R22/6π = λ X22A
    a12 = 0.5 * p * forms["X12A"].pref * forms["X12A"].constant
    a_mat = np.array([[forms["X11A"].constant, a12], [a12, lam * forms["X22A"].constant]])
    e = np.array([-1.0, 1.0])
    fvec = np.array([1.0, lam**3 * gamma])
    ainv_e = np.linalg.solve(a_mat, e)
    L1 = float(e @ np.linalg.solve(a_mat, fvec) / ((lam**2 * gamma - 1.0) * g1 * (e @ ainv_e)))
    # (2.17): exact M at ℓ spread over the near-contact range, linear solve, check
    ell = np.linspace(2.0, 40.0, 12)
    m = _lubrication_y_mobility(lam, gamma, forms, ell)
    design = np.column_stack([ell**2, ell, np.ones_like(ell), -ell * m, -m])
    (m0, m1, m2, e1, e2), *_ = np.linalg.lstsq(design, m * ell**2, rcond=None)
    fit = (m0 * ell**2 + m1 * ell + m2) / (ell**2 + e1 * ell + e2)
    residual = float(np.max(np.abs(fit / m - 1.0)))
    return NearContactConstants(
        lam, gamma, L1, float(m0), float(m1), float(m2), float(e1), float(e2), residual
    )


__all__ = [
    "NearContactConstants",
    "near_contact_constants",
    "relative_mobility",
    "validate_gamma",
    "validate_s",
]
