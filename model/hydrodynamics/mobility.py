"""Two-sphere mobility functions in the normalisation of eqs. (2.2)–(2.5).

The paper's (2.2)–(2.5) are Jeffrey & Onishi's (1984) mobility normalisation: with e_r
from sphere 1 to sphere 2, forces F and torques L applied *to* the spheres,

    u_α = Σ_β F_β/(3πμ(a_α+a_β))·[x^a_αβ e_r e_r + y^a_αβ(I − e_r e_r)] − …
    ω_α = Σ_β y^b_αβ F_β × e_r/(πμ(a_α+a_β)²) + L_β/(πμ(a_α+a_β)³)·[x^c_αβ … ],

so that 3πμ(2a1) = 6πμa1, π(2a1)² = 4πa1², π(2a1)³ = 8πa1³ on the diagonal.  Here they
are obtained by inverting the resistance matrix (:mod:`.resistance`): the X^A and X^C
blocks (motion along the line of centres) are 2×2, and translation normal to the line
of centres couples to rotation about the normal of the plane of motion, a 4×4 block in
(U1, U2, Ω1, Ω2) whose off-diagonal B entries carry the sign of ε_zyx = −1 (both for the
resistance and the mobility form, so the entries map one to one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..contact.params import LAM_RANGE, RangeError, interval
from .resistance import resistance_functions
from .twin_multipole import DEFAULT_TERMS


@dataclass(frozen=True)
class MobilityFunctions:
    """The seventeen mobility functions of eqs. (2.2)–(2.5) at one λ (floats or arrays).

    ``x21a = x12a``, ``y21a = y12a``, ``x21c = x12c`` and ``y21c = y12c`` (reciprocity).
    """

    x11a: np.ndarray | float
    x12a: np.ndarray | float
    x22a: np.ndarray | float
    y11a: np.ndarray | float
    y12a: np.ndarray | float
    y22a: np.ndarray | float
    y11b: np.ndarray | float
    y12b: np.ndarray | float
    y21b: np.ndarray | float
    y22b: np.ndarray | float
    x11c: np.ndarray | float
    x12c: np.ndarray | float
    x22c: np.ndarray | float
    y11c: np.ndarray | float
    y12c: np.ndarray | float
    y21c: np.ndarray | float
    y22c: np.ndarray | float


MOBILITY_NAMES = tuple(f.name for f in fields(MobilityFunctions))


def validate_lam(lam) -> float:
    """Size ratio λ = a2/a1 within :data:`~sedtrack.model.contact.params.LAM_RANGE`, the
    range the functions are validated for (reports/accuracy/hydrodynamics.md), else a
    :class:`~sedtrack.model.contact.params.RangeError` naming ``lam``."""
    try:
        value = float(lam)
    except (TypeError, ValueError):
        raise ValueError(
            f"lam must be a finite number in {interval(*LAM_RANGE, False)}, got {lam!r}"
        ) from None
    if not (math.isfinite(value) and LAM_RANGE[0] <= value <= LAM_RANGE[1]):
        raise RangeError(
            "lam",
            lam,
            *LAM_RANGE,
            low_open=False,
            allowed=f"{interval(*LAM_RANGE, False)} (where the hydrodynamics is validated)",
        )
    return value


def validate_s(s) -> np.ndarray:
    """Centre separation s = 2r/(a1+a2): finite and > 2, else ``ValueError`` naming ``s``."""
    try:
        arr = np.asarray(s, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"s must be finite and > 2 (s = 2r/(a1+a2)), got {s!r}") from None
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 2.0):
        bad = arr[~(np.isfinite(arr) & (arr > 2.0))] if arr.size else arr
        shown = float(bad.ravel()[0]) if bad.size else s
        raise ValueError(f"s must be finite and > 2 (s = 2r/(a1+a2)), got {shown!r}")
    return arr


def _shape_like(values: np.ndarray, shape: tuple):
    return float(values[0]) if shape == () else values.reshape(shape)


def invert_resistance(lam: float, r) -> dict[str, np.ndarray]:
    """Mobility functions from resistance functions ``r`` (a ResistanceFunctions) at λ."""
    p = 1.0 + lam
    pi = np.pi
    # X^A block: variables (U1, U2) along e_r.
    a11 = 6 * pi * r.X11A
    a12 = 3 * pi * p * r.X12A
    a22 = 6 * pi * lam * r.X22A
    if r.pole is None:
        det = a11 * a22 - a12 * a12
    else:  # without cancelling the (g1/ξ)² terms, see XAPole
        q = r.pole
        det = (6 * pi) ** 2 * (
            q.g1**2 * q.b1_diff
            + q.g1 * (q.b1_even * (q.q11 + q.q22) - 2 * q.b1_odd * q.q12)
            + q.q11 * q.q22
            - q.q12**2
        )
    out = {
        "x11a": 6 * pi * a22 / det,
        "x12a": -3 * pi * p * a12 / det,
        "x22a": 6 * pi * lam * a11 / det,
    }
    # X^C block: (Ω1, Ω2) about e_r.
    c11 = 8 * pi * r.X11C
    c12 = pi * p**3 * r.X12C
    c22 = 8 * pi * lam**3 * r.X22C
    det = c11 * c22 - c12 * c12
    out.update(
        {
            "x11c": 8 * pi * c22 / det,
            "x12c": -pi * p**3 * c12 / det,
            "x22c": 8 * pi * lam**3 * c11 / det,
        }
    )
    # Y block: (U1, U2, Ω1, Ω2), U normal to e_r, Ω about the normal of the plane.
    big = np.empty(r.Y11A.shape + (4, 4))
    big[..., 0, 0] = 6 * pi * r.Y11A
    big[..., 0, 1] = big[..., 1, 0] = 3 * pi * p * r.Y12A
    big[..., 1, 1] = 6 * pi * lam * r.Y22A
    big[..., 0, 2] = big[..., 2, 0] = -4 * pi * r.Y11B
    big[..., 1, 2] = big[..., 2, 1] = -pi * p**2 * r.Y12B
    big[..., 0, 3] = big[..., 3, 0] = -pi * p**2 * r.Y21B
    big[..., 1, 3] = big[..., 3, 1] = -4 * pi * lam**2 * r.Y22B
    big[..., 2, 2] = 8 * pi * r.Y11C
    big[..., 2, 3] = big[..., 3, 2] = pi * p**3 * r.Y12C
    big[..., 3, 3] = 8 * pi * lam**3 * r.Y22C
    mob = np.linalg.inv(big)
    out.update(
        {
            "y11a": 6 * pi * mob[..., 0, 0],
            "y12a": 3 * pi * p * mob[..., 0, 1],
            "y22a": 6 * pi * lam * mob[..., 1, 1],
            "y11b": -4 * pi * mob[..., 2, 0],
            "y12b": -pi * p**2 * mob[..., 2, 1],
            "y21b": -pi * p**2 * mob[..., 3, 0],
            "y22b": -4 * pi * lam**2 * mob[..., 3, 1],
            "y11c": 8 * pi * mob[..., 2, 2],
            "y12c": pi * p**3 * mob[..., 2, 3],
            "y21c": pi * p**3 * mob[..., 3, 2],
            "y22c": 8 * pi * lam**3 * mob[..., 3, 3],
        }
    )
    return out


def pair_mobility_blocks(lam: float, f: MobilityFunctions):
    """Dimensional blocks (a1 = μ = 1) of the pair mobility matrix at one separation.

    Returns the X^A block (U1, U2 along e_r from F1, F2), the X^C block (Ω1, Ω2 about e_r
    from L1, L2) and the Y block ((U1, U2) normal to e_r and (Ω1, Ω2) about the normal of
    the plane of motion, from the matching forces and torques), assembled from (2.2)–(2.5):
    Ω_z = −y^b F_y/(π(a_α+a_β)²) since F × e_r = −F e_z for F along e_y, e_r = e_x.
    Reciprocity makes each block symmetric; dissipation makes it positive definite.
    """
    p = 1 + lam
    pi = np.pi
    xa = np.array(
        [
            [f.x11a / (6 * pi), f.x12a / (3 * pi * p)],
            [f.x12a / (3 * pi * p), f.x22a / (6 * pi * lam)],
        ]
    )
    xc = np.array(
        [
            [f.x11c / (8 * pi), f.x12c / (pi * p**3)],
            [f.x12c / (pi * p**3), f.x22c / (8 * pi * lam**3)],
        ]
    )
    y = np.array(
        [
            [f.y11a / (6 * pi), f.y12a / (3 * pi * p), -f.y11b / (4 * pi), -f.y21b / (pi * p**2)],
            [
                f.y12a / (3 * pi * p),
                f.y22a / (6 * pi * lam),
                -f.y12b / (pi * p**2),
                -f.y22b / (4 * pi * lam**2),
            ],
            [-f.y11b / (4 * pi), -f.y12b / (pi * p**2), f.y11c / (8 * pi), f.y12c / (pi * p**3)],
            [
                -f.y21b / (pi * p**2),
                -f.y22b / (4 * pi * lam**2),
                f.y21c / (pi * p**3),
                f.y22c / (8 * pi * lam**3),
            ],
        ]
    )
    return xa, xc, y


def mobility_functions(lam, s, terms: int = DEFAULT_TERMS) -> MobilityFunctions:
    """The seventeen two-sphere mobility functions of eqs. (2.2)–(2.5), reference path.

    Parameters
    ----------
    lam : float
        Size ratio λ = a2/a1 > 0 (accuracy is documented for 0.01 ≤ λ ≤ 100).
    s : float or array_like
        Centre separation s = 2r/(a1+a2) > 2; ξ = s − 2 is the scaled gap.
    terms : int
        Highest power of 2/s kept in the twin-multipole series (default 450).

    Returns
    -------
    MobilityFunctions
        Floats if ``s`` is a scalar, else arrays of the shape of ``s``.

    Raises
    ------
    ValueError
        If ``lam`` ≤ 0 or is not finite, or any ``s`` ≤ 2 or not finite.
    """
    lam = validate_lam(lam)
    arr = validate_s(s)
    flat = arr.ravel()
    values = invert_resistance(lam, resistance_functions(lam, flat, terms))
    return MobilityFunctions(**{k: _shape_like(values[k], arr.shape) for k in MOBILITY_NAMES})
