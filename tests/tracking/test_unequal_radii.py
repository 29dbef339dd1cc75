"""Unequal spheres: each sphere's radius is checked against its own hint (issue 6 review).

The radius hint of a view is radius_m x scale for each sphere; a fit is RADIUS-flagged
only when no sphere has its radius, and the folder's radius check compares each
sphere's median fitted radius with its own hint, not with the mean of the two.
"""

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.quality import Quality
from sedtrack.tracking.fuse import View
from sedtrack.tracking.locate import locate
from sedtrack.tracking.run import _calibrated, _radius_check
from tests.tracking.frames import Disc, draw

FRAME = draw((160, 240), [Disc(70.3, 80.2, 20.0), Disc(150.6, 79.7, 32.0)], 40.0, 3.0, 5)


def test_each_disc_is_checked_against_the_nearest_hint():
    got = locate(FRAME, (20.0, 32.0))
    assert (got.quality & int(Quality.RADIUS) == 0).all()
    np.testing.assert_allclose(np.sort(got.r), [20.0, 32.0], atol=0.05)
    # one hint, the mean of the two, is 20 % from each: both flagged
    assert (locate(FRAME, 26.0).quality & int(Quality.RADIUS) > 0).all()


def _tracks(r1, r2, key="sphere", ids=(1, 2)):
    """Three frames of each sphere (``key`` "sphere") or linker track ("track")."""
    return pd.DataFrame({key: np.repeat(ids, 3), "r_px": np.repeat([r1, r2], 3)})


def test_radius_check_per_sphere():
    ok = _radius_check(_tracks(20.0, 32.0), {1: 20.0, 2: 32.0})
    assert ok["ok"] and ok["spheres"]["2"]["fitted_px"] == 32.0
    swapped = _radius_check(_tracks(32.0, 20.0), {1: 20.0, 2: 32.0})
    assert not swapped["ok"] and swapped["hint_px"] in (20.0, 32.0)


def test_a_sphere_the_view_never_located_is_no_radius_error():
    """The top view of a vertical pair sees one sphere (the other is DEPTH): its radius
    checks out, the hidden one is 'not seen', not 'fitted NaN px: check experiment.toml'."""
    tracks = _tracks(20.0, np.nan)
    got = _radius_check(tracks, {1: 20.0, 2: 20.0})
    assert got["ok"] and not got["spheres"]["2"]["seen"] and got["fitted_px"] == 20.0
    wrong = _radius_check(_tracks(25.0, np.nan), {1: 20.0, 2: 20.0})
    assert not wrong["ok"] and wrong["fitted_px"] == 25.0
    assert not _radius_check(_tracks(np.nan, np.nan), {1: 20.0, 2: 20.0})["ok"]


def test_top_scale_from_unequal_radii_matches_tracks_by_size():
    view = View("top", (240, 160), (5000.0, 5000.0))
    tracks = _tracks(32.0, 20.0, key="track", ids=(0, 1))
    got = _calibrated(view, tracks, {1: 4e-3, 2: 6.4e-3})  # 20 and 32 px at 5000 px/m
    assert got.scale_px_per_m == pytest.approx((5000.0, 5000.0))


@pytest.mark.parametrize("seen", [(32.0, np.nan), (np.nan, 32.0), (20.0, np.nan)])
def test_top_scale_from_the_one_sphere_the_view_located(seen):
    """A vertical pair seen from above: one track has no radius (review 3, item 4).  The
    seen one is the sphere whose radius at the file's scale is nearest its own, so the
    scale is exact (20 px is the 4 mm sphere, 32 px the 6.4 mm one, at 5000 px/m), not
    off by the ratio of the radii (8000 or 3125 px/m)."""
    view = View("top", (240, 160), (5000.0, 2500.0))
    got = _calibrated(view, _tracks(*seen, key="track", ids=(0, 1)), {1: 4e-3, 2: 6.4e-3})
    assert got.scale_px_per_m == pytest.approx((5000.0, 2500.0))


def test_top_scale_from_radius_when_the_file_scale_is_wrong():
    """Both spheres seen, the file's scale twice the true one (40 and 64 px expected for
    20 and 32 px fitted): both fitted radii are nearest the 4 mm sphere's 40 px, yet the
    one-to-one match keeps the larger track the larger sphere."""
    view = View("top", (240, 160), (10000.0, 10000.0))
    got = _calibrated(view, _tracks(20.0, 32.0, key="track", ids=(0, 1)), {1: 4e-3, 2: 6.4e-3})
    assert got.scale_px_per_m == pytest.approx((5000.0, 5000.0))
