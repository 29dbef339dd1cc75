"""Figure 14's fit recovers β0, μf and ξL from rotations made by the contact model."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sedtrack.rotation_fit import FixedContact, fit_rotations
from tests.fitting.rotation_scenes import FIGURE4


@pytest.mark.slow
def test_noise_free_rotations_are_recovered_exactly():
    sc = replace(FIGURE4, noise=1e-12)
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, FIGURE4.noise, sc.fixed, theta0=sc.theta0,
                        beta0_starts=2)
    assert res.converged, res.warnings
    # the same model made the data: only the optimiser's tolerances remain (1e-4 of the
    # values is far below any physical resolution and far above round-off)
    assert res["beta0"].value == pytest.approx(sc.beta0, abs=1e-4)
    assert res["mu_f"].value == pytest.approx(sc.mu_f, abs=1e-4)
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=1e-4)
    assert -sc.fixed.phi_L <= res["beta0"].value < 0  # reported in one period
    assert res.fixed == ["theta0"]
    assert res.notes == ("fixed: xi_S = 0.012, phi_L = 45°, gamma = 0.02, lam = 1, "
                         "closure 'paper'",)
    assert not res.warnings


@pytest.mark.slow
def test_noisy_rotations_give_mu_f_and_xi_L_within_the_acceptance():
    # μf within 0.02 and ξL within 5% (issue 8): met in 40 of 40 seeded repeats of this
    # scene (reports/fitting/rotations.md); β0 within 1° is met in only 18 of 40 there,
    # so it is not asserted here on one seed
    sc = FIGURE4
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0,
                        beta0_starts=2)
    assert res.converged, res.warnings
    assert abs(res["mu_f"].value - sc.mu_f) < 0.02
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=0.05)


def test_rotation_fit_refuses_bad_input():
    fixed = FixedContact(xi_S=0.012, phi_L=math.radians(45), gamma=0.02, lam=1.0)
    theta = np.radians(np.linspace(12, 80, 10))
    ok = np.zeros(10)
    with pytest.raises(ValueError, match="increase"):
        fit_rotations(theta[::-1], ok, ok, 0.01, fixed)
    with pytest.raises(ValueError, match="sigma"):
        fit_rotations(theta, ok, ok, 0.0, fixed)
    with pytest.raises(ValueError, match="theta0"):
        fit_rotations(theta, ok, ok, 0.01, fixed, theta0=theta[1])
    with pytest.raises(ValueError, match="8 points"):
        fit_rotations(theta[:5], ok[:5], ok[:5], 0.01, fixed)
