"""Figure 14's fit recovers β0, μf and ξL from rotations made by the contact model."""

from __future__ import annotations

import math
from dataclasses import replace

import lmfit
import numpy as np
import pytest

from sedtrack.fits.rotations import RotationResidual, fit_rotations, scan_grid, scan_starts
from sedtrack.fits.settings import FixedContact
from tests.fitting.rotation_scenes import FIGURE4, FIGURE14


@pytest.mark.slow
def test_noise_free_rotations_are_recovered_exactly():
    sc = replace(FIGURE4, noise=1e-12)
    theta, phi1, phi2 = sc.data(seed=0)
    # errors "white": without noise the residuals are the optimiser's, no error process
    res = fit_rotations(
        theta,
        phi1,
        phi2,
        FIGURE4.noise,
        sc.fixed,
        theta0=sc.theta0,
        beta0_starts=2,
        profiled=(),
        errors="white",
    )
    assert res.converged, res.warnings
    assert res.serial is None
    # the same model made the data: only the optimiser's tolerances remain (1e-4 of the
    # values is far below any physical resolution and far above round-off)
    assert res["beta0"].value == pytest.approx(sc.beta0, abs=1e-4)
    assert res["mu_f"].value == pytest.approx(sc.mu_f, abs=1e-4)
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=1e-4)
    assert -sc.fixed.phi_L <= res["beta0"].value < 0  # reported in one period
    assert res.fixed == ["theta0"]
    assert res["beta0"].method == "covariance"
    assert res.notes == (
        "fixed: xi_S = 0.012, phi_L = 45°, gamma = 0.02, lam = 1, closure 'paper'",
        "local fits from 2 scan starts (2 asked for; 12 β0 values scanned)",
    )
    assert not res.warnings


@pytest.mark.slow
def test_figure14_scene_meets_the_acceptance_with_a_profile_interval_of_beta0():
    # β0 within 1°, μf within 0.02, ξL within 5% (issue 8), on one seed of the named scene
    # at the tracker's measured noise; 40 seeds: reports/fitting/rotations.md
    sc = FIGURE14
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0, beta0_starts=2)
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
    for name, v in (
        ("beta0", -0.1),
        ("mu_f", 0.1),
        ("xi_L", 0.03),
        ("theta0", 0.2),
        ("c1", 0.0),
        ("c2", 0.0),
    ):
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


#: The toy contact model's truth and where it fails (β0 below FAIL_BELOW raises).
TOY = {"beta0": math.radians(-7.0), "mu_f": 0.1, "xi_L": 0.03}
FAIL_BELOW = -0.3
TOY_FIXED = FixedContact(xi_S=0.01, phi_L=math.radians(24), gamma=0.02, lam=1.0)


def toy_rotations(fixed, beta0, mu_f, xi_L, theta0, theta):
    """A linear stand-in for the contact model: each parameter moves φ1, φ2 by its own
    power of θ (so all are identified), and the model raises for β0 < FAIL_BELOW, as
    the contact model does where it cannot run."""
    if beta0 < FAIL_BELOW:
        raise ValueError("toy model: no contact here")
    db, dm, dx = beta0 - TOY["beta0"], mu_f - TOY["mu_f"], xi_L - TOY["xi_L"]
    return db * theta + dm * theta**2, db * theta**2 + dx * theta**3


def toy_params() -> lmfit.Parameters:
    p = lmfit.Parameters()
    for name, v in (
        ("beta0", -0.1),
        ("mu_f", 0.1),
        ("xi_L", 0.03),
        ("theta0", 0.2),
        ("c1", 0.0),
        ("c2", 0.0),
    ):
        p.add(name, v)
    p["xi_L"].set(min=0.0105, max=0.5)
    return p


def test_scan_drops_points_where_the_model_failed(monkeypatch):
    # ΦL = 24° in 12 cells: the three lowest β0 (−0.401, −0.366, −0.332 rad) fail.  Their
    # constant penalty, absorbed by the offsets, used to score χ² = 0 and take both starts
    monkeypatch.setattr("sedtrack.fits.rotations.model_rotations", toy_rotations)
    theta = np.linspace(0.3, 1.4, 10)
    zero = np.zeros_like(theta)
    residual = RotationResidual(TOY_FIXED)
    starts = scan_starts(residual, toy_params(), theta, zero, zero, 2)
    assert residual.failures  # the scan did visit failing points
    assert len(starts) == 2 and np.all(starts["beta0"] >= FAIL_BELOW)
    assert np.all(np.isfinite(starts["chisqr"]))
    assert abs(starts["beta0"].iloc[0] - TOY["beta0"]) <= TOY_FIXED.phi_L / 24 + 1e-12


def test_scan_failing_everywhere_is_an_error(monkeypatch):
    def fails(*args):
        raise ArithmeticError("toy model: never runs")

    monkeypatch.setattr("sedtrack.fits.rotations.model_rotations", fails)
    theta = np.linspace(0.3, 1.4, 10)
    with pytest.raises(ValueError, match="failed at all"):
        scan_starts(RotationResidual(TOY_FIXED), toy_params(), theta, theta, theta, 2)


def test_the_scan_grows_to_give_as_many_starts_as_asked():
    # 12 β0 points two steps apart give at most 6 starts; 10 asked for need 20 points
    theta = np.linspace(0.3, 1.4, 10)

    class Toy(RotationResidual):
        def __call__(self, p, theta, phi1, phi2, sigma):
            self.last_failed = False
            r = np.full(theta.size, p["beta0"].value - TOY["beta0"])
            return np.concatenate([r * theta, r * theta]) / sigma

    starts = scan_starts(Toy(TOY_FIXED), toy_params(), theta, theta, theta, 10)
    assert len(starts) == 10
    b = starts["beta0"].to_numpy()
    gaps = np.abs(b[:, None] - b[None, :])[np.triu_indices(10, 1)]
    step = TOY_FIXED.phi_L / 20
    assert np.all(np.minimum(gaps, TOY_FIXED.phi_L - gaps) >= 2 * step - 1e-12)


def test_only_the_local_fits_failures_are_warnings(monkeypatch):
    # the local fits of the linear toy go straight to the truth (β0 = −0.122 rad) and never
    # meet β0 < −0.3; only the start scan does: a note, not a warning.  The notes also say
    # how many starts were used: 10 asked for grow the grid to 20 β0 values, of which the
    # model runs at 14, two steps apart at most 7
    monkeypatch.setattr("sedtrack.fits.rotations.model_rotations", toy_rotations)
    theta = np.linspace(0.3, 1.4, 12)
    noise = np.random.default_rng(1).normal(0, 1e-3, (2, theta.size))
    phi1, phi2 = 0.4 + noise[0], -0.2 + noise[1]  # offsets c1 = 0.4, c2 = −0.2
    res = fit_rotations(
        theta, phi1, phi2, 1e-3, TOY_FIXED, theta0=0.2, xi_L=0.03, beta0_starts=10, profiled=()
    )
    assert not any("contact model failed" in w for w in res.warnings), res.warnings
    assert any("failed at" in n and "start-scan points" in n for n in res.notes), res.notes
    runs = int(np.sum(scan_grid(TOY_FIXED.phi_L, 10) >= FAIL_BELOW))
    assert runs == 14
    assert any("from 7 scan starts (10 asked for; 20 β0 values" in n for n in res.notes)
    assert len(res.starts) == 7
    assert res["beta0"].value == pytest.approx(TOY["beta0"], abs=1e-2)
