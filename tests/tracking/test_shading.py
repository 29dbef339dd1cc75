"""Shaded, blurred spheres (a lamp beside the camera, optics that blur): edgefit's shaded fit.

The frames are drawn here, independently of the renderer and of the fit's model: a
matte sphere's grey level ``albedo (ambient + (1 - ambient) max(n . l, 0))`` (Lambert)
is averaged over 8 x 8 points per pixel, then blurred by a Gaussian (cv2.GaussianBlur,
sigma 0.8 px unless asked); the fit models the blur as a Gaussian of the shaded disc's
coverage, the shading taken at the pixel centre, so it is approximate here.
"""

import cv2
import numpy as np
import pandas as pd
import pytest

from sedtrack.tracking import edgefit, locate
from sedtrack.tracking.locate import SHADED_REFINE_TOL
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import Frame
from tests.tracking.frames import Disc, draw

SHAPE = (120, 160)
LIGHT = np.array([0.3, -1.0, 1.0]) / np.sqrt(2.09)  # column, row, towards the camera
R = 20.0


def shaded_frame(
    centres, albedo=(230.0, 200.0), ambient=0.35, background=25.0, noise=3.0, seed=0, blur=0.8
):
    ss = 8
    off = (np.arange(ss) + 0.5) / ss - 0.5
    ys = (np.arange(SHAPE[0])[:, None] + off[None, :]).ravel()
    xs = (np.arange(SHAPE[1])[:, None] + off[None, :]).ravel()
    img = np.full((ys.size, xs.size), background)
    for (cx, cy), a in zip(centres, albedo, strict=True):
        u, v = (xs[None, :] - cx) / R, (ys[:, None] - cy) / R
        q = u * u + v * v
        w = np.sqrt(np.clip(1.0 - q, 0.0, None))
        lit = a * (
            ambient + (1 - ambient) * np.maximum(LIGHT[0] * u + LIGHT[1] * v + LIGHT[2] * w, 0.0)
        )
        img = np.where(q < 1.0, lit, img)
    img = img.reshape(SHAPE[0], ss, SHAPE[1], ss).mean(axis=(1, 3))
    img = cv2.GaussianBlur(img, (0, 0), blur)
    img = img + np.random.default_rng(seed).normal(0.0, noise, SHAPE)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


#: Two spheres touching (gap 1 px), the pair turned 60 degrees from vertical.
PAIR = [
    (80.0 - 20.5 * np.sin(np.radians(60)), 60.0 - 20.5 * np.cos(np.radians(60))),
    (80.0 + 20.5 * np.sin(np.radians(60)), 60.0 + 20.5 * np.cos(np.radians(60))),
]


#: A held-shading re-fit of these frames (noise 3) as locate.refine_discs calls it.
HELD_REFIT = dict(shaded=True, noise=3.0, stages=(1.0,), band=1.5, near=True, tol=SHADED_REFINE_TOL)


def _errors(df, centres):
    truth = np.array(centres)
    got = df[["x", "y"]].to_numpy()
    if np.abs(got - truth).max() > np.abs(got[::-1] - truth).max():
        got = got[::-1]
    return np.abs(got - truth).max(), np.abs(df.r.to_numpy() - R).max()


@pytest.mark.parametrize("seed", [0, 1])
def test_shaded_pair_is_located_without_the_uniform_bias(seed):
    img = shaded_frame(PAIR, seed=seed)
    flat = locate(img, R, shaded=False)
    auto = locate(img, R)  # None: chooses the shaded model from the uniform residual
    e_flat, r_flat = _errors(flat, PAIR)
    e, r = _errors(auto, PAIR)
    # the uniform model's bias, measured: 0.65-0.73 px in the centres, 0.38 px in the
    # radius (its fitted blur takes up part of the limb darkening; sharp, 2 px)
    assert e_flat > 0.5 and r_flat > 0.3
    # camcorder sample (pair_camcorder): 0.05 px RMS; the shading taken at pixel centres
    # under the blur, and noise 3 over ~800 band pixels, allow 0.15 px
    assert e < 0.15 and r < 0.15


def test_uniform_discs_keep_the_uniform_fit():
    discs = [Disc(60.3, 50.2, R, 200, "stripe", 30.0), Disc(101.1, 70.7, R, 180, "dot", 80.0)]
    img = draw(SHAPE, discs, 40, 5.0, seed=3)
    flat = locate(img, R, shaded=False)
    pd.testing.assert_frame_equal(locate(img, R), flat)  # None chose the uniform model
    forced = locate(img, R, shaded=True)  # a shaded fit of uniform discs finds no shading
    fit = edgefit.fit_discs(img, np.array([[d.x, d.y, d.r] for d in discs]), noise=5.0)
    shaded = edgefit.fit_discs(
        img, np.array([[d.x, d.y, d.r] for d in discs]), noise=5.0, shaded=True
    )
    assert not edgefit.prefers_shading(img, fit, shaded)
    assert np.abs(forced[["x", "y"]].to_numpy() - flat[["x", "y"]].to_numpy()).max() < 0.1


def test_shading_is_seen_in_the_uniform_residual():
    img = shaded_frame(PAIR)
    fit = edgefit.fit_discs(img, np.array([[x, y, R] for x, y in PAIR]), noise=3.0)
    assert edgefit.shading_evident(img, fit)


def test_a_stripe_across_a_uniform_disc_is_not_shading():
    """The check must shed a dark stripe through the middle (a quarter of the inside),
    where the w term of the regression peaks, before it judges the gradient; else every
    whole-frame search of striped uniform discs pays for a shaded fit."""
    discs = [Disc(60.3, 50.2, R, 200, "stripe", 30.0), Disc(130.6, 60.7, R, 200, "stripe", 100.0)]
    img = draw(SHAPE, discs, 40, 5.0, seed=4)
    fit = edgefit.fit_discs(img, np.array([[d.x, d.y, d.r] for d in discs]), noise=5.0)
    assert not edgefit.shading_evident(img, fit)


@pytest.mark.parametrize("dim", [0.0, 0.3])
def test_a_poor_held_shading_falls_back_to_the_full_shaded_fit(dim):
    # the fast path of shaded tracking holds the previous frame's shading and blur; if
    # the light changed (here held at 0 or 0.3 times the true shading), the held fit
    # converges but does not describe the band (DiscFit.poor: its truncated residual
    # above half the rejection threshold, measured 7.2 and 7.7 against 12 and 13), and
    # the full shaded fit must run instead (review 3, item 8)
    img = shaded_frame([PAIR[0]], albedo=(230.0,))
    start = np.array([[PAIR[0][0] + 0.05, PAIR[0][1] - 0.05, R, 150.0]])
    full = edgefit.fit_discs(img, start, shaded=True, noise=3.0)
    assert not full.poor
    same = edgefit.fit_discs(img, full.params, held=(full.shade, full.blur), **HELD_REFIT)
    np.testing.assert_array_equal(same.shade, full.shade)  # a good held fit is kept
    got = edgefit.fit_discs(img, full.params, held=(dim * full.shade, full.blur), **HELD_REFIT)
    assert not got.poor
    # the shading refitted from the frame, not the held one: the full fit's own (it
    # starts nearer, so stops a little elsewhere: measured 0.01 grey levels of the ~150
    # of |shade|, 1e-4 px), far from the held (a difference of 100 or more)
    np.testing.assert_allclose(got.shade, full.shade, atol=0.5)
    np.testing.assert_allclose(got.params[:, :3], full.params[:, :3], atol=0.01)


@pytest.mark.parametrize("distance", [75.0, 45.0])  # apart, overlapping
def test_model_blur_jacobian_matches_finite_differences(distance):
    # the blur column is analytic (the heat equation, and the curvature term's
    # blur^2 / 2r); here the model is re-evaluated at blur +- h.  Uniform discs: the
    # shading's own dependence on the blur (where a blurred pixel sees it) is left out
    # of the Jacobian, as its dependence on the geometry is
    p = np.array([[50.3, 40.7, 20.2, 190.0], [50.3 + distance, 41.9, 19.6, 150.0]])
    shade = None
    height = 0.9  # a pixel aspect other than 1
    xs, ys = np.meshgrid(np.arange(0.0, 140.0), np.arange(10.0, 75.0) * height)
    px, py = xs.ravel(), ys.ravel()
    sigma, h = 1.3, 1e-5
    _, jac = edgefit.model(
        px,
        py,
        p,
        40.0,
        (0, 1),
        1.0,
        height,
        jacobian=True,
        shade=shade,
        blur=sigma,
        blur_jacobian=True,
    )
    col = jac[:, 4 * 2]  # after (x, y, r, level) of each disc

    def at(s):
        return edgefit.model(px, py, p, 40.0, (0, 1), 1.0, height, shade=shade, blur=s)

    num = (at(sigma + h) - at(sigma - h)) / (2 * h)
    # the blurred coverage is smooth in the blur: a central difference is exact to
    # O(h^2) but for rounding (1e-16 * 200 / 1e-5 ~ 2e-9 grey levels per px) and the
    # pixels where the overlap's rule (which disc covers less) switches; 1e-6 of the
    # largest derivative is far above both and far below any real error
    err = np.abs(num - col)
    assert np.quantile(err, 0.999) < 1e-6 * np.abs(col).max()


@pytest.mark.parametrize("blurs", [(0.6, 1.4), (1.4, 0.6)])
def test_held_shading_refits_the_blur(blurs):
    # one frame's full shaded fit held on the next, whose blur changed (sigma 0.6 <-> 1.4
    # px): the fast path keeps the shading, re-fits the blur and stays accurate
    c = [PAIR[0]]
    start = np.array([[c[0][0] + 0.05, c[0][1] - 0.05, R, 150.0]])
    before = edgefit.fit_discs(
        shaded_frame(c, albedo=(230.0,), blur=blurs[0]), start, shaded=True, noise=3.0
    )
    img = shaded_frame(c, albedo=(230.0,), blur=blurs[1], seed=10)
    full = edgefit.fit_discs(img, start, shaded=True, noise=3.0)
    got = edgefit.fit_discs(img, before.params, held=(before.shade, before.blur), **HELD_REFIT)
    np.testing.assert_array_equal(got.shade, before.shade)  # the fast path, no fallback
    # the blur the full fit finds (0.60 and 1.48 px here): measured within 0.025 px over
    # seeds 0-2 (noise moves both fits); the blur held instead left the centre 0.40-0.76
    # px off.  0.1 px on the centre: the full fit's own error, measured up to 0.04 px
    assert abs(got.blur - full.blur) < 0.05
    assert abs(got.blur - before.blur) > 0.5
    assert np.abs(got.params[0, :2] - c[0]).max() < 0.1


@pytest.mark.parametrize("apart", [True, False])
def test_held_shading_holds_the_blur_of_overlapping_discs(apart):
    # the fast path re-fits the blur of discs apart, and holds it where their images
    # overlap (the front rim over the disc behind trades radius for blur: see
    # edgefit.fit_discs); here the held blur is the full fit's plus 0.2 px (the edge
    # variance of a box pixel 0.5 px wider than the 2.9 px that stood for this blur)
    c = [(45.0, 60.0), (115.0, 62.0)] if apart else [(60.0, 60.0), (92.0, 62.0)]
    img = shaded_frame(c)
    start = np.array([[x + 0.05, y - 0.05, R] for x, y in c])
    full = edgefit.fit_discs(img, start, shaded=True, noise=3.0)
    got = edgefit.fit_discs(img, full.params, held=(full.shade, full.blur + 0.2), **HELD_REFIT)
    np.testing.assert_array_equal(got.shade, full.shade)  # the fast path, no fallback
    if apart:  # back to the full fit's blur: measured 3e-4 px from it
        assert abs(got.blur - full.blur) < 0.05
    else:
        assert got.blur == full.blur + 0.2


@pytest.mark.slow
def test_held_shading_tracks_a_changing_blur_as_the_full_fit_does():
    # the reference beside the fast path: a pair apart, moving, its blur (sigma) rising
    # from 0.6 to 1.4 px and back over 16 frames, tracked (shading held from frame to
    # frame, the blur re-fitted) against the full shaded fit of every frame.  Measured:
    # the full fit within 0.079 px of the truth in every frame, the tracked centres within
    # 0.031 px; with the blur held too they were up to 0.58 px off (frames 3-7 and 12-13,
    # the held blur stale by 0.3-0.8 px sigma)
    n = 16
    sigma = np.concatenate([np.linspace(0.6, 1.4, n // 2), np.linspace(1.4, 0.6, n // 2)])
    truth = [
        np.array([(35.0 + 1.3 * i, 40.0 + 0.7 * i), (110.0 - 0.9 * i, 75.0 - 0.4 * i)])
        for i in range(n)
    ]
    frames = [
        Frame(i, i / 30, shaded_frame(c, seed=i, blur=b))
        for i, (c, b) in enumerate(zip(truth, sigma, strict=True))
    ]
    tracked = track_view(frames, ViewSettings(radius_px=R, n=2, marker=None))
    for f, c in zip(frames, truth, strict=True):
        full = locate(f.image, R, shaded=True).sort_values("x")[["x", "y"]].to_numpy()
        got = tracked[tracked.frame == f.index].sort_values("x_px")[["x_px", "y_px"]]
        # 0.15 px: the accuracy of a shaded fit to these frames (see the first test)
        assert np.abs(full - c).max() < 0.15
        assert np.abs(got.to_numpy() - c).max() < 0.15, f.index
