"""A sphere near a plane wall: exact normal resistance, near-wall and far-field forms.

Lengths are in units of the sphere radius a.  Two distances are used, with exact
conversions :func:`gap_from_height` and :func:`height_from_gap`:

* ``gap`` δ/a — the clearance between the sphere surface and the wall (nominal surfaces;
  this is the paper's δ in eq. (3.1));
* ``height`` l/a = 1 + δ/a — the distance of the centre from the wall.

The exact functions take the gap, because every use near contact needs it to full relative
precision (l = 1 + δ would round δ away below 1e-16).

Contents
--------
* :func:`normal_drag_factor` — Brenner (1961): the drag F = 6πμaU·f on a sphere moving
  normal to the wall, from the bispherical series (α = arccosh(l/a))

      f = (4/3) sinh α Σ_{n≥1} n(n+1)/((2n−1)(2n+3))
            · [(2 sinh((2n+1)α) + (2n+1) sinh 2α) / (4 sinh²((n+½)α) − (2n+1)² sinh²α) − 1],

  summed with the cancellation-free terms of :mod:`sedtrack.model.bispherical_axisymmetric`.
  :func:`normal_mobility` is 1/f.
* :func:`normal_lubrication` — the small-gap form of Cox & Brenner (1967),
  f ≈ a/δ + (1/5) ln(a/δ) + 0.971; the tests extract the constant from Brenner's series
  (0.97128…) rather than trusting it.
* :func:`near_wall_resistance` and :func:`near_wall_mobility` — Goldman, Cox & Brenner
  (1967) lubrication forms for translation parallel to the wall and rotation about an axis
  parallel to it (their eqs. (2.65) and (3.13)), and the torque-free / force-free
  mobilities obtained by inverting that 2×2 resistance.
* :func:`normal_far_field_mobility`, :func:`parallel_far_field_mobility`,
  :func:`rotation_far_field_mobility` — method-of-reflections expansions in a/l (Lorentz
  1907, Faxén 1923; as collected by Happel & Brenner 1965, Faucheux & Libchaber 1994 and
  Swan & Brady 2007).

Validation of the arguments: every function raises ``ValueError`` naming its argument if
a value is not finite or not in range (gap > 0, height > 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .bispherical_axisymmetric import RTOL, bispherical_sums
from .bispherical_axisymmetric import alpha_from_gap as _alpha

#: Cox & Brenner (1967): constant of the small-gap expansion of Brenner's factor,
#: f = a/δ + (1/5) ln(a/δ) + LUBRICATION_CONSTANT + O(δ ln δ).
LUBRICATION_CONSTANT = 0.971

# Goldman, Cox & Brenner (1967) near-wall constants, eqs. (2.65) (translation) and (3.13)
# (rotation).  Signs as positive resistances; see near_wall_resistance.
_GCB_TRANSLATION_FORCE = (8.0 / 15.0, 0.9588)  # F / (6πμaU)     = −(8/15) ln ε + 0.9588
_GCB_TRANSLATION_TORQUE = (1.0 / 10.0, 0.1895)  # T / (8πμa²U)    = −(1/10) ln ε − 0.1895
_GCB_ROTATION_FORCE = (2.0 / 15.0, 0.2526)  # F / (6πμa²Ω)    = −(2/15) ln ε − 0.2526
_GCB_ROTATION_TORQUE = (2.0 / 5.0, 0.3817)  # T / (8πμa³Ω)    = −(2/5) ln ε + 0.3817


def _as_array(name: str, value, lower: float) -> np.ndarray:
    """``value`` as a float array, every element finite and > ``lower``, else ValueError."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= lower):
        raise ValueError(f"{name} must be finite and > {lower:g}, got {value!r}")
    return arr


def _like(value, out: np.ndarray):
    """Return a float for scalar input, else the array."""
    return float(out) if np.ndim(value) == 0 else out


def gap_from_height(height):
    """δ/a = l/a − 1 from the centre height l/a > 1."""
    h = _as_array("height", height, 1.0)
    return _like(height, h - 1.0)


def height_from_gap(gap):
    """l/a = 1 + δ/a from the gap δ/a > 0."""
    g = _as_array("gap", gap, 0.0)
    return _like(gap, 1.0 + g)


def alpha_from_gap(gap):
    """Bispherical coordinate of the sphere, α = arccosh(1 + δ/a), accurate for tiny δ."""
    return _like(gap, np.asarray(_alpha(_as_array("gap", gap, 0.0))))


def normal_drag_factor(gap, rtol: float = RTOL, n_terms: int | None = None):
    """Brenner's (1961) exact drag factor f = F/(6πμaU) for motion normal to the wall.

    Parameters
    ----------
    gap : float or array_like
        Clearance over radius, δ/a > 0 (for a centre height l/a use
        ``gap_from_height(l)``).
    rtol : float
        Relative tolerance of the series sum.
    n_terms : int, optional
        Sum exactly this many terms (convergence studies).

    Returns
    -------
    float or ndarray
        f ≥ 1; f → a/δ as δ → 0 and f → 1 + (9/8)(a/l) as l → ∞.
    """
    g = _as_array("gap", gap, 0.0)
    if not (math.isfinite(rtol) and rtol > 0.0):
        raise ValueError(f"rtol must be finite and > 0, got {rtol!r}")
    alpha = np.asarray(_alpha(g))
    out = np.empty_like(alpha)
    for i, a in np.ndenumerate(alpha):
        out[i] = 4.0 / 3.0 * math.sinh(a) * bispherical_sums(float(a), rtol, n_terms)[1]
    return _like(gap, out)


def normal_mobility(gap, rtol: float = RTOL):
    """U/U0 = 1/f for a sphere moving normal to the wall under a fixed force (Brenner 1961)."""
    return 1.0 / normal_drag_factor(gap, rtol)


def normal_lubrication(gap, order: int = 2):
    """Small-gap form of Brenner's factor (Cox & Brenner 1967).

    ``order`` 0: a/δ (Reynolds lubrication, used by the paper's eq. (3.1));
    1: + (1/5) ln(a/δ); 2: + 0.971.  Error O(δ ln δ) at order 2.
    """
    g = _as_array("gap", gap, 0.0)
    if order not in (0, 1, 2):
        raise ValueError(f"order must be 0, 1 or 2, got {order!r}")
    out = 1.0 / g
    if order >= 1:
        out = out + 0.2 * np.log(1.0 / g)
    if order >= 2:
        out = out + LUBRICATION_CONSTANT
    return _like(gap, out)


@dataclass(frozen=True)
class NearWallResistance:
    """Goldman, Cox & Brenner (1967) resistances for motion parallel to a wall, gap δ ≪ a.

    With U the translation velocity parallel to the wall and Ω the rotation about the axis
    parallel to the wall and normal to U, counted positive in the *rolling* sense (the
    surface next to the wall moving backwards), the hydrodynamic force and torque are

        F = −6πμa (f_t U − a c_F Ω),      T = −8πμa² (−c_T U + a t_r Ω),

    all four coefficients positive for small gaps.  Reciprocity requires 6 c_F = 8 c_T
    (the published constants satisfy it to their rounding).
    """

    f_t: np.ndarray  #: translation force, (8/15) ln(a/δ) + 0.9588
    c_T: np.ndarray  #: torque from translation, (1/10) ln(a/δ) − 0.1895
    c_F: np.ndarray  #: force from rotation, (2/15) ln(a/δ) − 0.2526
    t_r: np.ndarray  #: rotation torque, (2/5) ln(a/δ) + 0.3817


def near_wall_resistance(gap) -> NearWallResistance:
    """Near-wall resistance coefficients (Goldman, Cox & Brenner 1967, eqs. 2.65, 3.13).

    Asymptotic as δ/a → 0 with error O(δ ln δ); use for δ/a ≲ 1e-2.
    """
    g = _as_array("gap", gap, 0.0)
    lg = np.log(1.0 / g)

    def coef(pair: tuple[float, float], sign: float):
        return _like(gap, pair[0] * lg + sign * pair[1])

    return NearWallResistance(
        f_t=coef(_GCB_TRANSLATION_FORCE, +1.0),
        c_T=coef(_GCB_TRANSLATION_TORQUE, -1.0),
        c_F=coef(_GCB_ROTATION_FORCE, -1.0),
        t_r=coef(_GCB_ROTATION_TORQUE, +1.0),
    )


@dataclass(frozen=True)
class NearWallMobility:
    """Mobilities near a wall in the Jeffrey & Onishi normalisation (eqs. 2.2–2.5).

    ``translation``: U/(F/6πμa) under a force parallel to the wall, torque-free (the wall
    limit of y11a).  ``rotation``: Ω/(T/8πμa³) under a torque about a parallel axis,
    force-free (the wall limit of y11c).  ``coupling``: Ω/(F/4πμa²) under a force,
    torque-free, in the rolling sense (the magnitude of the wall limit of y11b).
    """

    translation: np.ndarray
    rotation: np.ndarray
    coupling: np.ndarray


def near_wall_mobility(gap) -> NearWallMobility:
    """Invert the Goldman–Cox–Brenner resistance for the torque-free and force-free motions."""
    r = near_wall_resistance(gap)
    f_t, c_t, c_f, t_r = (np.asarray(v) for v in (r.f_t, r.c_T, r.c_F, r.t_r))
    translation = 1.0 / (f_t - c_f * c_t / t_r)
    rotation = 1.0 / (t_r - c_t * c_f / f_t)
    coupling = (4.0 / 6.0) * (c_t / t_r) * translation
    return NearWallMobility(
        translation=_like(gap, translation),
        rotation=_like(gap, rotation),
        coupling=_like(gap, coupling),
    )


def normal_far_field_mobility(height):
    """1 − (9/8)(a/l) + (1/2)(a/l)³: normal mobility by reflections (Lorentz 1907).

    Error O((a/l)⁴); the tests measure the next coefficient from Brenner's series.
    """
    x = 1.0 / _as_array("height", height, 1.0)
    return _like(height, 1.0 - 9.0 / 8.0 * x + 0.5 * x**3)


def parallel_far_field_mobility(height):
    """1 − (9/16)(a/l) + (1/8)(a/l)³ − (45/256)(a/l)⁴ − (1/16)(a/l)⁵ (Faxén 1923).

    Translation parallel to the wall, torque-free; error O((a/l)⁶).
    """
    x = 1.0 / _as_array("height", height, 1.0)
    return _like(height, 1.0 - 9.0 / 16.0 * x + x**3 / 8.0 - 45.0 / 256.0 * x**4 - x**5 / 16.0)


def rotation_far_field_mobility(height):
    """1 − (5/16)(a/l)³: rotation about an axis parallel to the wall, force-free.

    Leading wall correction by reflections (Swan & Brady 2007, their self-mobility at
    Rotne–Prager–Blake level); error O((a/l)⁵) or smaller.
    """
    x = 1.0 / _as_array("height", height, 1.0)
    return _like(height, 1.0 - 5.0 / 16.0 * x**3)
