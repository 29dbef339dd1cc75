"""Identities through contact and crossings, equal radii and grey levels (issue 6)."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.quality import Quality
from sedtrack.tracking.identity import Linker, heavy_first
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import Frame
from tests.tracking.frames import Disc, draw


def _det(x, y, r=30.0, level=200.0):
    return dict(x=x, y=y, r=r, level=level)


def test_linker_keeps_identities_through_a_crossing():
    # two equal discs pass through each other's position (top view of a pair falling
    # past one another): constant velocities make the crossing unambiguous
    link = Linker(2)
    for f in range(40):
        a, b = (100 + 3 * f, 100.0), (220 - 3 * f, 104.0)
        order = [b, a] if f % 2 else [a, b]  # detections come in either order
        ids, _ = link.assign(f, [_det(*p) for p in order])
        got = {int(i): p for i, p in zip(ids, order, strict=True)}
        if f == 0:
            first = {i: (p == a) for i, p in got.items()}
        assert all((got[i] == a) == first[i] for i in got)


def test_linker_breaks_exact_ties_the_same_way_every_time():
    # first frame, no prediction, two identical discs (a stacked pair seen from above):
    # every assignment costs the same; the choice must not depend on the process (it did,
    # through the iteration order of a set of tuples holding None)
    for order in ([_det(100, 100), _det(100, 100)], [_det(100, 100), _det(200, 100)]):
        ids, ambiguous = Linker(2).assign(0, order)
        assert ids.tolist() == [0, 1] and not ambiguous
    ids, _ = Linker(3).assign(0, [_det(100, 100), _det(100, 100)])
    assert ids.tolist() == [0, 1]


def test_linker_leaves_a_missing_disc_unassigned():
    link = Linker(2)
    link.assign(0, [_det(50, 50), _det(150, 50)])
    ids, _ = link.assign(1, [_det(51, 50), dict(x=np.nan, y=np.nan, r=np.nan, level=np.nan)])
    assert ids[1] == -1 and ids[0] >= 0


@pytest.mark.slow
def test_identities_never_swap_in_a_rolling_pair(rolling_pair):
    frames, truth = rolling_pair
    out = track_view(
        [Frame(i, i / 30, f) for i, f in enumerate(frames)], ViewSettings(radius_px=30.0)
    )
    out = out.assign(sphere=out.track.map(heavy_first(out)))
    for k, (cx, cy) in ((1, (0, 1)), (2, (2, 3))):
        g = out[out.sphere == k].sort_values("frame")
        assert np.abs(g.x_px.to_numpy() - truth[:, cx]).max() < 0.05
        assert np.abs(g.y_px.to_numpy() - truth[:, cy]).max() < 0.05


def test_heavy_is_the_faster_descending_track():
    t = np.arange(10) / 30.0
    df = pd.concat(
        [
            pd.DataFrame(dict(track=0, t=t, y_px=100 + 1.0 * np.arange(10))),
            pd.DataFrame(dict(track=1, t=t, y_px=50 + 3.0 * np.arange(10))),
        ]
    )
    assert heavy_first(df) == {1: 1, 0: 2}


def test_crossing_pair_in_the_top_view_with_occlusion():
    # the heavy sphere (in front) passes over the light one: equal radii and levels
    frames, truth = [], []
    for i in range(30):
        x1, x2 = 60.3 + 4.0 * i, 180.7 - 1.0 * i
        frames.append(draw((120, 260), [Disc(x2, 60.2, 30), Disc(x1, 61.0, 30)], 40, 3.0, i))
        truth.append((x1, x2))
    out = track_view(
        [Frame(i, i / 30, f) for i, f in enumerate(frames)],
        ViewSettings(radius_px=30.0, marker=None),
    )
    truth = np.array(truth)
    ok = np.isfinite(out.x_px)
    hiding = (out.quality & int(Quality.HIDING)) > 0
    assert hiding.sum() >= 1  # the frame where one sphere covers the other
    for tid, g in out[ok & ~hiding].groupby("track"):
        err = [
            min(abs(r.x_px - truth[r.frame, 0]), abs(r.x_px - truth[r.frame, 1]))
            for r in g.itertuples()
        ]
        assert max(err) < 0.1  # every measured centre is one of the two spheres
        which = [
            int(abs(r.x_px - truth[r.frame, 0]) > abs(r.x_px - truth[r.frame, 1]))
            for r in g.itertuples()
        ]
        assert len(set(which)) == 1, f"track {tid} swapped spheres"
