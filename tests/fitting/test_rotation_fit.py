"""Figure 14's fit recovers β0, μf and ξL from rotations made by the contact model."""

from __future__ import annotations

import math
from dataclasses import replace

import lmfit
import numpy as np
import pytest

from sedtrack.rotation_fit import FixedContact, RotationResidual, fit_rotations, scan_starts
from tests.fitting.rotation_scenes import FIGURE4, FIGURE14


@pytest.mark.slow
def test_noise_free_rotations_are_recovered_exactly():
    sc = replace(FIGURE4, noise=1e-12)
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, FIGURE4.noise, sc.fixed, theta0=sc.theta0,
                        beta0_starts=2, profiled=())
    assert res.converged, res.warnings
    # the same model made the data: only the optimiser's tolerances remain (1e-4 of the
    # values is far below any physical resolution and far above round-off)
    assert res["beta0"].value == pytest.approx(sc.beta0, abs=1e-4)
    assert res["mu_f"].value == pytest.approx(sc.mu_f, abs=1e-4)
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=1e-4)
    assert -sc.fixed.phi_L <= res["beta0"].value < 0  # reported in one period
    assert res.fixed == ["theta0"]
    assert res["beta0"].method == "covariance"
    assert res.notes == ("fixed: xi_S = 0.012, phi_L = 45°, gamma = 0.02, lam = 1, "
                         "closure 'paper'",)
    assert not res.warnings


@pytest.mark.slow
def test_figure14_scene_meets_the_acceptance_with_a_profile_interval_of_beta0():
    # β0 within 1°, μf within 0.02, ξL within 5% (issue 8), on one seed of the named scene
    # at the tracker's measured noise; 40 seeds: reports/fitting/rotations.md
    sc = FIGURE14
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0,
                        beta0_starts=2)
    assert res.converged, res.warnings
    assert abs(math.degrees(res["beta0"].value - sc.beta0)) < 1.0
    assert abs(res["mu_f"].value - sc.mu_f) < 0.02
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=0.05)
    b = res["beta0"]
    assert b.method == "profile" and b.lower < b.value < b.upper
    assert res["xi_L"].method == "covariance"
    # from ξL = 3 ξS, local fits started at β0 = −15° and −5° alone ended at ξL −50%
    # with "converged" on this seed; the coarse scan's best point (the first start) must
    # already lie within one grid step (ΦL/12) of the true β0
    assert abs(res.starts["start"].iloc[0] - sc.beta0) <= sc.fixed.phi_L / 12


def test_scan_keeps_distinct_starts():
    # a model-free residual stands in for the contact model: χ² = (β0 − b*)² summed,
    # so the grid's best points are those nearest b*; the kept starts lie ≥ 2 steps apart
    fixed = FixedContact(xi_S=0.01, phi_L=math.radians(24), gamma=0.02, lam=1.0)

    class Toy(RotationResidual):
        def __call__(self, p, theta, phi1, phi2, sigma):
            r = np.full(theta.size, p["beta0"].value - math.radians(-7.0))
            return np.concatenate([r * theta, r * theta]) / sigma

    p = lmfit.Parameters()
    for name, v in (("beta0", -0.1), ("mu_f", 0.1), ("xi_L", 0.03), ("theta0", 0.2),
                    ("c1", 0.0), ("c2", 0.0)):
        p.add(name, v)
    p["xi_L"].set(min=0.0105, max=0.5)
    theta = np.linspace(0.3, 1.4, 10)
    starts = scan_starts(Toy(fixed), p, theta, theta, theta, 3)
    step = fixed.phi_L / 12
    b = starts["beta0"].to_numpy()
    assert abs(b[0] - math.radians(-7.0)) <= step / 2 + 1e-12
    gaps = np.abs(b[:, None] - b[None, :])[np.triu_indices(3, 1)]
    assert np.all(np.minimum(gaps, fixed.phi_L - gaps) >= 2 * step - 1e-12)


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
    with pytest.raises(ValueError, match="profiled"):
        fit_rotations(theta, ok, ok, 0.01, fixed, profiled=("c1",))
