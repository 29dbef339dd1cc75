"""Top-view identities from the side view, through the x coordinate both cameras see.

The linker (:mod:`~sedtrack.tracking.identity`) follows each top-view disc by motion
and appearance, but two equal spheres seen from above overlap for most of a roll
round each other: one hides the other, a disc is lost and found again, and motion
alone can hand the visible disc to the wrong track.  The side view sees both spheres
apart, so once the clocks are matched (:func:`~sedtrack.tracking.fuse.synchronise`)
it says, at every top frame's instant, where each sphere is in x (docs/architecture.md:
image column = +x in both views) and which one is higher (z).

Each top frame's discs are named by the assignment whose x agrees best with the side
view's, the cameras' x origins matched by the median difference over the run
(:func:`name_top_rows`).  When x cannot tell them apart (the assignments' costs closer
than :data:`~sedtrack.tracking.identity.AMBIGUOUS`, in units of :data:`X_TOL_PX`
top-view pixels), depth decides: the top camera looks down, so of two overlapping
images the one in front (more of its rim visible) is the higher sphere.  A frame where
neither rule decides (discs apart in y at equal x: a crossing, which motion
continuity follows) keeps the linker's names, and its IDENTITY flag if it set one.
"""

from __future__ import annotations

from itertools import permutations

import numpy as np
import pandas as pd

from sedtrack.tracking.identity import AMBIGUOUS

#: Position tolerance (top-view pixels) of the x comparison: the top view's x of
#: overlapping shaded discs is off by up to about half a pixel (pair_camcorder).
X_TOL_PX = 1.0
#: Visible rim fractions closer than this do not say which disc is in front.
RIM_MARGIN = 0.05


def _side_at(
    side: pd.DataFrame, t: np.ndarray, side_view
) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
    """Each side sphere's x and z in metres at instants ``t``: ({sphere: x}, {sphere: z}),
    NaN outside its track (a sphere seen in fewer than two frames is NaN throughout)."""
    xs, zs = {}, {}
    for k, g in side.groupby("sphere"):
        g = g[np.isfinite(g.x_px)].sort_values("t")
        for out, v in zip(
            (xs, zs), side_view.world(g.x_px.to_numpy(), g.y_px.to_numpy()), strict=True
        ):
            out[int(k)] = (
                np.interp(t, g.t, v, left=np.nan, right=np.nan)
                if len(g) >= 2
                else np.full(len(t), np.nan)
            )
    return xs, zs


def name_top_rows(
    top: pd.DataFrame, side: pd.DataFrame, side_view, top_view, mapping: dict[int, int]
) -> pd.DataFrame:
    """``top`` with a ``sphere`` for every row, from the side view (see module doc).

    Parameters
    ----------
    top : DataFrame
        Top tracks (``frame, t, track, x_px, y_px, rim, quality``), ``t`` already on the
        side camera's clock (synchronised).
    side : DataFrame
        Side tracks with ``sphere`` (1 heavy, 2 light), ``t, x_px, y_px``.
    side_view, top_view : fuse.View
        Camera geometry.
    mapping : dict
        {top track: sphere} for the whole run (:func:`fuse.synchronise`): the names
        kept where a frame cannot be decided, and the match of the cameras' x origins.

    Returns
    -------
    DataFrame
        ``top`` with ``sphere``.
    """
    top = top.assign(sphere=top.track.map(mapping).fillna(0).astype(int))
    spheres = sorted(side.sphere.unique())
    if len(spheres) != 2 or top.empty:
        return top
    t = top.t.to_numpy()
    xs, zs = _side_at(side, t, side_view)
    xt = top_view.world(top.x_px.to_numpy(), top.y_px.to_numpy())[0]
    own = np.array([xs[s][i] if s in xs else np.nan for i, s in enumerate(top.sphere)])
    diff = xt - own
    origin = float(np.nanmedian(diff)) if np.isfinite(diff).any() else 0.0
    tol = X_TOL_PX / top_view.scale_px_per_m[0]
    sphere = top.sphere.to_numpy().copy()
    rim = top.rim.to_numpy() if "rim" in top else np.ones(len(top))
    for idx in top.groupby("frame").indices.values():
        i0 = idx[0]
        seen = [i for i in idx if np.isfinite(xt[i])]
        if not seen or not all(np.isfinite(xs[s][i0]) for s in spheres):
            continue
        costs = {
            perm: sum((xt[i] - origin - xs[s][i0]) ** 2 for i, s in zip(seen, perm, strict=True))
            for perm in permutations(spheres, len(seen))
        }
        ranked = sorted(costs, key=costs.get)
        best = ranked[0]
        if (costs[ranked[1]] - costs[best]) / tol**2 < AMBIGUOUS:
            best = _by_depth(seen, idx, rim, {s: zs[s][i0] for s in spheres})
        if best is None:  # e.g. discs apart in y with equal x: motion decided them
            continue
        names = dict(zip(seen, best, strict=True))
        rest = [s for s in spheres if s not in best]
        for i in idx:
            sphere[i] = names[i] if i in names else (rest.pop(0) if rest else sphere[i])
    return top.assign(sphere=sphere)


def _by_depth(seen, idx, rim, z) -> tuple[int, ...] | None:
    """Names of the visible discs ``seen`` by depth: the disc in front is the higher
    sphere; None when the rims do not say which disc is in front."""
    high, low = (
        sorted(z, key=lambda s: -z[s]) if np.isfinite(list(z.values())).all() else (None, None)
    )
    if high is None:
        return None
    if len(seen) == 1:
        hidden = [i for i in idx if i not in seen]
        return (high,) if hidden else None
    a, b = seen
    if abs(rim[a] - rim[b]) < RIM_MARGIN:
        return None
    return (high, low) if rim[a] > rim[b] else (low, high)
