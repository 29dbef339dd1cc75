"""Edge rays (:mod:`sedtrack.tracking.rays`) and locate's quick route on one frame.

The frames are drawn by tests/tracking/frames.py (exact disc coverage), so the true
centres are known; the quick route is also compared with the whole search
(:func:`sedtrack.tracking.locate.find_discs`), an independent route to the same fit.
"""

import importlib

import numpy as np
import pandas as pd
import pytest

from sedtrack.tracking import background as bgm
from sedtrack.tracking import rays
from sedtrack.tracking.locate import locate
from tests.tracking.frames import Disc, draw

loc = importlib.import_module("sedtrack.tracking.locate")  # the function shadows the module

SHAPE = (200, 260)


def _pair(rng, gap, noise, seed, blur=0.0, front=None):
    x1, y1 = 95 + rng.random(), 100 + rng.random()
    a = rng.uniform(-np.pi, np.pi) if gap >= 0 else rng.uniform(-0.3, 0.3)
    x2, y2 = x1 + (60 + gap) * np.cos(a), y1 + (60 + gap) * np.sin(a)
    discs = [
        Disc(x1, y1, 30, 200, "stripe", rng.uniform(0, 180)),
        Disc(x2, y2, 30, 190, "stripe", rng.uniform(0, 180)),
    ]
    img = draw(SHAPE, discs, 40, noise, seed, blur=blur, front=front)
    return img, np.array([[x1, y1], [x2, y2]])


@pytest.mark.parametrize("noise", [0.0, 5.0])
def test_edge_circles_of_touching_discs_are_a_start_within_a_tenth_of_a_pixel(rng, noise):
    for k in range(6):
        img, truth = _pair(rng, 1.0, noise, k)
        start = np.column_stack([truth + rng.normal(0.0, 1.5, truth.shape), [32.0, 28.0]])
        got = rays.edge_circles(img, start, +1)
        assert got is not None
        circles, width = got
        # the start must be within edgefit.NEAR_LIMIT (0.25 px) of the fit; a tenth
        # leaves room for noise and the stripe where it reaches the rim
        assert np.abs(circles[:, :2] - truth).max() < 0.1
        assert np.abs(circles[:, 2] - 30.0).max() < 0.2
        assert width < rays.SHARP_WIDTH  # drawn sharp


@pytest.mark.parametrize("blur", [0.8, 1.5])
def test_blurred_rims_are_wider_than_sharp(rng, blur):
    img, truth = _pair(rng, 25.0, 3.0, 1, blur=blur)
    circles, width = rays.edge_circles(img, np.column_stack([truth, [30.0, 30.0]]), +1)
    assert width > rays.SHARP_WIDTH
    assert np.abs(circles[:, :2] - truth).max() < 0.1  # a symmetric blur moves no centre


def test_no_rim_no_circle():
    flat = np.full(SHAPE, 40, np.uint8)
    assert rays.edge_circles(flat, np.array([[100.0, 100.0, 30.0]]), +1) is None


def test_frame_level_is_the_background_under_the_spheres():
    # a linear gradient: the median of a square window centred on a pixel is that
    # pixel's level (the window's levels are symmetric about it), up to the 8-bit
    # mapping (a 256th of the range: 0.67 here) and the reduction.  Two touching discs
    # replace a fraction p <= 2 pi / 36 of a window 6 radii wide by levels above all
    # the others; at worst those pixels all lay below the centre's level, which moves
    # the median up by p x the window's span of levels (7.9 grey levels here)
    shape = (240, 360)
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    slope = 0.25
    grad = 60.0 + slope * xx
    img = grad.copy()
    centres = ((150.3, 120.2), (211.2, 120.7))
    for x, y in centres:
        img[np.hypot(xx - x, yy - y) < 30] = 230.0
    level = bgm.frame_level(img, 30.0)
    span = slope * bgm.FRAME_WINDOW * 30.0
    shift = 2 * np.pi / bgm.FRAME_WINDOW**2 * span
    # a window (a square 6 radii wide) that holds no disc pixel, with a pixel to spare
    reach = 0.5 * bgm.FRAME_WINDOW * 30.0 + 30.0 + 3.0
    far = np.min([np.maximum(abs(xx - x), abs(yy - y)) for x, y in centres], axis=0) > reach
    assert np.abs(level - grad)[far].max() < 1.0
    assert np.abs(level - grad).max() < shift + 1.0


def test_the_quick_route_answers_and_agrees_with_the_whole_search(rng):
    answered = 0
    for k in range(6):
        img, truth = _pair(rng, 1.0, 0.0, k)
        rows = loc.quick_discs(img, 30.0)
        if rows is None:
            continue
        answered += 1
        quick = loc.as_frame(rows)
        whole = loc.as_frame(loc.find_discs(img, 30.0))
        a, b = quick[["x", "y"]].to_numpy(), whole[["x", "y"]].to_numpy()
        if np.abs(a - truth).max() > np.abs(a[::-1] - truth).max():
            a = a[::-1]
        if np.abs(b - truth).max() > np.abs(b[::-1] - truth).max():
            b = b[::-1]
        # noiseless frames of the fit's own model (uniform sharp discs): each route
        # within the clean bound of issue 19 (0.005 px) of the truth, so of each other
        assert np.abs(a - truth).max() < 0.005
        assert np.abs(b - truth).max() < 0.01
        np.testing.assert_allclose(quick.r, 30.0, atol=0.005)
        assert set(quick.quality) == {8}  # CONTACT only
    assert answered >= 5


def test_overlapping_discs_go_to_the_whole_search(rng):
    img, _ = _pair(rng, -20.0, 5.0, 3, front=1)
    assert loc.quick_discs(img, 30.0) is None
    pd.testing.assert_frame_equal(locate(img, 30.0), loc.as_frame(loc.find_discs(img, 30.0)))


def test_a_disc_at_the_border_goes_to_the_whole_search():
    img = draw(SHAPE, [Disc(20.4, 100.2, 30, 200), Disc(150.3, 90.8, 30, 200)], 40, 2.0, 4)
    assert loc.quick_discs(img, 30.0) is None
    pd.testing.assert_frame_equal(locate(img, 30.0), loc.as_frame(loc.find_discs(img, 30.0)))
