"""Relative mobilities L, M (eqs. 2.13–2.14) and the near-contact constants (2.16)–(2.17)."""

from __future__ import annotations

import numpy as np
import pytest

from sedtrack.model.hydrodynamics import (
    mobility_functions,
    near_contact_constants,
    relative_mobility,
)


@pytest.mark.parametrize("gamma", (-0.5, 0.0, 0.3, 0.9, 0.999))
def test_L1_is_two_for_equal_spheres(gamma):
    """L1 = 2 for λ = 1 at any γ (eq. 2.16): L = x11a − x12a there, 1/L ~ 1/(2ξ).

    L1 comes from the near-contact resistance (the rank-one inverse), in which 2 arises
    only from g1 = 1/4 and the exchange symmetry: round-off tolerance 1e-12.
    """
    assert near_contact_constants(1.0, gamma).L1 == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize(
    "lam,gamma", [(1.0, 0.5), (0.5, 1.0), (2.0, 0.2), (0.1, 1.0), (10.0, 0.005), (0.3, -0.4)]
)
def test_near_contact_forms_converge_at_expected_order(lam, gamma):
    """(2.16)–(2.17) with the computed constants approach the direct L, M as ξ → 0.

    The neglected terms are O(ξ ln ξ⁻¹) relative in both (the next resistance terms, and
    for M also O(ξ) corrections to the ℓ-rational form).  Test: the relative error at
    ξ = 1e-5 is below 1e-3, and from ξ = 1e-4 to 1e-5 it falls by a factor consistent
    with ξ ln ξ⁻¹ (0.125), accepting 0.06 … 0.2.
    """
    c = near_contact_constants(lam, gamma)
    xi = np.array([1e-5, 1e-4])
    L, M = relative_mobility(lam, gamma, 2.0 + xi)
    err_l = np.abs(L / c.L(xi) - 1)
    err_m = np.abs(M / c.M(xi) - 1)
    for err in (err_l, err_m):
        assert err[0] < 1e-3
        assert 0.06 < err[0] / err[1] < 0.2
    assert c.fit_residual < 1e-10


def test_L_over_xi_at_0_05_equal_spheres():
    """L/ξ at ξ = 0.05, λ = 1 is 21% below L1 (not the issue's "about 13%").

    The 13% is the ln term alone: L = 2ξ/(1 + (9/10)ξ ln ξ⁻¹ + 2(0.9954 + 0.3502)ξ + …)
    from Jeffrey & Onishi's λ = 1 constants, which at ξ = 0.05 gives 0.788·L1; the direct
    value (confirmed by the Brenner/Maude solution in test_mobility) is 0.787·L1.
    Tolerance 0.005 on the ratio covers the O(ξ² ln ξ) terms of that estimate.
    """
    L, _ = relative_mobility(1.0, 0.5, 2.05)
    assert L / 0.05 / 2.0 == pytest.approx(
        1 / (1 + 0.9 * 0.05 * np.log(20) + 2 * 1.3456 * 0.05), abs=5e-3
    )


def test_far_field_relative_mobility():
    """L, M → 1 far apart; for λ = 1, 1 − L ≈ 3/(2s) (Batchelor 1976) to O(s⁻³)."""
    s = np.array([50.0, 100.0])
    L, M = relative_mobility(1.0, 0.2, s)
    assert np.allclose(1 - L, 3 / (2 * s), rtol=5 / s**2)
    assert np.allclose(1 - M, 3 / (4 * s), rtol=5 / s**2)


@pytest.mark.slow
def test_relative_mobility_is_the_combination_of_the_functions():
    """(2.13)–(2.14) as printed, from the seventeen functions (round-off)."""
    lam, gamma, s = 0.7, 0.4, np.array([2.001, 2.3, 5.0])
    f = mobility_functions(lam, s)
    L, M = relative_mobility(lam, gamma, s)
    k = 2 * (1 - lam**3 * gamma) / (1 + lam)
    assert np.allclose(
        L, (f.x11a - k * f.x12a - lam**2 * gamma * f.x22a) / (1 - lam**2 * gamma), rtol=1e-14
    )
    assert np.allclose(
        M, (f.y11a - k * f.y12a - lam**2 * gamma * f.y22a) / (1 - lam**2 * gamma), rtol=1e-14
    )


@pytest.mark.parametrize("gamma", (1.0, 2.0, float("nan"), float("inf"), "x"))
def test_bad_gamma_raises(gamma):
    with pytest.raises(ValueError, match="gamma"):
        relative_mobility(1.0, gamma, 2.5)
    with pytest.raises(ValueError, match="gamma"):
        near_contact_constants(1.0, gamma)


def test_bad_lam_and_s_raise():
    with pytest.raises(ValueError, match="lam"):
        relative_mobility(-1.0, 0.5, 2.5)
    with pytest.raises(ValueError, match="s must"):
        relative_mobility(1.0, 0.5, 2.0)


def test_contact_value_of_M_for_equal_spheres():
    """M0 = M(ξ → 0) for λ = 1 is Batchelor's (1976) H(0) = 0.401 (to his 3 digits)."""
    assert near_contact_constants(1.0, 0.0).M0 == pytest.approx(0.401, abs=1e-3)
