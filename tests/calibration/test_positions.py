"""Tracking's centres → world centres through two calibrated cameras (positions.csv)."""

import cv2
import numpy as np
import pandas as pd
import pytest

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.positions import positions
from sedtrack.files.calibration import PARAMS, Medium
from sedtrack.files.experiment import CAMERA_BASES

N_LIQ = 1.473


def camera(name, medium, sigma):
    col, row, toward = (np.asarray(b, float) for b in CAMERA_BASES[name])
    R = np.array([col, row, -toward])  # world → camera
    centre = 0.25 * toward
    cov = np.diag(np.r_[[sigma] * 4, np.zeros(len(PARAMS) - 4)] ** 2)
    K = np.array([[12500.0, 0, 399.5], [0, 12500.0, 299.5], [0, 0, 1]])
    return Camera(
        name,
        (800, 600),
        K,
        np.array([-0.1, 0, 0, 0, 0.0]),
        cv2.Rodrigues(R)[0].ravel(),
        -R @ centre,
        medium,
        cov,
    )


@pytest.fixture
def cams():
    wall = Medium("flat", (0.0, -0.025, 0.0), (0.0, 1.0, 0.0), 5e-3, None, 1.52, N_LIQ)
    surface = Medium("flat", (0.0, 0.0, 0.03), (0.0, 0.0, -1.0), 0.0, None, 1.52, N_LIQ)
    return {"side": camera("side", wall, 1.0), "top": camera("top", surface, 1.0)}


def tracks_of(cams, pts, t, offset):
    rows = []
    for name, tt in (("side", t), ("top", t - offset)):
        c, r = cams[name].project(pts)
        for k in range(len(t)):
            rows.append(
                dict(
                    frame=k,
                    t=tt[k],
                    camera=name,
                    sphere=1,
                    x_px=c[k],
                    y_px=r[k],
                    r_px=150.0,
                    angle=0.0,
                    quality=0,
                )
            )
    return pd.DataFrame(rows)


def test_two_views_give_the_centre_and_its_sigma(cams):
    """Points on a straight line at constant speed: the top centres, 0.4 s late on the top
    clock, interpolate exactly to the side's instants."""
    pts = np.linspace([-4e-3, 3e-3, -2e-3], [4e-3, -3e-3, 2e-3], 30)
    t = np.arange(30) / 30.0
    offsets = {"side": 0.1, "top": 0.5}  # the top clock 0.4 s behind the side's
    table = positions(tracks_of(cams, pts, t, 0.4), cams, 0.05, offsets)
    np.testing.assert_allclose(table.t_s, t + 0.1)
    got = table[["x_m", "y_m", "z_m"]].to_numpy()
    np.testing.assert_allclose(got, pts, atol=1e-10)  # m: exact rays, exact inverse
    assert (table.views == 2).all()
    sig = table[["x_sigma_m", "y_sigma_m", "z_sigma_m"]].to_numpy()
    # 1 px of focal length and principal point σ at 50 px/mm moves a point by ~20 µm
    assert np.all((sig > 1e-6) & (sig < 1e-4))


def test_without_a_top_partner_the_side_ray_meets_y_0(cams):
    pts = np.array([[1e-3, 0.0, -2e-3], [-3e-3, 0.0, 1e-3]])
    tracks = tracks_of(cams, pts, np.array([0.0, 1 / 30]), 0.0)
    tracks = tracks[tracks.camera == "side"]
    table = positions(tracks, cams, pixel_sigma=0.05)
    assert (table.views == 1).all() and table.y_m.isna().all()
    np.testing.assert_allclose(table[["x_m", "z_m"]].to_numpy(), pts[:, [0, 2]], atol=1e-10)


def test_the_pair_gap_sigma_keeps_the_shared_calibration_error(cams):
    """Two spheres 6.02 mm apart along x, seen exactly: the gap's 1σ against the spread of
    the gap over 400 draws of the cameras' parameters from their covariance (each draw's
    cameras used for both spheres, as one calibration is); a shift of the principal point
    moves both centres alike and leaves the gap, so the σ is far below the centres' own."""
    from dataclasses import replace

    from sedtrack.calibration.positions import calibrated_pair, locate
    from sedtrack.calibration.spheres import triangulate
    from sedtrack.files.schema import PAIR

    a = 3e-3
    t = np.arange(4) / 30.0
    c1 = np.array([[-3.01e-3, 1e-3 * k, 0.5e-3] for k in range(4)])
    c2 = c1 + [6.02e-3, 0.0, 0.0]
    tracks = pd.concat(
        [
            tracks_of(cams, c1, t, 0.0),
            tracks_of(cams, c2, t, 0.0).assign(sphere=2),
        ]
    )
    pair = PAIR.empty().reindex(range(4)).assign(t=t, quality=0).astype({"quality": "int64"})
    located, c_theta = locate(tracks, cams, 1e-9)
    out = calibrated_pair(pair, located, c_theta, (a, a))
    np.testing.assert_allclose(out.gap, 20e-6, atol=1e-10)
    rng = np.random.default_rng(0)
    both = np.vstack([c1, c2])
    seen = [cams[k].project(both) for k in ("side", "top")]
    cols, rows = np.array([c for c, _ in seen]), np.array([r for _, r in seen])
    gaps = []
    for _ in range(400):
        drawn = [  # without a covariance: only the centres are wanted
            replace(
                c.with_params(rng.multivariate_normal(c.params(), c.covariance)),
                covariance=None,
            )
            for c in (cams["side"], cams["top"])
        ]
        x = triangulate(drawn, cols, rows, 0.0)[0]
        gaps.append(np.linalg.norm(x[4:] - x[:4], axis=1) - 2 * a)
    spread = np.std(gaps, axis=0)
    # 400 draws: the spread's own relative error is 1/sqrt(800) = 3.5 %; 15 % is 4 of them
    np.testing.assert_allclose(out.gap_sigma, spread, rtol=0.15)
    assert np.all(out.gap_sigma < 0.2 * out.x1_sigma)


def test_the_rows_own_sigma_replaces_the_fallback(cams):
    """Tracks carrying x_sigma_px, y_sigma_px of 0.2 px on every row give the positions of
    tracks without them and a σ of 0.2 px (the per-coordinate covariance against the
    one-σ-per-point path); a row whose σ is NaN takes the fallback."""
    pts = np.linspace([-4e-3, 3e-3, -2e-3], [4e-3, -3e-3, 2e-3], 10)
    t = np.arange(10) / 30.0
    plain = tracks_of(cams, pts, t, 0.0)
    sig_cols = ["x_sigma_m", "y_sigma_m", "z_sigma_m"]
    want = positions(plain, cams, 0.2)[sig_cols].to_numpy()
    got = positions(plain.assign(x_sigma_px=0.2, y_sigma_px=0.2), cams, 0.05)
    np.testing.assert_allclose(got[sig_cols].to_numpy(), want, rtol=1e-12)
    fallback = positions(plain, cams, 0.05)[sig_cols].to_numpy()
    assert np.all(fallback < want)  # the fit's share is not negligible at 0.2 px
    nan = plain.assign(x_sigma_px=np.nan, y_sigma_px=np.nan)
    np.testing.assert_allclose(positions(nan, cams, 0.05)[sig_cols].to_numpy(), fallback)
