"""Shaded, blurred spheres (a lamp beside the camera, optics that blur): edgefit's shaded fit.

The frames are drawn here, independently of the renderer and of the fit's model: a
matte sphere's grey level ``albedo (ambient + (1 - ambient) max(n . l, 0))`` (Lambert)
is averaged over 8 x 8 points per pixel, then blurred by a Gaussian (cv2.GaussianBlur,
sigma 0.8 px); the fit models the blur as a box pixel, so it is approximate here.
"""

import cv2
import numpy as np
import pandas as pd
import pytest

from sedtrack.tracking import edgefit, locate
from tests.tracking.frames import Disc, draw

SHAPE = (120, 160)
LIGHT = np.array([0.3, -1.0, 1.0]) / np.sqrt(2.09)  # column, row, towards the camera
R = 20.0


def shaded_frame(centres, albedo=(230.0, 200.0), ambient=0.35, background=25.0, noise=3.0,
                 seed=0):
    ss = 8
    off = (np.arange(ss) + 0.5) / ss - 0.5
    ys = (np.arange(SHAPE[0])[:, None] + off[None, :]).ravel()
    xs = (np.arange(SHAPE[1])[:, None] + off[None, :]).ravel()
    img = np.full((ys.size, xs.size), background)
    for (cx, cy), a in zip(centres, albedo, strict=True):
        u, v = (xs[None, :] - cx) / R, (ys[:, None] - cy) / R
        q = u * u + v * v
        w = np.sqrt(np.clip(1.0 - q, 0.0, None))
        lit = a * (ambient + (1 - ambient) * np.maximum(LIGHT[0] * u + LIGHT[1] * v
                                                         + LIGHT[2] * w, 0.0))
        img = np.where(q < 1.0, lit, img)
    img = img.reshape(SHAPE[0], ss, SHAPE[1], ss).mean(axis=(1, 3))
    img = cv2.GaussianBlur(img, (0, 0), 0.8)
    img = img + np.random.default_rng(seed).normal(0.0, noise, SHAPE)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


#: Two spheres touching (gap 1 px), the pair turned 60 degrees from vertical.
PAIR = [(80.0 - 20.5 * np.sin(np.radians(60)), 60.0 - 20.5 * np.cos(np.radians(60))),
        (80.0 + 20.5 * np.sin(np.radians(60)), 60.0 + 20.5 * np.cos(np.radians(60)))]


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
    # the uniform model's bias, measured: about 1 px in the centres, 2 px in the radius
    assert e_flat > 0.5 and r_flat > 1.0
    # camcorder sample (pair_camcorder): 0.05 px RMS; a Gaussian blur modelled as a box
    # pixel of the same variance, and noise 3 over ~800 band pixels, allow 0.15 px
    assert e < 0.15 and r < 0.15


def test_uniform_discs_keep_the_uniform_fit():
    discs = [Disc(60.3, 50.2, R, 200, "stripe", 30.0), Disc(101.1, 70.7, R, 180, "dot", 80.0)]
    img = draw(SHAPE, discs, 40, 5.0, seed=3)
    flat = locate(img, R, shaded=False)
    pd.testing.assert_frame_equal(locate(img, R), flat)  # None chose the uniform model
    forced = locate(img, R, shaded=True)  # a shaded fit of uniform discs finds no shading
    fit = edgefit.fit_discs(img, np.array([[d.x, d.y, d.r] for d in discs]), noise=5.0)
    shaded = edgefit.fit_discs(img, np.array([[d.x, d.y, d.r] for d in discs]), noise=5.0,
                               shaded=True)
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
