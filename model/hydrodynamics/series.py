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
"""

from __future__ import annotations

import numpy as np

#: Use the singular-subtracted form for s below this value (x = 2/s above 1/2).
SUBTRACT_BELOW = 4.0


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


def series_value(coeffs: np.ndarray, parity: int, amplitudes, s: np.ndarray,
                 without_pole: bool = False) -> np.ndarray:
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
    near = ~far
    if np.any(near):
        basis = basis_functions(s[near] - 2.0, parity)
        if without_pole:
            amps = np.concatenate([[0.0], amps[1:]])
        out[near] = amps @ basis + power_sum(
            remainder_coefficients(coeffs, parity, amplitudes), x[near])
    return out


def contact_value(coeffs: np.ndarray, parity: int, amplitudes) -> tuple[float, float]:
    """Near-contact expansion Σ c_m x^m = h1/ξ + h2 ln ξ⁻¹ + A + h3 ξ ln ξ⁻¹ + Bξ + O(ξ² ln ξ).

    Returns ``(A, B)``, from the expansions of the B_i at ξ → 0 (x = 2/(2+ξ), dx/dξ = −1/2)

        even: B1 = 1/ξ + 3/4 + ξ/16,  B2 = ln ξ⁻¹ + 3ξ/4,        B3 = ξ ln ξ⁻¹ − 1,
        odd:  B1 = 1/ξ + 1/4 − ξ/16,  B2 = ln ξ⁻¹ + 2 ln 2 + ξ/4, B3 = ξ ln ξ⁻¹ − 2 + (2 ln 2 − 1)ξ,

    and of the remainder, R(x) = R(1) − R'(1) ξ/2 with R(1) = Σ r_m, R'(1) = Σ m r_m (the
    remainder behaves like ξ² ln ξ, so R'(1) is finite; its partial sums converge like 1/K).
    """
    rem = remainder_coefficients(coeffs, parity, amplitudes)
    h1, h2, h3 = amplitudes
    slope = -0.5 * float(np.arange(rem.size) @ rem)
    if parity == 0:
        const = 0.75 * h1 - h3
        linear = h1 / 16.0 + 0.75 * h2
    else:
        const = 0.25 * h1 + 2.0 * np.log(2.0) * h2 - 2.0 * h3
        linear = -h1 / 16.0 + 0.25 * h2 + (2.0 * np.log(2.0) - 1.0) * h3
    return float(const + rem.sum()), float(linear + slope)
