"""Summation of a twin-multipole series with its near-contact singularity subtracted.

A resistance series Σ_m c_m x^m (x = 2/s, m of one parity) is singular at contact, x = 1.
Jeffrey & Onishi (1984, eqs. 3.17, 4.15, 5.6, 7.9) subtract, coefficient by coefficient,
three functions whose Taylor coefficients are known in closed form and which carry the
singular behaviour ξ⁻¹, ln ξ⁻¹ and ξ ln ξ⁻¹ with the lubrication amplitudes h1, h2, h3:

    c_m = h1 + h2 (2/m) − h3 (4/(m(m+2))) + r_m,

so that  Σ c_m x^m = h1 B1(x) + h2 B2(x) + h3 B3(x) + Σ r_m x^m  exactly, with

    even m:  B1 = 1/(1−x²),   B2 = −ln(1−x²),          B3 = −(1−x²) ln(1−x²)/x² − 1,
    odd m:   B1 = x/(1−x²),   B2 = ln((1+x)/(1−x)),    B3 = (1−x²) ln((1+x)/(1−x))/x² − 2/x.

Near contact 1/(1−x²) ≈ 1/ξ, −ln(1−x²) ≈ ln ξ⁻¹ and B3 ≈ ξ ln ξ⁻¹ − 1.  The remainder
coefficients r_m fall off like m⁻³, so the subtracted form converges at contact; it is
used for s < ``SUBTRACT_BELOW``, where it matters, and the plain series elsewhere (both
are exact; their agreement at the switch is tested).  All of 1 − x, 1 + x, 1 − x² are
formed from ξ = s − 2 without cancellation.

Matched near-contact expansion (the hard band).  Truncated at x^K the remainder sum
R_K(ξ) = Σ_(m≤K) r_m x^m is exact to round-off only where x^K is negligible, ξ ≳ 20/K;
closer to contact its error falls like K⁻² only.  The r_m are not a smooth series in 1/m
that a tail could extrapolate: besides the rational-in-m part of the ξ^k ln ξ terms they
carry a slowly oscillating part ∝ exp(κ m^(1/3)) (complex κ, the same for every
function of one λ), the coefficient image of an exponentially small term
exp(−C/√ξ) of the function, invisible for ξ ≲ 0.1 but dominating r_m for m ≲ 10³.
Instead the lubrication structure is used in function space: the remainder is

    R(ξ) = Σ_(k=0..N) a_k ξ^k + ln ξ · Σ_(k=2..N) d_k ξ^k   (+ exp-small),

(the ξ⁻¹, ln ξ⁻¹, ξ ln ξ⁻¹ terms are in the B_i), and its 2N coefficients are fitted by
least squares to the converged R_K on the window ``MATCH_WINDOW`` (in units of 1/K: for
K = 450, 0.05 ≤ ξ ≤ 0.1), where both the truncation error (~x^K) and the exponentially
small term are negligible.  Below the window the fitted expansion replaces R_K; it
reproduces R_K on the window, so the hand-over is continuous (reports/hydrodynamics.md,
"Hand-over bands").  The
expansion needs the window to be a thin gap for both spheres, so it is weighted out for
extreme size ratios (:func:`match_weight`).  Its error against the exact solutions and
against the truncated sums, per K and λ, is in reports/accuracy/hydrodynamics.md ("series
terms K against error and time"); it falls faster with K than the truncated sum's K⁻².
The price is sensitivity to round-off: the extrapolation to ξ → 0 amplifies errors of
the window data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Use the singular-subtracted form for s below this value (x = 2/s above 1/2).
SUBTRACT_BELOW = 4.0
#: Window of the matched near-contact expansion, ξ from MATCH_WINDOW[0]/K to [1]/K: at
#: its lower end x^K ≈ e^(−11), so the truncated sum is converged there; its upper end
#: keeps the exp(−C/√ξ) term small.  Chosen by the study in
#: reports/numerics/choices.md ("Matched near-contact expansion").
MATCH_WINDOW = (22.5, 45.0)
#: Highest power N of ξ in the expansion (2N fitted coefficients): higher orders fit the
#: window as well but extrapolate worse, the expansion being asymptotic
#: (reports/numerics/choices.md, "Matched near-contact expansion").
EXPANSION_ORDER = 4
#: Least-squares points in the window (geometric spacing).
_MATCH_POINTS = 40


def basis_coefficients(terms: int, parity: int) -> np.ndarray:
    """Taylor coefficients b_im of B1, B2, B3 (rows) for m = 0 … terms of one parity."""
    m = np.arange(terms + 1, dtype=float)
    on = (np.arange(terms + 1) % 2) == parity
    b = np.zeros((3, terms + 1))
    b[0] = on
    pos = on & (m > 0)
    b[1, pos] = 2.0 / m[pos]
    b[2, pos] = -4.0 / (m[pos] * (m[pos] + 2.0))
    return b


def basis_functions(xi: np.ndarray, parity: int) -> np.ndarray:
    """B1, B2, B3 of the module docstring at x = 2/(2 + ξ), stacked along axis 0."""
    two = 2.0 + xi
    x = 2.0 / two
    one_minus_y = xi * (4.0 + xi) / two**2
    y = x * x
    if parity == 0:
        log_one_minus_y = np.log(xi) + np.log(4.0 + xi) - 2.0 * np.log(two)
        b1 = 1.0 / one_minus_y
        b2 = -log_one_minus_y
        b3 = -one_minus_y * log_one_minus_y / y - 1.0
    else:
        log_ratio = np.log(4.0 + xi) - np.log(xi)  # ln((1+x)/(1−x))
        b1 = x / one_minus_y
        b2 = log_ratio
        b3 = one_minus_y * log_ratio / y - 2.0 / x
    return np.stack([b1, b2, b3])


def pole_basis(s: np.ndarray, parity: int) -> np.ndarray:
    """B1 alone (the ξ⁻¹ function) at any s: from ξ near contact, from x = 2/s far away."""
    s = np.asarray(s, dtype=float)
    near = s < SUBTRACT_BELOW
    out = np.empty_like(s)
    out[near] = basis_functions(s[near] - 2.0, parity)[0]
    x = 2.0 / s[~near]
    out[~near] = (x if parity else 1.0) / (1.0 - x * x)
    return out


def remainder_coefficients(coeffs: np.ndarray, parity: int, amplitudes) -> np.ndarray:
    """r_m = c_m − Σ_i h_i b_im on the chosen parity (zero elsewhere)."""
    terms = coeffs.size - 1
    on = (np.arange(terms + 1) % 2) == parity
    b = basis_coefficients(terms, parity)
    return np.where(on, coeffs - np.asarray(amplitudes, dtype=float) @ b, 0.0)


@dataclass(frozen=True)
class RemainderExpansion:
    """R(ξ) = Σ a_k t^k + ln t Σ_(k≥2) d_k t^k, t = ξ/ξ_m, fitted on [ξ_m, 2ξ_m].

    Attributes
    ----------
    xi_match : float
        Lower end ξ_m of the window; the expansion is used below it.
    coeffs : ndarray
        a_0 … a_N, then d_2 … d_N.
    weight : float
        Below ξ_m the remainder is weight·expansion + (1 − weight)·truncated sum
        (1 where the window lies in the near-contact region, see :func:`match_weight`).
    """

    xi_match: float
    coeffs: np.ndarray
    weight: float = 1.0

    def value(self, xi: np.ndarray) -> np.ndarray:
        """R at gaps ``xi`` (any ξ > 0; meant for ξ below the window)."""
        return _expansion_basis(np.asarray(xi, dtype=float), self.xi_match) @ self.coeffs

    @property
    def constant(self) -> float:
        """R at contact, a_0."""
        return float(self.coeffs[0])

    @property
    def linear(self) -> float:
        """dR/dξ at contact, a_1/ξ_m (the ln ξ terms start at ξ² ln ξ)."""
        return float(self.coeffs[1] / self.xi_match)


def _expansion_basis(xi: np.ndarray, scale: float) -> np.ndarray:
    """t^k and t^k ln t, t = ξ/ξ_m (ln t rather than ln ξ: the same functions, better
    conditioned on the window, where ln ξ is nearly constant)."""
    t = xi / scale
    log = np.log(t)
    powers = [t**k for k in range(EXPANSION_ORDER + 1)]
    return np.stack(powers + [t**k * log for k in range(2, EXPANSION_ORDER + 1)], axis=-1)


def match_weight(lam: float, terms: int) -> float:
    """Weight of the matched expansion: 1 while the window's top 2ξ_m ≤ ε, 0 from 2ε on.

    ε = 2 min(λ, 1/λ)/(1 + min(λ, 1/λ)) is the smaller radius in units of (a1 + a2)/2: the
    expansion describes the gap only where it is thin compared with both spheres.  For
    K = 450 the weight is 1 for 0.053 ≤ λ ≤ 19 and 0 outside 0.026 … 39; in between the
    two forms are blended linearly in the ratio, so that results stay continuous in λ.
    """
    small = min(lam, 1.0 / lam)
    ratio = MATCH_WINDOW[1] / terms / (2.0 * small / (1.0 + small))
    return float(np.clip(2.0 - ratio, 0.0, 1.0))


def remainder_expansion(
    coeffs: np.ndarray, parity: int, amplitudes, weight: float = 1.0
) -> RemainderExpansion:
    """Fit the near-contact expansion of the remainder to its converged sum (see module)."""
    terms = coeffs.size - 1
    lo, hi = MATCH_WINDOW[0] / terms, MATCH_WINDOW[1] / terms
    xi = np.geomspace(lo, hi, _MATCH_POINTS)
    rem = power_sum(remainder_coefficients(coeffs, parity, amplitudes), 2.0 / (2.0 + xi))
    fit, *_ = np.linalg.lstsq(_expansion_basis(xi, lo), rem, rcond=None)
    fit.setflags(write=False)
    return RemainderExpansion(lo, fit, weight)


#: Below this many points power_sum builds the power matrix (fast for few points);
#: above it Horner's rule (one pass per coefficient over all points) is cheaper.
_VANDER_MAX_POINTS = 512


def power_sum(coeffs: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Σ_m coeffs[m] x^m, vectorised over x."""
    x = np.asarray(x, dtype=float)
    if x.size <= _VANDER_MAX_POINTS:
        return (np.vander(x.ravel(), coeffs.size, increasing=True) @ coeffs).reshape(x.shape)
    out = np.zeros_like(x)
    for c in coeffs[::-1]:
        out = out * x + c
    return out


def series_value(
    coeffs: np.ndarray,
    parity: int,
    amplitudes,
    s: np.ndarray,
    without_pole: bool = False,
    expansion: RemainderExpansion | None = None,
) -> np.ndarray:
    """Σ_m c_m x^m over one parity, with the singular subtraction where s < SUBTRACT_BELOW.

    Parameters
    ----------
    coeffs : ndarray
        c_m for m = 0 … K (entries of the other parity are ignored).
    parity : int
        0 for the even-m series, 1 for the odd-m series.
    amplitudes : sequence of three floats
        h1, h2, h3, the lubrication amplitudes of this series.
    s : ndarray
        Centre separations s > 2.
    without_pole : bool
        Return the sum minus h1·B1 (the ξ⁻¹ part), formed without cancellation.
    expansion : RemainderExpansion, optional
        The matched near-contact expansion of the remainder (:func:`remainder_expansion`),
        used instead of the truncated remainder sum below its window; without it the
        truncated sum is used everywhere (the plain K-term series, for comparisons).
    """
    s = np.asarray(s, dtype=float)
    x = 2.0 / s
    amps = np.asarray(amplitudes, dtype=float)
    on = (np.arange(coeffs.size) % 2) == parity
    out = np.empty_like(s)
    far = s >= SUBTRACT_BELOW
    if np.any(far):
        out[far] = power_sum(np.where(on, coeffs, 0.0), x[far])
        if without_pole:
            out[far] -= amps[0] * pole_basis(s[far], parity)
    near = np.flatnonzero(~far)
    if near.size:
        xi = s[near] - 2.0
        basis = basis_functions(xi, parity)
        if without_pole:
            amps = np.concatenate([[0.0], amps[1:]])
        weight = 0.0 if expansion is None else expansion.weight
        rem = np.zeros_like(xi)
        matched = xi < expansion.xi_match if weight > 0.0 else np.zeros(xi.size, bool)
        if np.any(matched):
            rem[matched] = weight * expansion.value(xi[matched])
        summed = ~matched if weight == 1.0 else np.ones(xi.size, bool)
        if np.any(summed):
            part = power_sum(remainder_coefficients(coeffs, parity, amplitudes), x[near][summed])
            rem[summed] += np.where(matched[summed], 1.0 - weight, 1.0) * part
        out[near] = amps @ basis + rem
    return out


def contact_value(
    coeffs: np.ndarray, parity: int, amplitudes, expansion: RemainderExpansion | None = None
) -> tuple[float, float]:
    """Near-contact expansion Σ c_m x^m = h1/ξ + h2 ln ξ⁻¹ + A + h3 ξ ln ξ⁻¹ + Bξ + O(ξ² ln ξ).

    Returns ``(A, B)``, from the expansions of the B_i at ξ → 0 (x = 2/(2+ξ), dx/dξ = −1/2)

        even: B1 = 1/ξ + 3/4 + ξ/16,  B2 = ln ξ⁻¹ + 3ξ/4,        B3 = ξ ln ξ⁻¹ − 1,
        odd:  B1 = 1/ξ + 1/4 − ξ/16,  B2 = ln ξ⁻¹ + 2 ln 2 + ξ/4, B3 = ξ ln ξ⁻¹ − 2 + (2 ln 2 − 1)ξ,

    and of the remainder, R = R(0) + R'(0) ξ + O(ξ² ln ξ): from the matched ``expansion``
    (a_0 and a_1/ξ_m) if given, else from the truncated sums R(0) = Σ r_m and
    R'(0) = −Σ m r_m / 2 (whose partial sums converge like K⁻² and K⁻¹); blended by the
    expansion's weight.
    """
    h1, h2, h3 = amplitudes
    rem = remainder_coefficients(coeffs, parity, amplitudes)
    rem_const, rem_slope = float(rem.sum()), -0.5 * float(np.arange(rem.size) @ rem)
    if expansion is not None:
        w = expansion.weight
        rem_const = w * expansion.constant + (1.0 - w) * rem_const
        rem_slope = w * expansion.linear + (1.0 - w) * rem_slope
    if parity == 0:
        const = 0.75 * h1 - h3
        linear = h1 / 16.0 + 0.75 * h2
    else:
        const = 0.25 * h1 + 2.0 * np.log(2.0) * h2 - 2.0 * h3
        linear = -h1 / 16.0 + 0.25 * h2 + (2.0 * np.log(2.0) - 1.0) * h3
    return float(const + rem_const), float(linear + rem_slope)
