"""(3.1) and (3.2) on sampled tracks: crossing times, noise, refusals."""

import math

import numpy as np
import pytest

from sedtrack.estimators import falls, tracks
from sedtrack.estimators.formulas import lubrication_bias, separation_from_times
from tests.estimators.conftest import FPS, PX_M, RADIUS_M, U0_M_S, pair_track, plane_track


def test_noise_level_of_white_noise():
    rng = np.random.default_rng(4)
    t = np.linspace(0, 10, 4000)
    y = 0.3 * t**2 + rng.normal(0, 0.02, t.size)
    # MAD estimator: standard error about 1.7 %/√(n/…) — 10 % is > 4σ for 4000 samples.
    assert tracks.noise_level(y) == pytest.approx(0.02, rel=0.1)


@pytest.mark.parametrize("eps", [1e-3, 3e-3, 3e-2])
def test_31_on_sampled_lubrication_fall_has_its_leading_order_bias(eps):
    # Noise-free frames at 29.97 fps: the local quadratic crossing is exact to the
    # cubic term, (Δt)²-small relative to the fall; the estimate must carry exactly the
    # leading-order bias of eq. (3.1), to 1e-5 relative.
    t, z = plane_track(eps, falls.plane_lubrication())
    est = tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 0.0, noise_m=0.0)
    assert est.value / eps - 1 == pytest.approx(lubrication_bias(eps), abs=1e-5)


@pytest.mark.slow
def test_31_uncertainty_is_calibrated():
    # Over 40 noise realisations (0.05 px) the scatter of the estimates must match the
    # reported σ_noise: their ratio within [0.6, 1.5] (the sampling spread of a standard
    # deviation from 40 draws is ±11 %, the quadratic-fit σ is first order).
    eps, law = 3e-3, falls.plane_brenner()
    values, sigmas = [], []
    for seed in range(40):
        t, z = plane_track(eps, law, noise_m=0.05 * PX_M, seed=seed)
        e = tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 0.0)
        values.append(e.value)
        sigmas.append(e.sigma_noise)
    ratio = np.std(values, ddof=1) / np.mean(sigmas)
    assert 0.6 < ratio < 1.5


def test_31_t0_uncertainty():
    # σ_t0 of ln δ0 is (1 + ln 2)σ_t0/(t_d − t_a); one frame at U0/a = 0.18/s ≈ 0.6 %.
    t, z = plane_track(3e-3, falls.plane_brenner())
    e = tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 1.0 / FPS, noise_m=0.0)
    d = dict(e.details)
    expected = (1 + math.log(2)) / FPS / (d["t_d_s"] - d["t_a_s"])
    assert e.sigma_t0 / e.value == pytest.approx(expected, rel=1e-12)


def test_32_on_sampled_log_linear_fall_recovers_xi0():
    # ln ξ = ln ξ0 + c t sampled at 29.97 fps: (3.2) returns ξ0 to the crossing accuracy.
    xi0, rate = 0.0057, 0.17
    t, xi = pair_track(xi0, falls.pair_leading_order(), rate, xi_end=0.3)
    e = tracks.separation_from_track(t, xi, 5.0, 0.0, noise=0.0)
    assert e.value == pytest.approx(xi0, rel=1e-6)


def test_32_on_sampled_exact_fall_equals_its_exact_time_bias():
    # On an exact equal-sphere fall the track estimate equals (3.2) applied to the exact
    # crossing times of the law (the bias of the method, not of the sampling).  The local
    # quadratic leaves ~1e-7 s in each crossing (cubic term at 29.97 fps); (3.2) amplifies
    # time errors by c·t2/(t2 − t1) ≈ 3 /s here, so 1e-5 relative (measured 2.4e-6).
    law = falls.pair_exact(1.0, 0.02)
    xi0, rate = 0.0057, 0.17
    t, xi = pair_track(xi0, law, rate)
    e = tracks.separation_from_track(t, xi, 5.0, 0.0, noise=0.0)
    t1, t2 = law.elapsed(xi0, np.array([0.05, 0.10])) / rate
    assert e.value == pytest.approx(separation_from_times(t1, t2, 0.05, 0.10), rel=1e-5)


def test_refuses_nan():
    t, z = plane_track(3e-3, falls.plane_lubrication())
    z[400] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 0.0)


def test_refuses_track_that_never_reaches_a_diameter():
    t, z = plane_track(3e-3, falls.plane_lubrication(), fall_radii=1.5)
    with pytest.raises(ValueError, match="never reaches"):
        tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 0.0)


def test_refuses_pair_track_that_never_reaches_xi2():
    t, xi = pair_track(0.0057, falls.pair_leading_order(), 0.17, xi_end=0.08)
    with pytest.raises(ValueError, match="never reaches"):
        tracks.separation_from_track(t, xi, 5.0, 0.0)


def test_refuses_non_monotone_track():
    t, z = plane_track(3e-3, falls.plane_lubrication(), noise_m=0.05 * PX_M)
    z = z.copy()
    late = t > t[-1] - 3.0
    z[late] += 0.3 * RADIUS_M  # the sphere jumps back up by 0.3 a
    with pytest.raises(ValueError, match="non-monotone"):
        tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 0.0)


def test_one_isolated_outlier_frame_does_not_refuse_a_fall():
    """A single frame off by 25σ (a one-frame fit glitch, as tracked on inverted_theta32)
    is not a reversal of the fall; two consecutive frames back by as much are."""
    t, z = plane_track(3e-3, falls.plane_lubrication(), noise_m=0.05 * PX_M)
    after = np.flatnonzero(t > 10.0)
    glitch = z.copy()
    glitch[after[5]] += 2.0 * PX_M  # up by 2 px = 40 noise levels, one frame
    est = tracks.roughness_from_track(t, glitch, RADIUS_M, 10.0, 0.0)
    assert math.isfinite(est.value)
    back = z.copy()
    back[after[5] : after[5] + 2] += 2.0 * PX_M
    with pytest.raises(ValueError, match="non-monotone"):
        tracks.roughness_from_track(t, back, RADIUS_M, 10.0, 0.0)


@pytest.mark.parametrize(("t0", "sigma"), [(float("nan"), 0.0), (10.0, -1.0), (10.0, math.inf)])
def test_refuses_bad_t0(t0, sigma):
    t, z = plane_track(3e-3, falls.plane_lubrication())
    with pytest.raises(ValueError, match="t0"):
        tracks.roughness_from_track(t, z, RADIUS_M, t0, sigma)


def test_rate_of_the_synthetic_fall():
    # Sanity of the test fixture: far from the plane the sphere falls at U0 (1 − 9a/(8l)).
    t, z = plane_track(3e-3, falls.plane_brenner(), fall_radii=12.0)
    v = -np.gradient(z, t)[-5]
    l_over_a = 1 + 12.0
    assert v == pytest.approx(U0_M_S * (1 - 9 / 8 / l_over_a + 0.5 / l_over_a**3), rel=2e-3)
