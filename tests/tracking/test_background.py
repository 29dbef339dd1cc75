"""The per-pixel background, the contrast moments, the colour choice, the outcome checks.

Each against something independent: the trimmed median against its definition (a
masked median of the samples kept), the moments against the exact coverage of a disc
(tests.tracking.frames.disc_coverage) on a gradient background, the colour choice
against the contrast-to-noise ratios it ranks, the checks against the rules they state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.failures import ExperimentFailure
from sedtrack.tracking import background as bgm
from sedtrack.tracking import colour, moments, outcome
from sedtrack.tracking.video import Clip
from tests.tracking.frames import disc_coverage


def test_trimmed_median_is_the_median_of_the_samples_kept():
    rng = np.random.default_rng(1)
    stack = rng.normal(100.0, 3.0, (48, 20, 30)).astype(np.float32)
    stack[:15, 5:12, 5:12] -= 40.0  # a dark sphere over these pixels in 15 of 48 frames
    level, noise = bgm.temporal(stack, -1)
    plain, plain_noise = bgm.temporal(stack, 0)
    for y, x in ((8, 8), (0, 0), (15, 25)):
        s = stack[:, y, x]
        kept = s[-(s - plain[y, x]) <= bgm.TRIM * plain_noise[y, x]]
        assert level[y, x] == pytest.approx(np.median(kept), abs=1e-4)
    # the plain median of a pixel a dark sphere covers in 31 % of the frames reads dark
    assert plain[8, 8] < level[8, 8] - 0.5
    assert noise[8, 8] == pytest.approx(3.0, rel=0.3)  # the samples kept are the noise's


def test_noise_floor_covers_still_compression_blocks():
    stack = np.full((20, 32, 32), 100.0, np.float32)
    stack += np.random.default_rng(2).normal(0.0, 2.0, stack.shape).astype(np.float32)
    stack[:, :8, :8] = 100.0  # a block the codec left identical in every frame
    _, noise = bgm.temporal(stack)
    assert noise[:8, :8].min() > 1.0  # not 1/sqrt(12): a change there is no sphere


@pytest.mark.parametrize("blur_r", [(4.4, 1.0), (4.4, 1.26), (12.0, 1.0)])
def test_moments_of_a_disc_on_a_gradient(blur_r):
    r, spacing = blur_r
    shape = (80, 90)
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    level = (120.0 + 0.8 * xx - 0.5 * yy).astype(np.float32)  # uneven backlight
    x0, y0 = 41.3, 37.6
    cover = disc_coverage(shape, x0, y0, r, spacing)
    frame = level - 50.0 * cover
    dev = bgm.deviation(frame, level, np.ones(shape, np.float32), -1)
    x, y, rr, step = moments.measure(dev, np.ones(shape, np.float32), 43.0, 36.0, r, spacing)
    # exact coverage: the first moment is the centre, the zeroth the area (pi r^2 / s)
    assert (x, y) == pytest.approx((x0, y0), abs=0.02)
    assert rr == pytest.approx(r, abs=0.05)
    assert step == pytest.approx(50.0, rel=0.02)


def test_colour_choice_keeps_polarity_and_the_best_ratio():
    rng = np.random.default_rng(3)
    res = rng.normal(0.0, [3.0, 3.0, 6.0], (5000, 3))
    delta = np.array([-100.0, -120.0, -10.0])  # a red bead: dark in blue and green
    w = colour.best(delta, res, -1)
    assert np.dot(w, delta) < 0 and sum(w) > 0
    ratio = colour.contrast_to_noise(w, delta, res)
    assert ratio >= colour.contrast_to_noise(colour.LUMA, delta, res)
    for single in np.eye(3):
        assert ratio >= colour.contrast_to_noise(single, delta, res) - 1e-9


def test_decoded_size_and_rate_are_checked_against_the_file():
    clip = Clip((64, 64), 30.0, 10, False)
    with pytest.raises(ExperimentFailure, match=r"128, 96.*64 x 64"):
        outcome.check_clip(clip, "side", "side.mkv", (128, 96), 30.0)
    with pytest.raises(ExperimentFailure, match="frame_rate_hz = 25.*30"):
        outcome.check_clip(clip, "side", "side.mkv", (64, 64), 25.0)
    outcome.check_clip(clip, "side", "side.mkv", (64, 64), 29.97)  # within 1 %


def _tracks(found: int, frames: int = 10, t=None):
    q = np.where(np.arange(frames) < found, 0, 1)
    x = np.where(q == 0, 5.0, np.nan)
    return pd.DataFrame(
        dict(
            frame=np.arange(frames),
            t=t if t is not None else np.arange(frames) / 30.0,
            sphere=1,
            x_px=x,
            r_px=4.0,
            quality=q,
            reason="",
        )
    )


def test_a_sphere_missing_in_most_frames_fails():
    with pytest.raises(ExperimentFailure, match="40%"):
        outcome.require_spheres(_tracks(4), "side", every=True)
    with pytest.raises(ExperimentFailure, match="no sphere found"):
        outcome.require_spheres(_tracks(0), "side", every=True)
    assert outcome.require_spheres(_tracks(6), "side", every=True) == {1: 0.6}


def test_irregular_frame_times_are_said():
    assert outcome.timing_note(_tracks(10), "side") is None
    t = np.cumsum([0.0, 0.033, 0.033, 0.050, 0.033, 0.020, 0.033, 0.033, 0.033, 0.033])
    assert "variable frame rate" in outcome.timing_note(_tracks(10, t=t), "side")


@pytest.mark.parametrize("steadier", [0.8, 1.0])
def test_a_large_slow_sphere_is_not_taken_for_camera_shake(tmp_path, monkeypatch, steadier):
    """A steady camera; a bright disc filling a sixth of the frame rests, then falls
    (docs/tutorial.py's scene): registering the frames follows the disc, so they are
    not registered (at ``steadier`` 1.0 the shifts pass the steadiness test, and the
    disc showing in its own registered background undoes them), and the disc, in its
    own temporal background, is found against one level with its contrast's polarity."""
    import cv2

    from sedtrack.tracking import survey as sv
    from sedtrack.tracking.survey import survey

    monkeypatch.setattr(sv, "STEADIER", steadier)
    from tests.tracking.frames import Disc, draw

    path = tmp_path / "side.avi"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 5.0, (128, 240), False)
    rng = np.random.default_rng(0)
    plane = np.full((240, 128), 25.0)
    plane[:12] = 110.0  # the plane's edge: the only static structure
    for i in range(60):
        y = 50.0 + 120.0 * max(i - 30, 0) ** 2 / 29**2  # at rest for half the clip
        vw.write(draw((240, 128), [Disc(63.5, y, 38.0, 230)], plane, 2.0, int(rng.integers(1e6))))
    vw.release()
    found = survey(path, 1, 38.0)
    assert not found.background.register and not found.background.per_pixel, found.notes
    assert found.background.polarity == 1, found.notes
