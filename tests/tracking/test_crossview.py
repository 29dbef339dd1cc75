"""Top-view names from the side view (crossview.name_top_rows), on analytic tracks."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.tracking.crossview import name_top_rows
from sedtrack.tracking.fuse import View

SCALE = 6000.0
SIDE = View("side", (320, 240), (SCALE, SCALE))
TOP = View("top", (320, 240), (SCALE, SCALE))
N = 30


def _side():
    """Heavy sphere (1) above and moving left of the light one (2), x from 0 to -6 px."""
    f = np.arange(N)
    rows = [
        pd.DataFrame(
            {
                "frame": f,
                "t": f / 30.0,
                "sphere": k,
                "x_px": 159.5 + (-0.2 * f if k == 1 else 0.0),
                "y_px": 119.5 - (38.0 if k == 1 else 0.0),
            }
        )
        for k in (1, 2)
    ]
    return pd.concat(rows, ignore_index=True)


def _top(swap_from: int, light_rim: float, origin_px: float = 7.0):
    """The linker's top tracks: names swapped from ``swap_from``; the top camera's x
    origin 7 px off the side camera's; the light sphere hidden in frame 0 (x equal)."""
    side = _side()
    rows = []
    for k in (1, 2):
        g = side[side.sphere == k]
        track = np.where(g.frame >= swap_from, 2 - k, k - 1)
        rows.append(
            pd.DataFrame(
                {
                    "frame": g.frame,
                    "t": g.t,
                    "track": track,
                    "x_px": g.x_px + origin_px,
                    "y_px": 119.5,
                    "rim": 1.0 if k == 1 else light_rim,
                    "quality": 0,
                    "true": k,
                }
            )
        )
    top = pd.concat(rows, ignore_index=True)
    hidden = (top.frame == 0) & (top.true == 2)
    top.loc[hidden, ["x_px", "y_px"]] = np.nan
    top.loc[(top.frame == 0), "track"] = np.where(top.true[top.frame == 0] == 1, 1, 0)
    return top


def test_swapped_linker_names_are_repaired_from_x():
    # equal rims: depth cannot decide, so frames 12 on are repaired by x alone (x apart
    # by 2.4 px and more); before frame 8 (x within 1.4 px: the assignments' costs
    # within AMBIGUOUS of each other) the linker's names, right there, are kept
    top = name_top_rows(_top(12, light_rim=1.0), _side(), SIDE, TOP, {0: 1, 1: 2})
    assert (top.sphere[top.frame >= 8] == top.true[top.frame >= 8]).all()
    early = (top.frame < 8) & (top.frame > 0)
    assert (top.sphere[early] == top.track[early] + 1).all()


def test_a_lone_disc_at_equal_x_is_the_higher_sphere():
    # frame 0: both spheres at the same x, the light one hidden below the heavy one,
    # and the linker named the visible disc track 1 (the light sphere's)
    top = name_top_rows(_top(N, light_rim=0.6), _side(), SIDE, TOP, {0: 1, 1: 2})
    first = top[top.frame == 0]
    assert (first.sphere[np.isfinite(first.x_px)] == 1).all()
    assert (first.sphere[~np.isfinite(first.x_px)] == 2).all()


def _stacked_pair(rims, linker):
    """Side: the heavy sphere (1) 38 px above the light one (2) at the same x, for N
    frames.  Top: both discs visible at that x, overlapping (centres 12 px apart in y),
    with visible rim fractions ``rims`` and linker tracks ``linker`` (rows in that
    order in every frame)."""
    f = np.arange(N)
    side = pd.concat(
        [
            pd.DataFrame(
                {
                    "frame": f,
                    "t": f / 30.0,
                    "sphere": k,
                    "x_px": 159.5,
                    "y_px": 119.5 - (38.0 if k == 1 else 0.0),
                }
            )
            for k in (1, 2)
        ],
        ignore_index=True,
    )
    top = pd.concat(
        [
            pd.DataFrame(
                {
                    "frame": f,
                    "t": f / 30.0,
                    "track": linker[m],
                    "x_px": 166.5,
                    "y_px": 113.5 + 12.0 * m,
                    "rim": rims[m],
                    "quality": 0,
                }
            )
            for m in (0, 1)
        ],
        ignore_index=True,
    )
    return side, top.sort_values(["frame", "y_px"], kind="stable").reset_index(drop=True)


@pytest.mark.parametrize("rims", [(1.0, 0.7), (0.7, 1.0)])
@pytest.mark.parametrize("linker", [(0, 1), (1, 0)])
def test_two_visible_overlapping_discs_are_named_by_their_rims(rims, linker):
    # x cannot tell them apart (equal x in both views); the top camera looks down, so
    # the disc with its whole rim (1.0) is in front, the higher sphere (1), and the
    # one 30 % hidden is the light sphere (2) below it, whatever the linker called them
    side, top = _stacked_pair(rims, linker)
    named = name_top_rows(top, side, SIDE, TOP, {0: 1, 1: 2})
    front = named.rim == 1.0
    assert (named.sphere[front] == 1).all() and (named.sphere[~front] == 2).all()
    assert front.sum() == N
