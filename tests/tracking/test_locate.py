"""Centre accuracy of :func:`sedtrack.tracking.locate` on exactly drawn frames.

Requirements (issue 6): radius 30 px, contrast >= 120 grey levels, no blur: centre RMS
error <= 0.02 px clean and <= 0.05 px at noise 5 grey levels, also touching (gap
<= 1 px).  Each case draws 12 frames with random sub-pixel positions and directions
and striped markers, so the requirement is tested with the markers reaching the rim.
"""

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.quality import Quality
from sedtrack.tracking import detect, edgefit
from sedtrack.tracking.locate import locate
from tests.tracking.frames import Disc, disc_coverage, draw

SHAPE = (200, 260)


def _pair(rng, gap, noise, seed, marker="stripe", front=None, levels=(200, 200)):
    x1, y1 = 95 + rng.random(), 100 + rng.random()
    a = rng.uniform(-np.pi, np.pi) if gap >= 0 else rng.uniform(-0.3, 0.3)
    x2, y2 = x1 + (60 + gap) * np.cos(a), y1 + (60 + gap) * np.sin(a)
    discs = [
        Disc(x1, y1, 30, levels[0], marker, rng.uniform(0, 180)),
        Disc(x2, y2, 30, levels[1], marker, rng.uniform(0, 180)),
    ]
    return draw(SHAPE, discs, 40, noise, seed, front=front), np.array([[x1, y1], [x2, y2]])


def _errors(df, truth):
    got = df[["x", "y"]].to_numpy()
    if np.nansum((got - truth) ** 2) > np.nansum((got[::-1] - truth) ** 2):
        got = got[::-1]
    return got - truth


@pytest.mark.slow
@pytest.mark.parametrize("noise, limit", [(0.0, 0.02), (5.0, 0.05)])
@pytest.mark.parametrize("gap", [25.0, 1.0, 0.3, 0.0])
def test_centre_rms_isolated_and_touching(rng, noise, limit, gap):
    errs = []
    for k in range(12):
        frame, truth = _pair(rng, gap, noise, k)
        df = locate(frame, 30.0)
        assert (df.quality & int(Quality.MISSING | Quality.FIT)).eq(0).all()
        errs.append(_errors(df, truth))
    rms = np.sqrt(np.mean(np.square(errs)))
    assert rms <= limit, f"centre RMS {rms:.4f} px > {limit}"


@pytest.mark.slow
def test_overlapping_discs_front_and_back(rng):
    # the top view of a tilted pair: centres 40 px apart, the second disc in front; the
    # back disc shows 2/3 of its rim.  Same limits as touching discs at noise 5.
    errs = []
    for k in range(8):
        frame, truth = _pair(rng, -20.0, 5.0, k, front=1, levels=(200, 170))
        df = locate(frame, 30.0)
        errs.append(_errors(df, truth))
        assert df.front.sum() == 1
        assert df.loc[df.front, "level"].iloc[0] == pytest.approx(170, abs=3)
    assert np.sqrt(np.mean(np.square(errs))) <= 0.05


def test_a_nearly_hidden_sphere_is_flagged_not_guessed():
    # centres 1.2 px apart: the back disc shows a crescent at most 1.2 px wide
    discs = [Disc(120.3, 100.6, 30, 200), Disc(121.5, 100.7, 30, 230)]
    df = locate(draw(SHAPE, discs, 40, 2.0, 1), 30.0)
    hidden = df[(df.quality & int(Quality.OCCLUDED | Quality.MISSING)) > 0]
    assert len(hidden) == 1 and hidden[["x", "y"]].isna().all(axis=None)
    seen = df.drop(hidden.index).iloc[0]
    # the one in front is either measured or flagged as possibly biased by the sliver
    assert np.hypot(seen.x - 121.5, seen.y - 100.7) < 0.05 or seen.quality & Quality.HIDING
    assert np.hypot(seen.x - 121.5, seen.y - 100.7) < 0.6  # at most half the separation


def test_a_crescent_of_three_pixels_is_measured():
    # 3 px apart: half the back rim is the crescent's outer edge, enough to fit it
    discs = [Disc(120.3, 100.6, 30, 200), Disc(123.1, 100.9, 30, 230)]
    df = locate(draw(SHAPE, discs, 40, 2.0, 1), 30.0).sort_values("x")
    assert df.quality.eq(int(Quality.CONTACT)).all()
    np.testing.assert_allclose(df[["x", "y"]], [[120.3, 100.6], [123.1, 100.9]], atol=0.05)


def test_fast_path_agrees_with_scipy_reference(rng):
    # no marker, no noise: both minimise the same objective, so they agree to well below
    # the required accuracy (1e-3 px)
    frame, truth = _pair(rng, 0.5, 0.0, 3, marker=None)
    start = np.column_stack([truth + 0.3, [30.4, 29.7]])
    fast = edgefit.fit_discs(frame, start)
    ref = edgefit.fit_discs_reference(frame, fast.params)
    assert np.abs(fast.params[:, :3] - ref.params[:, :3]).max() < 1e-3
    assert np.abs(fast.params[:, :2] - truth).max() < 2e-3


def test_blobs_opencv_and_scipy_agree(rng):
    frame, _ = _pair(rng, 0.5, 5.0, 4)
    lv = detect.levels(frame)
    mask = detect.foreground(frame, lv)
    fast = detect.blobs(mask, 2, 30.0)
    ref = detect.blobs(mask, 2, 30.0, reference=True)
    assert len(fast) == len(ref) == 1
    np.testing.assert_allclose(fast[0][0], ref[0][0], atol=0.6)  # closing kernels differ


def test_dark_discs_on_bright_background(rng):
    discs = [Disc(100.4, 90.2, 30, 40), Disc(161.0, 90.9, 30, 40)]
    df = locate(draw(SHAPE, discs, 220, 5.0, 2), 30.0)
    assert np.abs(_errors(df, np.array([[100.4, 90.2], [161.0, 90.9]]))).max() < 0.05


def test_missing_sphere_gives_a_flagged_row():
    df = locate(draw(SHAPE, [Disc(100.4, 90.2, 30)], 40, 5.0, 3), 30.0, n=2)
    assert len(df) == 2
    miss = df[df.quality & int(Quality.MISSING) > 0]
    assert len(miss) == 1 and miss.x.isna().all()


def test_empty_frame_gives_flagged_rows():
    df = locate(np.full(SHAPE, 40, np.uint8), 30.0, n=2)
    assert (df.quality == int(Quality.MISSING)).all() and df.x.isna().all()


def test_sphere_leaving_the_field_is_flagged():
    # half outside the left border: still located from its visible rim, flagged BORDER
    df = locate(draw(SHAPE, [Disc(8.3, 90.2, 30), Disc(150.0, 90.0, 30)], 40, 0.0), 30.0)
    edge = df[df.quality & int(Quality.BORDER) > 0]
    assert len(edge) == 1
    assert abs(edge.x.iloc[0] - 8.3) < 0.05


def test_wrong_radius_hint_is_detected():
    df = locate(draw(SHAPE, [Disc(100.4, 90.2, 30), Disc(170.0, 95.0, 30)], 40, 2.0), 24.0)
    assert (df.quality & int(Quality.RADIUS) > 0).all()
    assert np.allclose(df.r, 30.0, atol=0.05)  # the fitted radius is still right
    good = locate(draw(SHAPE, [Disc(100.4, 90.2, 30)], 40, 2.0), 30.5, n=1)
    assert not (good.quality & int(Quality.RADIUS)).any()


def test_tall_pixels_fields_of_an_interlaced_frame():
    # a field keeps every other row of whole pixels: row_step 2
    full = draw((400, 260), [Disc(100.37, 201.2, 30), Disc(161.1, 199.6, 30)], 40, 0.0)
    for parity in (0, 1):
        df = locate(full[parity::2], 30.0, row_step=2).sort_values("x")
        rows = df.y.to_numpy() * 2 + parity
        np.testing.assert_allclose(df.x, [100.37, 161.1], atol=0.02)
        np.testing.assert_allclose(rows, [201.2, 199.6], atol=0.02)


def test_pixel_aspect():
    # square-pixel world discs imaged with pixels 1.25 times as tall as wide
    frame = draw(
        (200, 260), [Disc(100.37, 81.2, 30), Disc(161.1, 79.6, 30)], 40, 0.0, pixel_height=1.25
    )
    df = locate(frame, 30.0, pixel_height=1.25).sort_values("x")
    np.testing.assert_allclose(df[["x", "y"]], [[100.37, 81.2], [161.1, 79.6]], atol=0.02)
    np.testing.assert_allclose(df.r, 30.0, atol=0.02)


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match="frame"):
        locate(np.zeros((4, 4, 3)), 30.0)
    with pytest.raises(ValueError, match="radius_px"):
        locate(np.zeros((40, 40)), -1.0)
    assert isinstance(locate(np.zeros((40, 40)), None, 1), pd.DataFrame)


def test_per_pixel_background_model(rng):
    # a strong left-right illumination gradient; the median of frames in which the
    # discs move more than a diameter recovers it, and the fit uses it pixel by pixel
    yy, xx = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    ramp = 30.0 + 0.3 * xx + 0.1 * yy
    frames, truth = [], []
    for k in range(9):
        x1, y1 = 40 + 15 * k + rng.random(), 50 + rng.random()
        cov = [(x1, y1), (x1 + 61.0, y1 + 70.3)]
        img = ramp.copy()
        for cx, cy in cov:
            c = disc_coverage(SHAPE, cx, cy, 30.0)
            img = img * (1 - c) + 230.0 * c
        frames.append(np.clip(np.rint(img + rng.normal(0, 2.0, SHAPE)), 0, 255).astype(np.uint8))
        truth.append(np.array(cov))
    model = detect.median_background(frames)
    errs = [
        _errors(locate(f, 30.0, background=model), t) for f, t in zip(frames, truth, strict=True)
    ]
    assert np.sqrt(np.mean(np.square(errs))) <= 0.05


def test_a_tracking_start_that_is_not_near_is_refitted_in_stages():
    # a start 2.5 px off claimed to be near (a sudden jump): without the staged refit
    # this fit ends 8 px off; a start too far for any band to see is flagged as poor
    frame, truth = _pair(np.random.default_rng(5), 0.5, 5.0, 9)
    for off, found in ((2.5, True), (5.0, False)):
        start = np.column_stack([truth + [[off, -off], [-off, off]], [30, 30], [200, 200]])
        fit = edgefit.fit_discs(
            frame, start, stages=(1.0,), band=1.5, tol=1e-3, noise=5.0, near=True
        )
        assert (np.abs(fit.params[:, :2] - truth).max() < 0.05) == found
        assert fit.poor != found


def test_fast_nonzero_matches_numpy(rng):
    from sedtrack.tracking.edgefit import _nonzero

    for density in (0.0, 0.01, 0.5):
        mask = (rng.random((37, 53)) < density).astype(np.uint8)
        got, want = _nonzero(mask), np.nonzero(mask)
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
