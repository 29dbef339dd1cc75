"""Figure 14's fit recovers β0, μf and ξL from rotations made by the contact model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sedtrack.rotation_fit import FixedContact, fit_rotations
from tests.fitting.rotation_scenes import FIGURE4


@pytest.mark.slow
def test_rotation_fit_recovers_the_figure4_scene():
    sc = FIGURE4
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0,
                        beta0_starts=2)
    assert res.converged, res.warnings
    # the acceptance of issue 8: β0 within 1°, μf within 0.02, ξL within 5%
    assert abs(math.degrees(res["beta0"].value - sc.beta0)) < 1.0
    assert abs(res["mu_f"].value - sc.mu_f) < 0.02
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=0.05)
    assert -sc.fixed.phi_L <= res["beta0"].value < 0  # reported in one period
    assert res.fixed == ["theta0"]
    assert any("fixed: xi_S = 0.012" in w for w in res.warnings)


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
