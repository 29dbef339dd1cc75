"""The per-instant solve of model/contact3d/contacts.py against the plane's stage solves.

sedtrack.model.contact.stages.solve is the independent oracle (itself checked against the
paper's closed forms in tests/contact/test_algebra.py): for arbitrary mobility values,
loads and squeeze, every stage and mode of the plane with its contacts in the plane must
give the same rates and forces.  Off the plane, rotating every contact offset about e_r
at θ = 0 (no tangential gravity) must rotate every tangent vector of the solution and
leave the forces alone.  Identities: to rounding (1e-11 relative).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sedtrack.model.contact.coefficients import Coefficients
from sedtrack.model.contact.hydro import Local
from sedtrack.model.contact.stages import solve as solve_plane
from sedtrack.model.contact3d.contacts import independent, solve

LAM, MU, KAPPA = 0.8, 0.3, 2.0


def _local(seed: int) -> Local:
    rng = np.random.default_rng(seed)
    k = rng.normal(size=(3, 3)) * 0.3
    return Local(
        coef=Coefficients(k=k, drive=0.01, resistance=0.02, lam=LAM),
        load=0.4 + 0.1 * rng.random(),
        squeeze=3.0 + rng.random(),
        approach=0.5,
    )


def _rates(local: Local) -> np.ndarray:
    """The 6 × 5 tangent rates with the plane's k rows on both components."""
    k = local.coef.k
    r = np.zeros((6, 5))
    for i in range(3):
        r[2 * i, [0, 1, 3]] = k[i]
        r[2 * i + 1, [2, 4]] = k[i, 1:]
    return r


CASES = [  # (plane's contact angles, stick, sigma): L, CS, CSL, C2L in every mode
    ((0.21,), True, 0),
    ((0.21,), False, 1),
    ((-0.13,), False, -1),
    ((0.0,), True, 0),
    ((0.0,), False, 1),
    ((0.25, 0.0), True, 0),
    ((0.25, 0.0), False, -1),
    ((0.26, -0.26), True, 0),
    ((0.3, -0.22), False, 1),
]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(("betas", "stick", "sigma"), CASES)
def test_in_plane_contacts_are_the_planes_stages(betas, stick, sigma, seed):
    local = _local(seed)
    theta = 0.6
    ref = solve_plane(local, LAM, MU, theta, betas, stick=stick, sigma=sigma)
    q = local.squeeze * KAPPA * LAM / 2.0  # the profile's squeeze, κ_q = κ
    mode = "stick" if stick else "slip"
    alpha = 0.0 if sigma >= 0 else math.pi
    sol = solve(
        _rates(local), local.load, q, theta, [(b, 0.0) for b in betas], mode, LAM, MU, KAPPA, alpha
    )
    got = (sol.w1[0], sol.w2[0], sol.w[0], sol.f[0], sol.f_n, sol.v[0])
    want = (ref.omega1, ref.omega2, ref.omega, ref.f_t, ref.f_n, ref.slip)
    assert np.allclose(got, want, rtol=1e-11, atol=1e-12)
    assert np.allclose(sol.F, ref.f_n_each, rtol=1e-11, atol=1e-12)
    assert max(abs(sol.w1[1]), abs(sol.w2[1]), abs(sol.w[1]), abs(sol.f[1])) < 1e-14


def _rot(v, phi):
    c, s = math.cos(phi), math.sin(phi)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


@pytest.mark.parametrize("mode", ["stick", "slip"])
@pytest.mark.parametrize(
    "betas",
    [
        [(0.2, 0.05)],
        [(0.2, 0.05), (0.0, 0.0)],
        [(0.2, 0.05), (-0.1, 0.18)],
        [(0.2, 0.05), (-0.1, 0.18), (0.0, 0.0)],
    ],
)
def test_tangent_plane_is_isotropic(betas, mode):
    local = _local(5)
    q = local.squeeze * KAPPA * LAM / 2.0
    phi = 0.9
    a = solve(_rates(local), local.load, q, 0.0, betas, mode, LAM, MU, KAPPA, alpha=0.4)
    b = solve(
        _rates(local),
        local.load,
        q,
        0.0,
        [_rot(x, phi) for x in betas],
        mode,
        LAM,
        MU,
        KAPPA,
        alpha=0.4 + phi,
    )
    for name in ("w1", "w2", "w", "f", "v"):
        assert np.allclose(_rot(getattr(a, name), phi), getattr(b, name), rtol=1e-11, atol=1e-13), (
            name
        )
    assert np.allclose(a.F, b.F, rtol=1e-11) and math.isclose(
        a.xidot, b.xidot, rel_tol=1e-11, abs_tol=1e-14
    )


def test_held_contacts_keep_their_caps_and_the_hinge_tips():
    """Two bumps off the plane of motion (no small bumps): the rows hold both caps at the
    gap, dξ/dT = dh_A/dT = dh_B/dT, and the pair turns about the axis through both."""
    local = _local(7)
    q = local.squeeze * KAPPA * LAM / 2.0
    betas = [(0.2, 0.12), (-0.15, 0.1)]
    sol = solve(_rates(local), local.load, q, 0.7, betas, "stick", LAM, MU, KAPPA)
    rel = np.subtract(sol.w1, sol.w)
    rates = [-2.0 * float(np.dot(b, rel)) / (KAPPA * LAM) for b in betas]
    assert np.allclose(rates, sol.xidot, rtol=1e-11, atol=1e-14)
    hinge = np.subtract(betas[0], betas[1])
    assert abs(float(np.dot(hinge, rel))) < 1e-12  # w1 − w ⊥ the hinge line
    assert abs(sol.xidot) > 1e-4  # the gap changes: the pair tips about the hinge
    assert np.allclose(sol.v, 0.0, atol=1e-13)


def test_statically_indeterminate_sets_are_refused():
    assert independent([(0.2, 0.0), (-0.2, 0.0)], KAPPA, LAM)
    assert not independent([(0.1, 0.1), (0.2, 0.0), (-0.1, 0.2), (0.0, 0.0)], KAPPA, LAM)
    assert not independent([(0.0, 0.0), (0.0, 0.0)], KAPPA, LAM)
