"""The test frames themselves: exact area coverage, checked independently."""

import numpy as np
import pytest

from tests.tracking.frames import disc_coverage


@pytest.mark.parametrize("cx, cy, r", [(50.3, 40.7, 30.0), (5.3, 40.7, 30.0), (60.0, 50.0, 0.4)])
def test_total_area_is_pi_r2_inside_the_frame(cx, cy, r):
    cov = disc_coverage((100, 120), cx, cy, r)
    inside = cx - r > -0.5 and cy - r > -0.5
    if inside:  # round-off only
        assert cov.sum() == pytest.approx(np.pi * r * r, rel=1e-12)
    # four areas up to pi r^2 ~ 3e3 are combined per pixel: round-off ~ 4 * 3e3 * 2.2e-16
    assert cov.min() >= -1e-11 and cov.max() <= 1 + 1e-11


def test_matches_heavy_supersampling():
    # 64 x 64 samples per pixel: a pixel's sampled fraction is within about one sample row
    # (1/64) of the truth where the edge crosses it, so 3e-3 is a loose bound for the mean
    ss = 64
    s = (np.arange(ss) + 0.5) / ss - 0.5
    yy = (np.arange(60)[:, None] + s).ravel()
    xx = (np.arange(70)[:, None] + s).ravel()
    sampled = (xx[None, :] - 33.3) ** 2 + (yy[:, None] - 29.6) ** 2 < 20.0**2
    sampled = sampled.reshape(60, ss, 70, ss).mean(axis=(1, 3))
    exact = disc_coverage((60, 70), 33.3, 29.6, 20.0)
    assert np.abs(sampled - exact).max() < 3e-3


def test_tall_pixels_cover_the_same_world_area():
    # a pixel h times taller: the fractions sum to the disc's area in pixel units pi r^2 / h
    cov = disc_coverage((60, 120), 60.2, 30.3, 25.0, pixel_height=2.0)
    assert cov.sum() == pytest.approx(np.pi * 25.0**2 / 2.0, rel=1e-12)
