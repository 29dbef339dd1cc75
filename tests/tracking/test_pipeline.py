"""One camera's pipeline on interlaced frames: fields, their times and their rows."""

import cv2
import numpy as np
import pytest

from sedtrack.files.quality import Quality
from sedtrack.tracking.identity import heavy_first
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import Frame, read_frames
from tests.tracking.frames import Disc, draw

SHAPE = (240, 320)


def _scene(t):
    """Two discs falling at different speeds (px/s), touching horizontally at t = 0."""
    return [Disc(130.3, 60.2 + 300.0 * t, 30), Disc(191.1, 60.9 + 120.0 * t, 30)]


def test_interlaced_frames_are_tracked_field_by_field(tmp_path):
    # each frame: even rows seen at t, odd rows half a frame later (top field first)
    fps = 30.0
    for i in range(8):
        t = i / fps
        a = draw(SHAPE, _scene(t), 40, 2.0, i)
        b = draw(SHAPE, _scene(t + 0.5 / fps), 40, 2.0, 100 + i)
        frame = a.copy()
        frame[1::2] = b[1::2]
        cv2.imwrite(str(tmp_path / f"{i:06d}.png"), frame)
    out = track_view(
        read_frames(tmp_path, fps=fps, fields="top"), ViewSettings(radius_px=30.0, marker=None)
    )
    out = out.assign(sphere=out.track.map(heavy_first(out)))
    assert out.frame.nunique() == 16
    for k, (x0, y0, v) in ((1, (130.3, 60.2, 300.0)), (2, (191.1, 60.9, 120.0))):
        g = out[out.sphere == k].sort_values("t")
        np.testing.assert_allclose(g.t.diff().dropna(), 0.5 / fps, rtol=1e-9)
        np.testing.assert_allclose(g.x_px, x0, atol=0.05)
        np.testing.assert_allclose(g.y_px, y0 + v * g.t, atol=0.05)  # whole-frame rows


def test_a_sphere_leaving_the_field_gives_flagged_rows_not_a_crash():
    # the second disc runs out through the right border at 12 px per frame
    frames = [
        draw(SHAPE, [Disc(100.3, 120.2, 30), Disc(230.0 + 12.0 * i, 118.0, 30)], 40, 2.0, i)
        for i in range(14)
    ]
    out = track_view(
        [Frame(i, i / 30, f) for i, f in enumerate(frames)],
        ViewSettings(radius_px=30.0, marker=None),
    )
    assert len(out) == 2 * len(frames)
    staying = out.groupby("track").x_px.apply(lambda x: np.nanstd(x)).idxmin()
    gone = out[out.track != staying].sort_values("frame")
    q = gone.quality.to_numpy()
    assert (q & int(Quality.BORDER)).any()  # cut by the border on its way out
    assert (q[-3:] & int(Quality.MISSING)).all() and gone.x_px.iloc[-3:].isna().all()
    seen = gone[(gone.quality & int(Quality.MISSING | Quality.BORDER)) == 0]
    np.testing.assert_allclose(seen.x_px, 230.0 + 12.0 * seen.frame, atol=0.05)
    kept = out[out.track == staying]
    np.testing.assert_allclose(kept.x_px, 100.3, atol=0.05)


@pytest.mark.parametrize("drawn_front", [0, 1])
def test_depth_order_of_an_approach_from_apart_into_overlap(drawn_front):
    # disc 1 moves from a 6 px gap to a 20 px overlap with disc 0; the disc drawn in
    # front keeps its whole rim (1.0) and the one behind loses up to a quarter.  While
    # apart the fits' depth order means nothing and must not be carried into the
    # overlap (review 3, item 2).
    r = 30.0
    frames = []
    for i, gap in enumerate(np.linspace(6.0, -20.0, 27)):
        discs = [Disc(60.3, 70.2, r, 200.0), Disc(60.3 + 2 * r + gap, 71.1, r, 150.0)]
        frames.append(
            Frame(i, i / 30, draw((150, 200), discs, 40.0, 3.0, seed=i, front=drawn_front))
        )
    out = track_view(frames, ViewSettings(radius_px=r, n=2, marker=None))
    late = out[out.frame >= 12]  # overlaps of 6 px and more
    assert late.frame.nunique() == 15 and late.x_px.notna().all()
    for _, g in late.groupby("frame"):
        g = g.sort_values("x_px")  # row 0 is disc 0 (left), row 1 disc 1
        rims = g.rim.to_numpy()
        # the rim of the disc behind: 1 - arc hidden / 2 pi, at most 0.86 from 6 px overlap
        assert rims[drawn_front] == 1.0 and rims[1 - drawn_front] < 0.9
