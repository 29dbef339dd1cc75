"""The 3D mobility tensors from the seventeen scalar functions (model/contact3d/mobility.py).

Checks against independent facts: the axisymmetric 4 × 4 and 2 × 2 maps of
model/contact/coefficients.py on the plane of motion, Lorentz reciprocity (symmetry),
positive definiteness (dissipation), frame invariance (the tensors rotate with d), and
the isotropy of the tangent plane that makes the 3D rates two copies of the plane's k
rows.  The algebraic identities hold for any values of the functions, so they are
checked on random values (to rounding, 1e-12 of the entries); dissipation needs the
physical ones (λ = 1, whose tables the contact tests build anyway).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import sedtrack.model.hydrodynamics as hydrodynamics
from sedtrack.model.contact.coefficients import (
    MOBILITY_FIELDS,
    k_coefficients,
    radial_mobility,
    tangential_mobility,
)
from sedtrack.model.contact3d.mobility import TangentRates, grand_mobility

LAMS = (0.1, 0.7, 1.0, 10.0)


def _values(mob):
    return np.array([getattr(mob, k) for k in MOBILITY_FIELDS])


def _random(seed: int, reciprocal: bool = True) -> SimpleNamespace:
    """Seventeen arbitrary function values (y21c = y12c when ``reciprocal``)."""
    v = dict(zip(MOBILITY_FIELDS, np.random.default_rng(seed).normal(size=17), strict=True))
    if reciprocal:
        v["y21c"] = v["y12c"]
    return SimpleNamespace(**v)


@pytest.mark.parametrize("lam", LAMS)
def test_plane_of_motion_is_the_axisymmetric_map(lam):
    mob = _random(1, reciprocal=False)
    er, et = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    ep = np.cross(et, er)
    g = grand_mobility(mob, lam, er)
    # (F1θ, F2θ, L1, L2) → (u1θ, u2θ, ω1, ω2): forces along e_θ, torques along e_φ
    cols = [
        np.concatenate([et, 0 * et, 0 * et, 0 * et]),
        np.concatenate([0 * et, et, 0 * et, 0 * et]),
        np.concatenate([0 * et, 0 * et, ep, 0 * et]),
        np.concatenate([0 * et, 0 * et, 0 * et, ep]),
    ]
    rows = np.array(cols)
    plane = rows @ g @ rows.T
    ref = tangential_mobility(mob, lam)
    assert np.allclose(plane, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    radial = np.array(
        [np.concatenate([er, 0 * er, 0 * er, 0 * er]), np.concatenate([0 * er, er, 0 * er, 0 * er])]
    )
    assert np.allclose(radial @ g @ radial.T, radial_mobility(mob, lam), rtol=0, atol=1e-12)


@pytest.mark.parametrize("lam", LAMS)
def test_reciprocity_and_frame_invariance(lam):
    mob = _random(2)
    rot = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    d = rot @ np.array([0.0, 0.0, 1.0])
    g = grand_mobility(mob, lam, d)
    scale = np.abs(g).max()
    assert np.max(np.abs(g - g.T)) <= 1e-13 * scale
    big = np.kron(np.eye(4), rot)
    g0 = grand_mobility(mob, lam, np.array([0.0, 0.0, 1.0]))
    assert np.allclose(g, big @ g0 @ big.T, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("s", [2.0001, 2.01, 2.5, 6.0])
def test_physical_mobility_dissipates(s):
    g = grand_mobility(hydrodynamics.mobility_functions(1.0, s), 1.0, np.array([0.6, 0.0, 0.8]))
    # y12c = y21c holds for the computed functions to their accuracy (reports/accuracy)
    assert np.max(np.abs(g - g.T)) <= 1e-7 * np.abs(g).max()
    assert np.linalg.eigvalsh(0.5 * (g + g.T)).min() > 0.0


@pytest.mark.parametrize("closure_r_hat", [None, 2.1])
@pytest.mark.parametrize("lam", LAMS)
def test_tangent_rates_are_two_copies_of_the_k_rows(lam, closure_r_hat):
    gamma = 0.3 / lam**2
    mob = _random(3, reciprocal=False)
    r_hat = 1.0 + lam if closure_r_hat is None else closure_r_hat
    rates = TangentRates(lam, gamma).at(_values(mob), r_hat)
    k = k_coefficients(mob, lam, gamma, r_hat).k
    tol = 1e-12 * np.abs(k).max()
    theta_rows, phi_rows = [0, 2, 4], [1, 3, 5]
    assert np.allclose(rates[np.ix_(theta_rows, [0, 1, 3])], k, rtol=0, atol=tol)
    assert np.allclose(rates[np.ix_(phi_rows, [2, 4])], k[:, 1:], rtol=0, atol=tol)
    assert np.max(np.abs(rates[np.ix_(theta_rows, [2, 4])])) <= tol
    assert np.max(np.abs(rates[np.ix_(phi_rows, [0, 1, 3])])) <= tol
