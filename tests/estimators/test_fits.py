"""Whole-track estimators on exact synthetic falls (the issue's acceptance numbers)."""

import math

import numpy as np
import pytest

from sedtrack.estimators import falls, fits, tracks
from sedtrack.estimators.formulas import bias_31, bias_32
from tests.estimators.conftest import FPS, GAMMA, PX_M, RADIUS_M, U0_M_S, pair_track, plane_track

FRAME = 1.0 / FPS
# The paper's roughness values (§3): natural 8 and 10 µm, large bumps 95 µm; a = 3.18 mm.
PAPER_DELTAS_M = (8e-6, 10e-6, 95e-6)


@pytest.mark.slow
@pytest.mark.parametrize("delta_m", PAPER_DELTAS_M)
@pytest.mark.parametrize("seed", [0, 1])
def test_exact_fit_within_two_percent(delta_m, seed):
    # Brenner falls, 0.05 px noise at 20 px/mm, t0 handed over wrong by up to one frame.
    eps = delta_m / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=seed)
    t0 = 10.0 + np.random.default_rng(seed + 7).uniform(-1, 1) * FRAME
    e = fits.fit_plane_fall(t, z, RADIUS_M, t0, FRAME, falls.plane_brenner())
    assert abs(e.value / eps - 1) < 0.02
    d = dict(e.details)
    assert d["ci95_low"] < eps < d["ci95_high"]  # the reported interval covers the truth
    assert 0.5 < d["redchi"] < 1.5  # the right law fits to the noise


@pytest.mark.parametrize("delta_m", PAPER_DELTAS_M)
def test_paper_formula_within_its_tabulated_bias(delta_m):
    # (3.1) on the same falls: its error is the method bias of the study table (exact
    # crossing times) within 4σ of its own reported uncertainty.
    eps = delta_m / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=3)
    t0 = 10.0 + 0.5 * FRAME
    e = tracks.roughness_from_track(t, z, RADIUS_M, t0, FRAME)
    expected = eps * (1 + bias_31(eps, falls.plane_brenner()))
    assert abs(e.value - expected) < 4 * e.sigma


def test_lubrication_fit_is_biased_and_says_so():
    # Fitting Brenner falls with δ/(a+δ): biased by more than 5 % at 10 µm, and the
    # misfit shows in the reduced χ² (> 2) — the check a user has.
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=4)
    e = fits.fit_plane_fall(t, z, RADIUS_M, 10.0, FRAME, falls.plane_lubrication())
    assert e.value / eps - 1 > 0.05
    assert dict(e.details)["redchi"] > 2


def test_fit_with_measured_u0():
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=5)
    e = fits.fit_plane_fall(t, z, RADIUS_M, 10.0, FRAME, falls.plane_brenner(), u0_m_s=U0_M_S)
    assert dict(e.details)["rate_per_s"] == pytest.approx(U0_M_S / RADIUS_M, rel=1e-12)
    assert abs(e.value / eps - 1) < 0.02


def test_t0_uncertainty_of_fit_matches_the_shift_it_causes():
    # A shift of t0 by σ_t0 moves the fitted ln x0 by about σ_t0·k·x0/m(x0) ≈ k σ_t0 (m ≈ x
    # near contact): the reported σ_t0/value must equal U0/a · σ_t0 within 10 %.
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=6)
    e = fits.fit_plane_fall(t, z, RADIUS_M, 10.0, FRAME, falls.plane_brenner())
    assert e.sigma_t0 / e.value == pytest.approx(U0_M_S / RADIUS_M * FRAME, rel=0.1)


@pytest.mark.parametrize("xi0", [0.0034, 0.0057, 0.036])
def test_exact_pair_fit_within_two_percent(xi0):
    law = falls.pair_exact(1.0, GAMMA)
    rate = falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M)
    t, xi = pair_track(xi0, law, rate, noise=0.05 * PX_M / RADIUS_M, seed=1)
    t0 = 5.0 - 0.7 * FRAME
    e = fits.fit_pair_fall(t, xi, t0, FRAME, law)
    assert abs(e.value / xi0 - 1) < 0.02
    fixed = fits.fit_pair_fall(t, xi, t0, FRAME, law, rate_per_s=rate)
    assert abs(fixed.value / xi0 - 1) < 0.02


@pytest.mark.parametrize("xi0", [0.0034, 0.036])
def test_paper_32_within_its_tabulated_bias(xi0):
    law = falls.pair_exact(1.0, GAMMA)
    rate = falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M)
    t, xi = pair_track(xi0, law, rate, noise=0.05 * PX_M / RADIUS_M, seed=2)
    e = tracks.separation_from_track(t, xi, 5.0, FRAME)
    expected = xi0 * (1 + bias_32(xi0, law))
    assert abs(e.value - expected) < 4 * e.sigma


def test_fit_refuses_short_track():
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), fall_radii=1.5)
    with pytest.raises(ValueError, match="falls only"):
        fits.fit_plane_fall(t, z, RADIUS_M, 10.0, FRAME, falls.plane_brenner())


def test_fit_refuses_nan():
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner())
    z[10] = math.nan
    with pytest.raises(ValueError, match="NaN"):
        fits.fit_plane_fall(t, z, RADIUS_M, 10.0, FRAME, falls.plane_brenner())
