"""Synchronisation and the pair table from analytic tracks (no images)."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.quality import Quality
from sedtrack.files.schema import PAIR
from sedtrack.tracking.fuse import View, pair_table, synchronise

A = 3.18e-3  # m, both radii
SCALE = 6000.0  # px/m
SIDE = View("side", (320, 240), (SCALE, SCALE), (0.0, 0.0, 0.0))
TOP = View("top", (320, 240), (SCALE, SCALE), (0.0, 0.0, 0.0))


def _motion(t, azimuth_deg=0.0, gap=5e-5):
    """Heavy sphere rolling round the light one: theta 5 -> 85 degrees over the run."""
    th = np.radians(5 + 80 * t / t[-1])
    psi = np.radians(azimuth_deg)
    d = 2 * A + gap
    light = np.column_stack([np.zeros_like(t), np.zeros_like(t), -1e-4 * t])
    e = np.array([np.cos(psi), np.sin(psi), 0.0])
    heavy = light - d * (np.sin(th)[:, None] * e) + d * np.cos(th)[:, None] * [0, 0, 1]
    return heavy, light, th


def _tracks(view, points_by_sphere, t, angles=None, key="sphere", ids=(1, 2)):
    rows = []
    w, h = view.resolution
    for k, (sid, p) in enumerate(zip(ids, points_by_sphere, strict=True)):
        col = (w - 1) / 2 + SCALE * p[:, 0]
        row = (h - 1) / 2 - SCALE * (p[:, 2] if view.name == "side" else p[:, 1])
        rows.append(
            pd.DataFrame(
                {
                    "frame": np.arange(len(t)),
                    "t": t,
                    key: sid,
                    "x_px": col,
                    "y_px": row,
                    "r_px": A * SCALE,
                    "angle": 0.0 if angles is None else angles[k],
                    "quality": 0,
                    "rim": 1.0,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def test_synchronise_finds_the_offset_and_the_identities():
    t = np.arange(150) / 29.97
    heavy, light, _ = _motion(t)
    side = _tracks(SIDE, (heavy, light), t)
    tau = 0.137  # top clock behind: experiment time = top time + tau
    t_top = t - tau
    h2, l2, _ = _motion(t_top + tau)
    top = _tracks(TOP, (l2, h2), t_top, key="track", ids=(0, 1))  # ids swapped
    sync = synchronise(side, top, SIDE, TOP)
    assert sync.spheres == {0: 2, 1: 1}
    # linear interpolation of a smooth track: the offset to a small fraction of a frame
    assert sync.offset_s == pytest.approx(tau, abs=0.02 / 29.97)
    assert sync.rms_m < 0.01 / SCALE
    # exact tracks: only the smoothing's error is left (measured 0.26 ms); the
    # jackknife's standard error (2.9 ms) covers it and stays below a tenth of a frame
    assert abs(sync.offset_s - tau) <= sync.sigma_s < 0.1 / 29.97


def test_the_offset_standard_error_matches_its_scatter():
    # 40 seeds of 0.05 px white noise on the top x: the fitted offsets scatter as the
    # standard error says.  With 40 seeds the sample SD is known to ±11 %, so its
    # ratio to the mean standard error must lie in [0.7, 1.4] (3 SD either side)
    t = np.arange(150) / 29.97
    heavy, light, _ = _motion(t)
    side = _tracks(SIDE, (heavy, light), t)
    rng = np.random.default_rng(1)
    got, sigma = [], []
    for _ in range(40):
        top = _tracks(TOP, (heavy, light), t, key="track", ids=(0, 1))
        top["x_px"] += rng.normal(0.0, 0.05, len(top))
        sync = synchronise(side, top, SIDE, TOP)
        got.append(sync.offset_s)
        sigma.append(sync.sigma_s)
    ratio = np.std(got, ddof=1) / np.mean(sigma)
    assert 0.7 <= ratio <= 1.4, ratio
    assert abs(np.mean(got)) < 3 * np.mean(sigma) / np.sqrt(40)  # unbiased


def test_the_record_is_kept_unless_x_contradicts_it():
    from sedtrack.tracking.fuse import Sync, offset_used

    # a fitted 0.25 s ± 0.1 s against a record good to ±0.1 s: 0.25 < 0.1 + 3 × 0.1
    tau, why = offset_used(Sync(0.25, 0.1, {}, 1e-6), 0.1)
    assert tau == 0.0 and why.startswith("recorded")
    # a frame late, known to 1 ms, against a record good to half a frame: x wins
    tau, why = offset_used(Sync(1 / 29.97, 1e-3, {}, 1e-6), 0.5 / 29.97)
    assert tau == pytest.approx(1 / 29.97) and why.startswith("fitted")
    tau, why = offset_used(Sync(np.nan, np.inf, {}, np.nan), 0.01)
    assert tau == 0.0 and "does not fix" in why


def test_pair_table_geometry_matches_the_motion():
    t = np.arange(90) / 30.0
    heavy, light, th = _motion(t)
    rot = np.radians(np.column_stack([3.0 * t * 30, 5.0 * t * 30]))
    # the side camera sees rotation about +y; about the normal n = h x z = -y the angle
    # is its negative, so a phi growing with theta shows as a decreasing image angle
    side = _tracks(SIDE, (heavy, light), t, angles=(-rot[:, 0], -rot[:, 1]))
    top = _tracks(TOP, (heavy, light), t, key="track", ids=(0, 1))
    pair, info = pair_table(side, SIDE, (A, A), top, TOP)
    PAIR.validate(pair)
    np.testing.assert_allclose(pair.theta, th, atol=1e-9)
    np.testing.assert_allclose(pair.gap, 5e-5, atol=1e-9)
    np.testing.assert_allclose(pair.xi, 2 * 5e-5 / (2 * A), rtol=1e-6)
    np.testing.assert_allclose(pair.phi1, rot[:, 0] - rot[0, 0], atol=1e-12)
    np.testing.assert_allclose(pair.phi2, rot[:, 1] - rot[0, 1], atol=1e-12)
    assert (pair.quality == 0).all()
    assert info["top_spheres"] == {0: 1, 1: 2}


def test_plane_off_the_side_view_is_flagged():
    t = np.arange(60) / 30.0
    heavy, light, th = _motion(t, azimuth_deg=20.0)
    side = _tracks(SIDE, (heavy, light), t)
    top = _tracks(TOP, (heavy, light), t, key="track", ids=(0, 1))
    pair, _ = pair_table(side, SIDE, (A, A), top, TOP, time_offset_s=0.0)
    assert (pair.quality & int(Quality.PLANE) > 0).all()
    np.testing.assert_allclose(pair.gap, 5e-5, atol=1e-9)  # 3-D geometry still right
    np.testing.assert_allclose(pair.theta, th, atol=1e-9)


def test_without_top_view_depth_is_flagged():
    t = np.arange(30) / 30.0
    heavy, light, _ = _motion(t)
    pair, info = pair_table(_tracks(SIDE, (heavy, light), t), SIDE, (A, A))
    assert (pair.quality & int(Quality.DEPTH) > 0).all() and pair.y1.isna().all()
    np.testing.assert_allclose(pair.gap, 5e-5, atol=1e-9)
    assert np.isnan(info["time_offset_s"])


def _light_hidden_from_frame_40(azimuth_deg, flag):
    """Pair table of 60 frames whose top view loses the light sphere (``flag``) from
    frame 40: (pair, true theta, rows from frame 40)."""
    t = np.arange(60) / 30.0
    heavy, light, th = _motion(t, azimuth_deg=azimuth_deg)
    top = _tracks(TOP, (heavy, light), t, key="track", ids=(0, 1))
    hidden = (top.track == 1) & (top.frame >= 40)
    top.loc[hidden, ["x_px", "y_px"]] = np.nan
    top.loc[hidden, "quality"] = int(flag)
    pair, _ = pair_table(
        _tracks(SIDE, (heavy, light), t), SIDE, (A, A), top, TOP, time_offset_s=0.0
    )
    return pair, th, (pair.t >= t[40]).to_numpy()


def test_a_sphere_the_top_view_lost_spoils_only_y():
    """A top-view loss (a vertical pair hides the lower sphere) gives DEPTH, never MISSING:
    x and z come from the side view, which still sees both spheres."""
    pair, th, lost = _light_hidden_from_frame_40(0.0, Quality.MISSING)
    assert not (pair.quality & int(Quality.MISSING)).any()
    assert (pair.quality[lost] & int(Quality.DEPTH) > 0).all() and pair.y2[lost].isna().all()
    assert (pair.quality[~lost] == 0).all()
    np.testing.assert_allclose(pair.gap, 5e-5, atol=1e-9)
    np.testing.assert_allclose(pair.theta, th, atol=1e-9)


def test_view_validation_names_the_field():
    with pytest.raises(ValueError, match="scale_px_per_m"):
        View("side", (10, 10), (0.0, 1.0))
    with pytest.raises(ValueError, match="name"):
        View("front", (10, 10), (1.0, 1.0))


@pytest.mark.parametrize("azimuth_deg", [20.0, 70.0])
def test_depth_rows_lie_in_the_runs_plane_of_motion(azimuth_deg):
    """A row without y takes dy = dx tan(psi) from the run's plane of motion (exact for a
    pair moving in one vertical plane); with that plane within 30 degrees of facing the
    side camera, dx says too little and theta and gap are NaN, not a guess."""
    pair, th, hidden = _light_hidden_from_frame_40(azimuth_deg, Quality.OCCLUDED)
    lost = (pair.quality & int(Quality.DEPTH)) > 0
    assert (lost == hidden).all()
    if azimuth_deg < 60:
        np.testing.assert_allclose(pair.gap, 5e-5, atol=1e-9)
        np.testing.assert_allclose(pair.theta, th, atol=1e-9)
    else:
        assert pair.gap[lost].isna().all() and pair.theta[lost].isna().all()
        np.testing.assert_allclose(pair.gap[~lost], 5e-5, atol=1e-9)
