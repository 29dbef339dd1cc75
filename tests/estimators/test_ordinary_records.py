"""Eq. (3.2) and the whole-track fits on records as a lab makes them (issue 15): the
crossing near the end of a record, monotonicity judged by the noise, references
labelled with their model bias."""

import math

import numpy as np
import pytest

from sedtrack.estimators import falls, tracks, workflow
from tests.estimators.conftest import RADIUS_M
from tests.fitting.rotation_scenes import ar1_noise

LAW = falls.pair_exact(1.0, 0.02)
RATE, XI0, T0, FPS = 0.17, 0.016, 0.5, 12.0


def _record(xi_end, noise=0.0, rho=0.0, seed=0):
    duration = float(LAW.elapsed(XI0, xi_end)) / RATE
    fall = falls.SyntheticFall(XI0, RATE, T0, FPS, duration, pre=0.5)
    t = fall.times()
    rng = np.random.default_rng(seed)
    return t, fall.positions(LAW, t) + ar1_noise(rng.normal(0.0, noise, t.size), rho)


def test_a_crossing_at_the_end_of_the_record_is_found_on_the_law():
    # the record stops at ξ = 0.105, one frame past ξ2 = 0.10: no window centred on the
    # crossing fits; the line ln ξ(t) through the last samples gives it, and (3.2) comes
    # out as on a long record (noise-free: to 1e-3 relative; measured 2e-5)
    t, xi = _record(0.105)
    short = tracks.separation_from_track(t, xi, T0, 0.0, noise=0.0)
    t, xi = _record(0.3)
    long = tracks.separation_from_track(t, xi, T0, 0.0, noise=0.0)
    assert short.value == pytest.approx(long.value, rel=1e-3)


def test_a_crossing_just_past_the_end_is_extrapolated_with_its_uncertainty():
    t, xi = _record(0.098, noise=2e-4)
    c = tracks.crossing(t - T0, xi, 0.10, 2e-4, log=True)
    assert c.extrapolated and c.time > t[-1] - T0
    exact = float(LAW.elapsed(XI0, 0.10)) / RATE
    assert abs(c.time - exact) < 3 * c.sigma  # within its own 3σ (the law's curvature
    # over a window is far below the noise here)


def test_a_record_too_short_says_how_much_longer_to_record():
    t, xi = _record(0.07)
    with pytest.raises(ValueError, match=r"never reaches 0\.1 .* record at least [\d.]+ s longer"):
        tracks.separation_from_track(t, xi, T0, 0.0, noise=0.0)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9, 0.97])
def test_true_monotone_tracks_are_never_refused(rho):
    # 150 falls each with the tracker's measured ξ error (rendered inverted pair: SD
    # 5.5e-4, lag-1 correlation 0.97), up to twice it; refusing one of 600 monotone
    # tracks fails.  Judged on the track's scatter about a local fit, not on second
    # differences, which see a tenth of correlated noise.
    for seed in range(150):
        noise = 5.5e-4 * (1 + seed % 2)
        t, xi = _record(0.2, noise=noise, rho=rho, seed=seed)
        tracks.prepare(t, xi, "xi", T0, 0.0, None)


def test_a_real_reversal_is_still_refused():
    t, xi = _record(0.2, noise=5e-4, rho=0.9)
    back = xi.copy()
    late = t > t[-1] - 1.5
    back[late] -= 0.03  # the gap closes by 0.03 for the last 1.5 s
    with pytest.raises(ValueError, match="non-monotone"):
        tracks.prepare(t, back, "xi", T0, 0.0, None)


def test_the_leading_order_estimators_are_references_carrying_their_bias():
    t, xi = _record(0.2, noise=2e-4)
    out = workflow.separation(
        falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M), T0, 0.01, lam=1.0, gamma=0.02
    )
    exact, paper, leading = (out.estimates[k] for k in ("exact", "paper", "leading"))
    assert exact.role == "answer" and exact.sigma_model == 0
    assert paper.role == leading.role == "reference"
    # eq. (3.2) on this exact fall: +14 % (the model bias at its estimate, 0.0187 vs
    # 0.016); its σ carries that bias, so its interval reaches the truth, which its
    # noise σ alone (1e-4) does not
    bias = dict(paper.details)["model_bias_rel"]
    assert 0.1 < bias < 0.2
    assert paper.sigma_model == pytest.approx(bias * paper.value)
    assert abs(paper.value - XI0) > 3 * paper.sigma_noise
    assert abs(paper.value - XI0) < 1.5 * paper.sigma
    assert exact.value == pytest.approx(XI0, rel=0.02)


@pytest.mark.parametrize("tau", [1.0, 3.0])
def test_a_plane_that_turns_during_the_fall_is_named_with_its_bias(tau):
    """A vessel that takes τ s to turn reads δ0/a low, by every estimator alike: the fall
    then runs as if inverted τ(1 − 1/π) s late, which an autonomous law cannot tell from
    a smaller gap (no fit of the track detects it).  The exact estimate says how much
    per second of turning (``rel_bias_per_s_of_inversion``); that prediction must match
    the bias the turn actually causes (−11 % at τ = 1 s, −31 % at 3 s) to 5 % of it
    (measured: 0.4 % and 0.3 %; the gap's growth during the turn is second order)."""
    from sedtrack.scenes.motion import PlaneFall
    from tests.estimators.conftest import U0_M_S

    fps, t0 = 29.97, 2.0
    t = t0 - 1.0 + np.arange(int(75 * fps)) / fps  # until 2.6 radii and more
    outs = []
    for duration in (None, tau):
        fall = PlaneFall(gap0_m=1e-5, inversion_s=t0, inversion_duration_s=duration)
        z = fall.trajectory(t, RADIUS_M, U0_M_S).heavy[:, 2]
        outs.append(workflow.roughness(falls.plane_table(t, z), RADIUS_M, t0, 0.0))
    still, turning = (o.estimates["exact"] for o in outs)
    bias = turning.value / still.value - 1.0
    predicted = math.expm1(dict(still.details)["rel_bias_per_s_of_inversion"] * tau)
    assert bias < -0.05  # the turn reads δ0 low
    assert bias == pytest.approx(predicted, rel=0.05)
