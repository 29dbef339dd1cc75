"""Two-sphere mobility tensors in three dimensions, from the seventeen scalar functions.

Eqs. (2.2)–(2.5) in the paper's scaling (forces by 6πμa1u1⁰, torques by 6πμa1²u1⁰,
velocities by u1⁰, rates by u1⁰/a1), with d the unit vector from sphere 1 to sphere 2,
dd = d⊗d, P = I − dd and F × d = −(ε·d)F = −[d]×F:

    u1 = (x11a dd + y11a P)F1 + 2/(1+λ)(x12a dd + y12a P)F2
         + 3/2 y11b [d]× L1 + 6/(1+λ)² y21b [d]× L2
    u2 = 2/(1+λ)(x12a dd + y12a P)F1 + (x22a dd + y22a P)F2/λ
         + 6/(1+λ)² y12b [d]× L1 + 3/(2λ²) y22b [d]× L2
    ω1 = −3/2 y11b [d]× F1 − 6/(1+λ)² y12b [d]× F2
         + 3/4 (x11c dd + y11c P)L1 + 6/(1+λ)³(x12c dd + y12c P)L2
    ω2 = −6/(1+λ)² y21b [d]× F1 − 3/(2λ²) y22b [d]× F2
         + 6/(1+λ)³(x12c dd + y21c P)L1 + 3/(4λ³)(x22c dd + y22c P)L2

(x21a = x12a, y21a = y12a, x21c = x12c: ``model/hydrodynamics/mobility.py``).  The
grand matrix is symmetric when y12c = y21c (reciprocity).  It is linear in the
seventeen functions, so it is stored as seventeen constant 12 × 12 tensors
(:func:`basis`) and contracted with the function values at each gap.

:class:`TangentRates` is what the contact dynamics uses (docs/contact3d.md, §2): the
map from the tangential generalised loads (gravity sinθ e_θ, friction f, lever b; the
load columns of ``sedtrack.model.contact.coefficients.load_vectors``, with torques J τ,
J v = v × d) to the force-like rates w1, w2 (ωi = J wi) and u1 − u2, each with an e_θ
and an e_φ component.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..contact.coefficients import MOBILITY_FIELDS, load_vectors

_INDEX = {name: k for k, name in enumerate(MOBILITY_FIELDS)}


def cross_matrix(d: np.ndarray) -> np.ndarray:
    """[d]× with [d]× v = d × v."""
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


def grand_mobility(mob, lam: float, d) -> np.ndarray:
    """12 × 12 map (F1, F2, L1, L2) → (u1, u2, ω1, ω2) of eqs. (2.2)–(2.5) (module docstring).

    Parameters
    ----------
    mob : object
        The seventeen functions as attributes (names of ``MOBILITY_FIELDS``), or an
        array of them in that order.
    lam : float
        λ = a2/a1.
    d : array_like (3,)
        Unit vector from sphere 1 to sphere 2.
    """
    if not hasattr(mob, "x11a"):
        values = np.asarray(mob, dtype=float)
        m = {name: values[k] for name, k in _INDEX.items()}
    else:
        m = {name: getattr(mob, name) for name in MOBILITY_FIELDS}
    d = np.asarray(d, dtype=float)
    dd = np.outer(d, d)
    perp = np.eye(3) - dd
    ex = cross_matrix(d)
    p = 1.0 + lam
    xy = lambda x, y: x * dd + y * perp  # noqa: E731
    blocks = [
        [
            xy(m["x11a"], m["y11a"]),
            2 / p * xy(m["x12a"], m["y12a"]),
            1.5 * m["y11b"] * ex,
            6 / p**2 * m["y21b"] * ex,
        ],
        [
            2 / p * xy(m["x12a"], m["y12a"]),
            xy(m["x22a"], m["y22a"]) / lam,
            6 / p**2 * m["y12b"] * ex,
            1.5 / lam**2 * m["y22b"] * ex,
        ],
        [
            -1.5 * m["y11b"] * ex,
            -6 / p**2 * m["y12b"] * ex,
            0.75 * xy(m["x11c"], m["y11c"]),
            6 / p**3 * xy(m["x12c"], m["y12c"]),
        ],
        [
            -6 / p**2 * m["y21b"] * ex,
            -1.5 / lam**2 * m["y22b"] * ex,
            6 / p**3 * xy(m["x12c"], m["y21c"]),
            0.75 / lam**3 * xy(m["x22c"], m["y22c"]),
        ],
    ]
    return np.block(blocks)


def basis(lam: float, d) -> np.ndarray:
    """(17, 12, 12): the grand mobility per unit value of each function, in
    ``MOBILITY_FIELDS`` order (the grand matrix is their sum weighted by the values)."""
    eye = np.eye(len(MOBILITY_FIELDS))
    return np.stack([grand_mobility(row, lam, d) for row in eye])


#: The local frame of :class:`TangentRates`: d = e_r = ẑ, e_θ = x̂, e_φ = e_θ × e_r.
_ER = np.array([0.0, 0.0, 1.0])
_ET = np.array([1.0, 0.0, 0.0])
_EP = np.cross(_ET, _ER)
#: Input columns of :class:`TangentRates` and its output rows.
INPUTS = ("gravity", "f_theta", "f_phi", "b_theta", "b_phi")
OUTPUTS = ("w1_theta", "w1_phi", "w2_theta", "w2_phi", "du_theta", "du_phi")


def _generalised_loads(lam: float, gamma: float) -> np.ndarray:
    """(12, 5): (F1, F2, L1, L2) of each tangential input in the local frame.

    Column j of ``load_vectors`` gives the (F1, F2, τ1, τ2) multipliers of input j along a
    tangent direction t; forces are along t, torques J t (docs/contact3d.md, §3).
    """
    cols = load_vectors(lam, gamma)  # rows F1θ, F2θ, L1, L2; columns gravity, friction, lever
    out = np.zeros((12, len(INPUTS)))
    for j, (col, t) in enumerate(((0, _ET), (1, _ET), (1, _EP), (2, _ET), (2, _EP))):
        jt = np.cross(t, _ER)
        f1, f2, l1, l2 = cols[:, col]
        out[:, j] = np.concatenate([f1 * t, f2 * t, l1 * jt, l2 * jt])
    return out


def _output_projection() -> np.ndarray:
    """(6, 12): force-like components of ω1, ω2 (w = d × ω) and of u1 − u2."""
    out = np.zeros((len(OUTPUTS), 12))
    for i, t in enumerate((_ET, _EP)):
        out[i, 6:9] = np.cross(_ER, np.eye(3)) @ t  # t·(d × ω): row i is d × e_i
        out[2 + i, 9:12] = out[i, 6:9]
        out[4 + i, 0:3] = t
        out[4 + i, 3:6] = -t
    return out


class TangentRates:
    """The 6 × 5 rate map of the tangent plane at any gap (module docstring).

    ``at(values, r_hat)`` contracts the seventeen function values (``MOBILITY_FIELDS``
    order) with the precomputed tensors; rows ``du_*`` are divided by r̂, the centre
    distance over a1 of the closure, so they are the rates w of the line of centres.

    Parameters
    ----------
    lam, gamma : float
        λ = a2/a1, γ = (ρ2 − ρ)/(ρ1 − ρ).
    """

    def __init__(self, lam: float, gamma: float) -> None:
        tensors = basis(lam, _ER)
        self.lam, self.gamma = float(lam), float(gamma)
        proj = _output_projection()
        loads = _generalised_loads(lam, gamma)
        per = np.einsum("oi,kij,jc->koc", proj, tensors, loads)
        self._flat = per.reshape(len(MOBILITY_FIELDS), -1)

    def at(self, values, r_hat: float) -> np.ndarray:
        """(6, 5) rates at one gap; ``values`` the seventeen functions."""
        out = (np.asarray(values, dtype=float) @ self._flat).reshape(len(OUTPUTS), len(INPUTS))
        out[4:] /= r_hat
        return out


@lru_cache(maxsize=32)
def tangent_rates(lam: float, gamma: float) -> TangentRates:
    """The :class:`TangentRates` of one (λ, γ), built once per process."""
    return TangentRates(lam, gamma)
