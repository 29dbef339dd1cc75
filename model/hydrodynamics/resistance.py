"""Two-sphere resistance functions at all separations (Jeffrey & Onishi 1984).

Normalisation (J&O eqs. 1.6–1.8): with d the unit vector from sphere 1 to sphere 2,

    F_α = μ Σ_β [A_αβ·U_β + B̃_αβ·Ω_β],    L_α = μ Σ_β [B_αβ·U_β + C_αβ·Ω_β],
    A_αβ = 3π(a_α + a_β) [X^A_αβ dd + Y^A_αβ (I − dd)],
    B_αβ = π(a_α + a_β)² Y^B_αβ ε·d,      C_αβ = π(a_α + a_β)³ [X^C_αβ dd + Y^C_αβ (I − dd)],

F, L the force and torque the spheres exert on the fluid.  Each function is a twin-
multipole series (:mod:`.twin_multipole`) summed with its lubrication singularity
subtracted (:mod:`.series`), and in the hard band, below ξ ≈ 22.5/K, its remainder from
the near-contact expansion matched to the converged series (:func:`.series.remainder_expansion`);
below ξ = ``XI_LUBRICATION`` the near-contact forms
g1/ξ + g2 ln ξ⁻¹ + A + g3 ξ ln ξ⁻¹ (J&O 3.17, 4.15, 5.5, 7.9) plus the O(ξ) term B ξ are
returned, with A and B taken from the same matched expansion
(:func:`.series.contact_value`).  The 22 and 21 functions follow from the exchange
relations X^A_22(λ) = X^A_11(1/λ), Y^B_22(λ) = −Y^B_11(1/λ),
Y^B_21(λ) = −Y^B_12(1/λ), … (J&O eq. 1.9).

Rotation about the line of centres (X^C) has, besides its series, an exact solution in
bispherical coordinates (Jeffery 1915), summed by :func:`axial_rotation_exact` and used
for s < ``SUBTRACT_BELOW`` (where the series converge slowly near contact); its X^C
near-contact constants are taken from that sum at ξ = ``XI_LUBRICATION``.

The transverse functions (Y^A, Y^B, Y^C) are taken from the exact bispherical solution
(:mod:`sedtrack.model.bispherical_transverse`, tabulated per λ in :mod:`.transverse`) on
ξ_lo ≤ ξ < ``XI_TOP`` = 0.1, where the series converge slowly away from λ = 1
(reports/accuracy/hydrodynamics.md compares the two per function), and below ξ_lo from
their near-contact forms extended to ξ³ terms and fitted to that solution
(:data:`FORM_ORDER`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from ..bispherical_transverse import TRANSVERSE_NAMES
from .lubrication import amplitudes
from .series import (
    SUBTRACT_BELOW,
    RemainderExpansion,
    contact_value,
    match_weight,
    pole_basis,
    remainder_expansion,
    series_value,
)
from .transverse import XI_TOP, transverse_table
from .twin_multipole import (
    DEFAULT_TERMS,
    clear_cache,
    twin_multipole_coefficients,
)

#: Below this gap ξ = s − 2 the lubrication forms replace the series.
XI_LUBRICATION = 1e-6

#: The functions of the exact axial-rotation solution, in the order it returns them.
AXIAL_NAMES = ("X11C", "X12C", "X22C")
#: Terms of the bispherical sums are summed directly while their argument is below this;
#: the rest is summed in closed form (csch³ t = 8 Σ_k C(k+2, 2) e^(−(2k+3)t), k < 6:
#: the first neglected term is below 1e-16 of the first kept one for t ≥ 4).
_DIRECT_BELOW = 4.0
_TAIL_ORDERS = 6
_CHUNK = 256


def _csch_cubed_sum(first: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Σ_(n≥0) csch³(first + n·step) for arrays of first > 0, step > 0 (one per point)."""
    count = np.ceil(np.maximum(_DIRECT_BELOW - first, 0.0) / step).astype(int) + 1
    order = np.argsort(count)
    out = np.empty_like(first)
    for lo in range(0, first.size, _CHUNK):
        idx = order[lo : lo + _CHUNK]
        n = np.arange(count[idx].max())[None, :]
        arg = first[idx, None] + n * step[idx, None]
        terms = np.where(n < count[idx, None], np.sinh(np.minimum(arg, 700.0)) ** -3.0, 0.0)
        out[idx] = terms.sum(axis=1)
    start = first + count * step  # the closed-form tail starts at n = count
    k = np.arange(_TAIL_ORDERS)[:, None]
    rate = 2.0 * k + 3.0
    out += 8.0 * np.sum(
        (k + 1.0) * (k + 2.0) / 2.0 * np.exp(-rate * start) / -np.expm1(-rate * step), axis=0
    )
    return out


def axial_rotation_exact(lam: float, xi: np.ndarray) -> tuple[np.ndarray, ...]:
    """X11C, X12C, X22C from the exact bispherical solution (Jeffery 1915), any ξ > 0.

    With the spheres the coordinate surfaces η = α and η = −β (c = a1 sinh α = a2 sinh β,
    a1 = 1, a2 = λ, centre distance r = (1+λ)(1 + ξ/2)), the torques are

        X11C = sinh³α Σ_(n≥0) csch³(nA + α),   X22C = sinh³β Σ_(n≥0) csch³(nA + β),
        X12C = −8 c³/(1+λ)³ Σ_(n≥0) csch³((n+1)A),   A = α + β,

    whose ξ → 0 limits are the contact values λ³ζ(3, λ/(1+λ))/(1+λ)³ and
    −8λ³ζ(3)/(1+λ)⁶ of Jeffrey & Onishi (1984).  c is formed from ξ without
    cancellation: c² = (r² − (1+λ)²)(r² − (1−λ)²)/(4r²), r² − (1+λ)² = (1+λ)²ξ(1 + ξ/4).
    """
    xi = np.asarray(xi, dtype=float)
    p = 1.0 + lam
    r = p * (1.0 + 0.5 * xi)
    c = np.sqrt(p * p * xi * (1.0 + 0.25 * xi) * (r * r - (1.0 - lam) ** 2)) / (2.0 * r)
    alpha, beta = np.arcsinh(c), np.arcsinh(c / lam)
    step = alpha + beta
    x11 = np.sinh(alpha) ** 3 * _csch_cubed_sum(alpha, step)
    x22 = np.sinh(beta) ** 3 * _csch_cubed_sum(beta, step)
    x12 = -8.0 * (c / p) ** 3 * _csch_cubed_sum(step, step)
    return x11, x12, x22


@dataclass(frozen=True)
class XAPole:
    """The ξ⁻¹ structure of the X^A block, kept apart so it can be inverted stably.

    X11A = g1 b1_even + q11,  −(1+λ)/2 X12A = g1 b1_odd + q12,  λ X22A = g1 b1_even + q22,
    and b1_diff = b1_even² − b1_odd², formed exactly (1/(1−x²) for the series, 0 for the
    lubrication forms), so that det/(6π)² = g1² b1_diff + g1(b1_even(q11 + q22) −
    2 b1_odd q12) + q11 q22 − q12² has no cancellation of the (g1/ξ)² terms.
    """

    g1: float
    b1_even: np.ndarray
    b1_odd: np.ndarray
    b1_diff: np.ndarray
    q11: np.ndarray
    q12: np.ndarray
    q22: np.ndarray


@dataclass(frozen=True)
class ResistanceFunctions:
    """The sixteen independent resistance functions (X^A_21 = X^A_12, Y^C_21 = Y^C_12, …).

    ``pole`` (optional) carries the X^A singular structure for a stable inversion.
    """

    X11A: np.ndarray
    X12A: np.ndarray
    X22A: np.ndarray
    Y11A: np.ndarray
    Y12A: np.ndarray
    Y22A: np.ndarray
    Y11B: np.ndarray
    Y12B: np.ndarray
    Y21B: np.ndarray
    Y22B: np.ndarray
    X11C: np.ndarray
    X12C: np.ndarray
    X22C: np.ndarray
    Y11C: np.ndarray
    Y12C: np.ndarray
    Y22C: np.ndarray
    pole: XAPole | None = None


def _table(lam: float) -> dict[str, tuple[float, str, bool, int, tuple]]:
    """name → (prefactor, coefficient family, at 1/λ?, parity, amplitudes)."""
    a = amplitudes(lam)
    b = amplitudes(1.0 / lam)
    inv = 1.0 / lam
    return {
        "X11A": (1.0, "xa", False, 0, a.xa),
        "X12A": (-2.0 / (1.0 + lam), "xa", False, 1, a.xa),
        "X22A": (1.0, "xa", True, 0, b.xa),
        "Y11A": (1.0, "ya", False, 0, a.ya),
        "Y12A": (-2.0 / (1.0 + lam), "ya", False, 1, a.ya),
        "Y22A": (1.0, "ya", True, 0, b.ya),
        "Y11B": (1.0, "yb", False, 1, a.yb),
        "Y12B": (-4.0 / (1.0 + lam) ** 2, "yb", False, 0, a.yb),
        "Y21B": (4.0 / (1.0 + inv) ** 2, "yb", True, 0, b.yb),
        "Y22B": (-1.0, "yb", True, 1, b.yb),
        "X11C": (1.0, "xc11", False, 0, a.xc11),
        "X12C": (1.0, "xc21", False, 1, a.xc21),
        "X22C": (1.0, "xc11", True, 0, b.xc11),
        "Y11C": (1.0, "yc", False, 0, a.yc_even),
        "Y12C": (8.0 / (1.0 + lam) ** 3, "yc", False, 1, a.yc_odd),
        "Y22C": (1.0, "yc", True, 0, b.yc_even),
    }


@lru_cache(maxsize=64)
def remainder_expansions(lam: float, terms: int = DEFAULT_TERMS) -> dict[str, RemainderExpansion]:
    """Matched near-contact expansion of every resistance series (cached per λ, K)."""
    coeffs = twin_multipole_coefficients(float(lam), terms)
    weight = match_weight(float(lam), terms)
    out = {}
    for name, (_, family, at_inv, parity, amps) in _table(float(lam)).items():
        fam = getattr(coeffs, family)
        out[name] = remainder_expansion(fam.inv if at_inv else fam.lam, parity, amps, weight)
    return out


def clear_caches() -> None:
    """Forget cached coefficients and matched expansions (for timing a cold build)."""
    clear_cache()
    remainder_expansions.cache_clear()


def _series_inputs(lam: float, terms: int, matched: bool):
    """name → (pref, coefficients, parity, amplitudes, expansion or None)."""
    coeffs = twin_multipole_coefficients(float(lam), terms)
    expansions = remainder_expansions(float(lam), terms) if matched else {}
    out = {}
    for name, (pref, family, at_inv, parity, amps) in _table(float(lam)).items():
        fam = getattr(coeffs, family)
        out[name] = (pref, fam.inv if at_inv else fam.lam, parity, amps, expansions.get(name))
    return out


@dataclass(frozen=True)
class NearContactForm:
    """pref·(h1/ξ + h2 ln ξ⁻¹ + A + h3 ξ ln ξ⁻¹ + Bξ + Σ_k≥2 (c_k ξ^k ln ξ⁻¹ + d_k ξ^k)).

    ``higher`` holds (c2, d2, c3, d3, …), empty for the X functions (whose form is used
    below ξ = 1e-6 only, with error O(ξ² ln ξ⁻¹)); the Y forms carry them up to
    ξ³ because they are used below ξ_lo ~ 1e-3 (:data:`FORM_ORDER`).
    """

    pref: float
    amplitudes: tuple[float, float, float]
    constant: float
    linear: float
    higher: tuple[float, ...] = ()

    def value(self, inv_xi, log_inv_xi, xi_log_inv_xi=0.0, xi=0.0):
        """The leading terms with 1/ξ, ln ξ⁻¹, ξ ln ξ⁻¹ and ξ given separately (they may be
        free, as in the ℓ-forms of :mod:`.relative`); ``higher`` is left out."""
        h1, h2, h3 = self.amplitudes
        return self.pref * (
            h1 * inv_xi + h2 * log_inv_xi + self.constant + h3 * xi_log_inv_xi + self.linear * xi
        )

    def at(self, xi: np.ndarray) -> np.ndarray:
        """The whole form at gaps ``xi``."""
        log_inv = -np.log(xi)
        out = self.value(1.0 / xi, log_inv, xi * log_inv, xi)
        for k, (c, d) in enumerate(zip(self.higher[::2], self.higher[1::2], strict=True), start=2):
            out = out + self.pref * xi**k * (c * log_inv + d)
        return out


#: The Y forms: highest power of ξ fitted, the order with the smallest error against
#: direct exact solutions closer to contact than ξ_lo where the form is least accurate
#: (λ away from 1; reports/numerics/choices.md, "Near-contact form of the Y
#: functions").
FORM_ORDER = 3
#: They are fitted on [ξ_lo, FORM_WINDOW·ξ_lo] at FORM_POINTS geometric points.
FORM_WINDOW = 4.0
FORM_POINTS = 12


def _fit_transverse_form(
    form: NearContactForm, xi: np.ndarray, exact: np.ndarray
) -> NearContactForm:
    """A, B, c_k, d_k of one Y form by least squares on exact values (scaled by ξ_lo)."""
    h1, h2, h3 = form.amplitudes
    log_inv = -np.log(xi)
    known = h1 / xi + h2 * log_inv + h3 * xi * log_inv
    scale = xi[0]
    t = xi / scale
    columns = [np.ones_like(t), t]
    for k in range(2, FORM_ORDER + 1):
        columns += [t**k * log_inv, t**k]
    coef, *_ = np.linalg.lstsq(np.stack(columns, axis=1), exact / form.pref - known, rcond=None)
    powers = np.array([0, 1] + [k for k in range(2, FORM_ORDER + 1) for _ in (0, 1)])
    coef = coef / scale**powers
    return NearContactForm(
        form.pref,
        form.amplitudes,
        float(coef[0]),
        float(coef[1]),
        tuple(float(c) for c in coef[2:]),
    )


def near_contact_forms(
    lam: float, terms: int = DEFAULT_TERMS, matched: bool = True, exact_transverse: bool = True
) -> dict[str, NearContactForm]:
    """Near-contact forms of all resistance functions (J&O 3.17, 4.15, 5.5, 7.9).

    The amplitudes h1, h2, h3 are the lubrication ones (:mod:`.lubrication`); A and B come
    from the matched series (X^A), the exact axial-rotation sum (X^C) and, with
    ``exact_transverse``, a fit to the exact transverse solution (Y).  ``matched=False``
    takes them from the truncated sums instead and ``exact_transverse=False`` keeps the
    series' Y constants (both for the convergence study only).
    """
    out = {}
    for name, (pref, c, parity, amps, expansion) in _series_inputs(lam, terms, matched).items():
        const, linear = contact_value(c, parity, amps, expansion)
        out[name] = NearContactForm(pref, amps, const, linear)
    # X^C: constant and linear term matched to the exact sum at ξ0 and 2ξ0 (h1 = h2 = 0);
    # the neglected O(ξ² ln ξ⁻¹) terms make them good to ~ξ0² ln ξ0⁻¹ and ~ξ0 ln ξ0⁻¹.
    xi0 = np.array([XI_LUBRICATION, 2.0 * XI_LUBRICATION])
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(float(lam), xi0), strict=True):
        form = out[name]
        rest = exact / form.pref - form.amplitudes[2] * xi0 * -np.log(xi0)
        linear = (rest[1] - rest[0]) / (xi0[1] - xi0[0])
        out[name] = NearContactForm(
            form.pref, form.amplitudes, float(rest[0] - linear * xi0[0]), float(linear)
        )
    if not exact_transverse:
        return out
    # Y: fitted to the exact solution just above ξ_lo (:mod:`.transverse`).
    table = transverse_table(float(lam))
    xi_fit = np.geomspace(table.xi_lo, FORM_WINDOW * table.xi_lo, FORM_POINTS)
    exact = table.values(xi_fit)
    for name in TRANSVERSE_NAMES:
        out[name] = _fit_transverse_form(out[name], xi_fit, exact[name])
    return out


def _value(pref, c, parity, amps, expansion, s, xi, lub, form, elsewhere) -> np.ndarray:
    """One resistance function: its near-contact form where ``lub``, the series where
    neither ``lub`` nor ``elsewhere`` (points the caller fills from another method)."""
    val = np.empty_like(s)
    series = ~(lub | elsewhere)
    if np.any(series):
        val[series] = pref * series_value(c, parity, amps, s[series], expansion=expansion)
    if np.any(lub):
        val[lub] = form.at(xi[lub])
    return val


def resistance_functions(
    lam: float, s, terms: int = DEFAULT_TERMS, matched: bool = True, exact_transverse: bool = True
) -> ResistanceFunctions:
    """All resistance functions at size ratio ``lam`` and separations ``s`` (array, s > 2).

    Inputs are assumed validated (see :func:`sedtrack.model.hydrodynamics.mobility_functions`).
    Per function and gap ξ = s − 2:

    * X^A: series (matched near-contact expansion below ξ = 22.5/K), near-contact form
      below ``XI_LUBRICATION``;
    * X^C: exact bispherical sum for ξ < 2, near-contact form below ``XI_LUBRICATION``;
    * Y: series for ξ ≥ ``XI_TOP``, the exact transverse solution (interpolated,
      :mod:`.transverse`) on [ξ_lo, XI_TOP), the near-contact form fitted to it below ξ_lo.

    ``matched=False`` sums the truncated series down to ξ = XI_LUBRICATION instead of
    using the matched near-contact expansion, ``exact_transverse=False`` uses the series
    for Y as for X^A (both for the convergence study only).
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    xi = s - 2.0
    lub = xi < XI_LUBRICATION
    none = band = np.zeros_like(lub)
    y_lub = lub
    if exact_transverse and np.any(xi < XI_TOP):  # the table only where it is used
        table = transverse_table(float(lam))
        y_lub = xi < table.xi_lo
        band = ~y_lub & (xi < XI_TOP)
    forms = near_contact_forms(lam, terms, matched, exact_transverse) if np.any(lub | y_lub) else {}
    out = {}
    regular = {}
    for name, (pref, c, parity, amps, expansion) in _series_inputs(lam, terms, matched).items():
        near, other = (y_lub, band) if name in TRANSVERSE_NAMES else (lub, none)
        out[name] = _value(pref, c, parity, amps, expansion, s, xi, near, forms.get(name), other)
        if name.endswith("A") and name.startswith("X"):  # without the ξ⁻¹ part, for XAPole
            reg = np.empty_like(s)
            if np.any(~lub):
                reg[~lub] = series_value(
                    c, parity, amps, s[~lub], without_pole=True, expansion=expansion
                )
            if np.any(lub):
                x = xi[lub]
                reg[lub] = forms[name].value(0.0, -np.log(x), -x * np.log(x), x) / pref
            regular[name] = reg
    if np.any(band):
        for name, exact in table.values(xi[band]).items():
            out[name][band] = exact
    axial = np.flatnonzero(~lub & (s < SUBTRACT_BELOW))
    if axial.size:
        for name, exact in zip(
            AXIAL_NAMES, axial_rotation_exact(float(lam), xi[axial]), strict=True
        ):
            out[name][axial] = exact
    g1 = amplitudes(float(lam)).xa[0]
    b1e = np.empty_like(s)
    b1o = np.empty_like(s)
    b1e[~lub] = pole_basis(s[~lub], 0)
    b1o[~lub] = pole_basis(s[~lub], 1)
    b1e[lub] = b1o[lub] = 1.0 / xi[lub]
    pole = XAPole(
        g1,
        b1e,
        b1o,
        np.where(lub, 0.0, b1e),
        regular["X11A"],
        regular["X12A"],
        lam * regular["X22A"],
    )
    return ResistanceFunctions(**out, pole=pole)


RESISTANCE_NAMES = tuple(f.name for f in fields(ResistanceFunctions) if f.name != "pole")
