"""Side and top tracks to the pair table: identities, synchronisation, scale, 3-D geometry.

Both cameras see the world x coordinate (docs/architecture.md: image column = +x in both),
so the top camera's clock offset is the shift that best superposes its x(t) on the
side camera's, for the assignment of top tracks to spheres that fits best
(:func:`synchronise`); then each top frame's discs are named from the side view
(:func:`crossview.name_top_rows`).  The side view gives x and z, the top view y.

The offset used is experiment.toml's unless x contradicts it (:func:`offset_used`): the
fitted correction must exceed the recorded offset's uncertainty (its
``time_offset_sigma_s``, else half a top frame) by three of its own standard errors.
Why the record is kept otherwise: a pair that turns slowly moves its x by a fraction
of a pixel per frame, so a few hundredths of a pixel of top-view x error where the
discs overlap (a sphere partly hidden behind the other) weighs as much as a shift of
a large part of a frame, and the x mismatch hardly changes with the offset: an x
error that follows the motion looks like a clock offset, and no error bar computed
from the data alone can see it.  The recorded offset therefore stands unless x
contradicts it clearly (tests/tracking/test_fuse.py checks both cases).

Geometry, from the 3-D centres r1 (heavy) and r2 (light), d = r2 - r1, and h the run's median
horizontal direction of d: ``theta = atan2(d.h, -d_z)`` (the line of centres from gravity, 0 with
the heavy sphere straight above, positive towards h), ``gap = |d| - (a1 + a2)`` and
``xi = 2 gap / (a1 + a2)`` (docs/model.md, "Scales and parameters": xi = s - 2).  Rotation angles
are about the normal of the plane of motion ``n = h x z``, positive in the sense of increasing theta
(docs/architecture.md).  The side camera's image angle is a rotation about +y, so
``phi = -sign(h_x) * angle``, zeroed at the first measured frame; rows whose plane of motion is more
than 10 degrees off the side view get PLANE.  A row whose top-view y is unavailable (occluded,
missing, no top video) gets DEPTH and y NaN; its theta and gap are computed as if the pair lay in
the run's plane of motion (the median azimuth psi of the rows with y, so dy = dx tan psi; the side
view's plane, dy = 0, without any), and are NaN when that plane is within 30 degrees of facing the
side camera (:data:`MIN_COS_PSI`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy.interpolate import make_smoothing_spline

from sedtrack.files.quality import Quality
from sedtrack.files.schema import PAIR
from sedtrack.tracking import crossview

#: Plane of motion further than this from the side view's plane: PLANE flag (degrees).
MAX_PLANE_DEG = 10.0
#: A DEPTH row (no y) is placed in the run's plane of motion only while that plane's
#: azimuth psi has |cos psi| at least this (within 60 degrees of the side view's
#: plane); nearer face-on the side view's dx = d_h cos psi says too little about the
#: horizontal separation d_h, and theta and gap are NaN.
MIN_COS_PSI = 0.5
#: Track rows left out of the synchronisation.
UNRELIABLE = int(
    Quality.MISSING
    | Quality.OCCLUDED
    | Quality.BORDER
    | Quality.RADIUS
    | Quality.FIT
    | Quality.IDENTITY
)
#: Visible rim fraction below which a row is left out of the synchronisation.
FULL_RIM = 0.98
#: A disc whose image overlaps another's deeper than this fraction of its radius is
#: left out of the synchronisation: the rim it shares with the disc behind sits on
#: that disc's shading, not on the background, and its x is biased; the bias grows with
#: the overlap, and half a radius keeps a margin below where it becomes noticeable.
DEEP_OVERLAP = 0.5


@dataclass(frozen=True)
class View:
    """Where a camera's pixels sit in the world (orthographic, docs/architecture.md).

    ``scale_px_per_m`` is (column, row) pixels per metre; ``centre_m`` the world point
    at the frame centre, pixel ((width - 1)/2, (height - 1)/2); ``time_offset_s`` the
    experiment time of the container's time 0 and ``time_offset_sigma_s`` its stated
    uncertainty (None: not stated).
    """

    name: str
    resolution: tuple[int, int]
    scale_px_per_m: tuple[float, float]
    centre_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time_offset_s: float = 0.0
    time_offset_sigma_s: float | None = None

    def __post_init__(self):
        if self.name not in ("side", "top"):
            raise ValueError(f"name: must be 'side' or 'top', got {self.name!r}")
        if not all(s > 0 for s in self.scale_px_per_m):
            raise ValueError(f"scale_px_per_m: must be > 0, got {self.scale_px_per_m}")

    def world(self, col, row):
        """(x, second coordinate) in metres: z for the side view, y for the top view."""
        w, h = self.resolution
        sx, sy = self.scale_px_per_m
        x = self.centre_m[0] + (np.asarray(col) - (w - 1) / 2) / sx
        other = self.centre_m[2] if self.name == "side" else self.centre_m[1]
        return x, other - (np.asarray(row) - (h - 1) / 2) / sy


def scale_from_radius(tracks: pd.DataFrame, radii_m: dict[int, float]) -> float:
    """Column pixels per metre from the median fitted radius of each sphere."""
    est = [
        np.nanmedian(g.r_px) / radii_m[s]
        for s, g in tracks.groupby("sphere")
        if s in radii_m and np.isfinite(g.r_px).any()
    ]
    if not est:
        raise ValueError("scale_from_radius: no fitted radius to calibrate from")
    return float(np.mean(est))


def _series(tracks: pd.DataFrame, key: str, col: str) -> dict[int, tuple[np.ndarray, ...]]:
    out = {}
    for k, g in tracks.groupby(key):
        g = g[np.isfinite(g[col])].sort_values("t")
        out[k] = (g.t.to_numpy(), g[col].to_numpy())
    return out


@dataclass(frozen=True)
class Sync:
    """The top camera's clock offset found from x (:func:`synchronise`).

    ``offset_s`` (NaN when x does not fix it) is the correction to the recorded offset
    (top experiment time = its own time + recorded + correction) and ``sigma_s`` its
    standard error (inf when the mismatch has no curvature there); ``spheres`` names the
    sphere of each top track; ``rms_m`` is the x mismatch at the offset.
    """

    offset_s: float
    sigma_s: float
    spheres: dict[int, int]
    rms_m: float


def synchronise(
    side: pd.DataFrame,
    top: pd.DataFrame,
    side_view: View,
    top_view: View,
    max_offset_s: float | None = None,
) -> Sync:
    """Top-camera clock offset and the sphere number of each top track.

    Minimises, over the offset tau (top experiment time = its own time + tau) and the
    assignment of top tracks to spheres, the variance of the difference between each
    top sample's x and the side view's x at the same instant (which ignores their
    mean: the cameras' x origins may disagree), over the differences within three
    robust standard deviations of their median (which ignores a minority of wrong
    rows).  The side view's x(t) is a smoothing spline of its samples
    (:func:`scipy.interpolate.make_smoothing_spline`, :data:`SMOOTH_SAMPLES`), so each
    difference holds one top sample's noise at every tau; interpolating between
    noisy samples would weigh two of them by an amount that changes with tau's
    fraction of a frame, and pull tau towards half frames.  Rows flagged
    :data:`UNRELIABLE`, with less than :data:`FULL_RIM` of the rim visible (a disc
    partly hidden is fitted less well), or overlapping another disc of their frame
    deeper than :data:`DEEP_OVERLAP` of the radius, are left out.  A coarse grid of
    quarter frames finds the minimum; a parabola fitted to the variance of the
    differences kept there, on a fine grid of ± two steps, refines it.

    The standard error of tau is the larger of two: that of a least-squares fit of one
    parameter (with that variance m0 + a (tau - tau0)^2 over N differences, sqrt(m0 /
    (N a)), times sqrt((1 + rho) / (1 - rho)) for differences correlated from sample to
    sample, rho their lag-1 autocorrelation clipped to [0, 0.95]), and a delete-a-block
    jackknife's (:data:`JACKKNIFE_BLOCKS`), which also sees an x error that lasts many
    frames (where the discs overlap in the top view).  tau is NaN when x does not vary
    enough to fix it, or fixes it only to more than a frame period.
    """
    all_spheres, all_tracks = sorted(side.sphere.unique()), sorted(top.track.unique())
    nan = Sync(np.nan, np.inf, _complete({}, all_tracks, all_spheres), np.nan)
    side, top = (
        df[
            ((df.quality & UNRELIABLE) == 0)
            & (df.get("rim", 1.0) >= FULL_RIM)
            & ~_deeply_overlapped(df, view)
        ]
        for df, view in ((side, side_view), (top, top_view))
    )
    sx = _splines(_series(side.assign(xm=side_view.world(side.x_px, side.y_px)[0]), "sphere", "xm"))
    tx = _series(top.assign(xm=top_view.world(top.x_px, top.y_px)[0]), "track", "xm")
    spheres, tracks = sorted(sx), sorted(tx)
    if not spheres or not tracks:
        return nan
    t_all = np.concatenate([v[0] for v in sx.values()])
    period = np.median(np.diff(np.unique(t_all))) if len(np.unique(t_all)) > 1 else 1.0
    span = t_all.max() - t_all.min()
    limit = 0.5 * span if max_offset_s is None else max_offset_s
    step = period / 4
    best = (np.inf, 0.0, {}, 0.0)
    perms = [dict(zip(tracks, p, strict=False)) for p in _perms(spheres, len(tracks))]
    for mapping in perms:
        # half the samples compared without an offset must stay compared
        need = 0.5 * len(_differences(sx, tx, mapping, 0.0))
        # whole frames over the range, then quarter frames around the best of them
        coarse = np.arange(-limit, limit + period / 2, period)
        errs = np.array([_mismatch(sx, tx, mapping, tau, need) for tau in coarse])
        if not np.isfinite(errs).any():
            continue
        taus = coarse[int(np.nanargmin(errs))] + step * np.arange(-4, 5)
        errs = np.array([_mismatch(sx, tx, mapping, tau, need) for tau in taus])
        i = int(np.nanargmin(errs)) if np.isfinite(errs).any() else 4
        if errs[i] < best[0]:
            best = (errs[i], taus[i], mapping, need)
    err, tau, mapping, need = best
    mapping = _complete(mapping, all_tracks, all_spheres)
    spread = np.sqrt(np.mean([np.nanvar(v[1]) for v in sx.values()]))
    if not np.isfinite(err) or spread < 2.0 / side_view.scale_px_per_m[0]:
        return replace(nan, spheres=mapping)
    # the refinement compares the same samples at every tau: those kept at the grid's best
    kept = _inliers(_differences(sx, tx, mapping, tau))
    fine = tau + np.linspace(-2 * step, 2 * step, 17)
    rows = [_differences(sx, tx, mapping, f) for f in fine]
    ok = np.array([r.size == kept.size for r in rows])
    if ok.sum() < 5:
        return Sync(float(tau), np.inf, mapping, float(np.sqrt(err)))
    d = np.array([r[kept] for r, good in zip(rows, ok, strict=True) if good])  # (tau, sample)
    centre, curv = _vertex(fine[ok] - tau, d)
    if not (curv > 0 and abs(centre) <= 2 * step):
        return Sync(float(tau), np.inf, mapping, float(np.sqrt(err)))
    # delete-a-block jackknife over JACKKNIFE_BLOCKS blocks of consecutive samples: an
    # x error that lasts (discs overlapping in the top view) counts as it does
    blocks = np.array_split(np.arange(d.shape[1]), JACKKNIFE_BLOCKS)
    drop = [np.setdiff1d(np.arange(d.shape[1]), b) for b in blocks]
    jack = np.array([_vertex(fine[ok] - tau, d[:, k])[0] for k in drop])
    n = len(blocks)
    sigma_jack = float(np.sqrt((n - 1) / n * np.sum((jack - jack.mean()) ** 2)))
    at = _differences(sx, tx, mapping, tau + centre)
    at = at[kept] if at.size == kept.size else at[_inliers(at)]
    err = float(np.var(at))
    dev = at - at.mean()
    den = float(dev[:-1] @ dev[:-1])
    rho = float(np.clip(dev[:-1] @ dev[1:] / den, 0.0, 0.95)) if den > 0 else 0.0
    sigma_fit = float(np.sqrt(err / (at.size * curv) * (1 + rho) / (1 - rho)))
    sigma = max(sigma_fit, sigma_jack)
    if sigma > period:  # not even to a frame: x does not fix it (a slow, nearly flat x)
        return replace(nan, spheres=mapping)
    return Sync(float(tau + centre), sigma, mapping, float(np.sqrt(err)))


#: Blocks of the jackknife that gives the offset's standard error (:func:`synchronise`).
JACKKNIFE_BLOCKS = 10


def _vertex(taus: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """The vertex and curvature a of the parabola fitted to var(d) against tau (rows of
    ``d`` are the differences at each tau): var ≈ m0 + a (tau - vertex)²."""
    a, b, _ = np.polyfit(taus, np.var(d, axis=1), 2)
    return (-b / (2 * a), a) if a > 0 else (0.0, 0.0)


def _deeply_overlapped(df: pd.DataFrame, view: View) -> np.ndarray:
    """Rows whose disc overlaps another of the same frame deeper than
    :data:`DEEP_OVERLAP` times its radius (distances in metres: any pixel aspect)."""
    x, v = view.world(df.x_px.to_numpy(), df.y_px.to_numpy())
    r = df.r_px.to_numpy() / view.scale_px_per_m[0]
    frame = df.frame.to_numpy()
    deep = np.zeros(len(df), bool)
    for idx in pd.Series(np.arange(len(df))).groupby(frame).indices.values():
        for i in idx:
            d = np.hypot(x[idx] - x[i], v[idx] - v[i])
            depth = r[idx] + r[i] - d
            deep[i] = bool(np.any((depth > DEEP_OVERLAP * r[i]) & (idx != i)))
    return deep


def _complete(mapping: dict, tracks, spheres) -> dict:
    """Give the top tracks left out of the matching the spheres left over, in order."""
    free = [s for s in spheres if s not in mapping.values()]
    out = dict(mapping)
    for t in tracks:
        if t not in out and free:
            out[t] = free.pop(0)
    return {int(k): int(v) for k, v in out.items()}


def _perms(items, k):
    from itertools import permutations

    return list(permutations(items, k))


#: Bandwidth B of the side view's smoothing spline in samples: its penalty λ = (B h)⁴/h
#: for samples h apart gives an equivalent kernel about B samples wide (Silverman 1984).
#: One sample: the spline's variance hardly changes between samples (the offset's
#: standard error matches the scatter of 40 noisy repeats, tests/tracking/test_fuse.py),
#: while two samples already bias the offset of an exact, curved track by 0.08 frame.
SMOOTH_SAMPLES = 1.0


def _splines(series: dict) -> dict:
    """Each side series (t, x) with a smoothing spline of x(t) (None under 5 samples)."""
    out = {}
    for k, (t, x) in series.items():
        spline = None
        if len(t) >= 5:
            h = float(np.median(np.diff(t)))
            spline = make_smoothing_spline(t, x, lam=(SMOOTH_SAMPLES * h) ** 4 / h)
        out[k] = (t, x, spline)
    return out


def _differences(sx, tx, mapping, tau) -> np.ndarray:
    """Each top sample's x minus the side spline's at its instant + tau, where a side
    sample lies within one side frame of that instant (no interpolation across gaps)."""
    diffs = [np.empty(0)]
    for track, sphere in mapping.items():
        ts, _, spline = sx[sphere]
        tt, xt = tx[track]
        if spline is None or len(tt) < 3:
            continue
        tq = tt + tau
        j = np.clip(np.searchsorted(ts, tq), 1, len(ts) - 1)
        near = np.minimum(np.abs(ts[j] - tq), np.abs(ts[j - 1] - tq))
        inside = (tq >= ts[0]) & (tq <= ts[-1]) & (near <= 1.01 * np.median(np.diff(ts)))
        if inside.sum() >= 3:
            diffs.append(xt[inside] - spline(tq[inside]))
    return np.concatenate(diffs)


def _inliers(d: np.ndarray) -> np.ndarray:
    """The differences within 3 robust standard deviations (from the MAD) of their
    median: rows whose top-view identities swapped, or whose fits failed unflagged,
    must not pull the offset."""
    dev = np.abs(d - np.median(d))
    return dev <= 3.0 * 1.4826 * np.median(dev)


def _mismatch(sx, tx, mapping, tau, need: float) -> float:
    d = _differences(sx, tx, mapping, tau)
    if len(d) < max(need, 3):
        return np.nan  # too little overlap in time to compare
    return float(np.var(d[_inliers(d)]))


def pair_table(
    side: pd.DataFrame,
    side_view: View,
    radii_m: tuple[float, float],
    top: pd.DataFrame | None = None,
    top_view: View | None = None,
    time_offset_s: float | None = None,
):
    """The pair table (schema.PAIR) at the side camera's instants.

    Parameters
    ----------
    side : DataFrame
        Side tracks with ``sphere`` (1 heavy, 2 light), ``t, x_px, y_px, angle, quality``.
    side_view, top_view : View
        Camera geometry.
    radii_m : (a1, a2)
        Known radii, metres.
    top : DataFrame, optional
        Top tracks with ``track`` ids; their spheres are found by :func:`synchronise`.
    time_offset_s : float, optional
        A correction to the top camera's recorded offset (``top_view.time_offset_s``) to
        use whatever x says; when None, :func:`offset_used` decides between the record
        and x.

    Returns
    -------
    pair : DataFrame
    info : dict
        Offsets are corrections to the recorded one (s): ``time_offset_s`` (used),
        ``time_offset_fit_s`` and ``time_offset_fit_sigma_s`` (from x, or NaN),
        ``time_offset_source`` (why the one used), and the record:
        ``time_offset_recorded_s`` and ``time_offset_recorded_sigma_s``.  Also
        ``sync_rms_m``, ``top_spheres`` ({top track: sphere} over the run) and
        ``top_named`` (``top`` with each row's ``sphere`` from the side view,
        :func:`crossview.name_top_rows`; only with a top view).
    """
    a1, a2 = radii_m
    info = {
        "time_offset_fit_s": np.nan,
        "time_offset_fit_sigma_s": np.nan,
        "sync_rms_m": np.nan,
        "top_spheres": {},
    }
    s1, s2 = (side[side.sphere == k].set_index("frame").sort_index() for k in (1, 2))
    frames = s1.index.intersection(s2.index)
    s1, s2 = s1.loc[frames], s2.loc[frames]
    t = s1.t.to_numpy() + side_view.time_offset_s
    x1, z1 = side_view.world(s1.x_px.to_numpy(), s1.y_px.to_numpy())
    x2, z2 = side_view.world(s2.x_px.to_numpy(), s2.y_px.to_numpy())
    q = s1.quality.to_numpy() | s2.quality.to_numpy()
    y1 = y2 = np.full(len(t), np.nan)
    if top is not None and top_view is not None and len(top):
        sync = synchronise(
            side.assign(t=side.t + side_view.time_offset_s),
            top.assign(t=top.t + top_view.time_offset_s),
            side_view,
            top_view,
        )
        mapping = sync.spheres
        recorded_sigma = _recorded_sigma(top_view, top)
        info.update(
            time_offset_fit_s=sync.offset_s,
            time_offset_fit_sigma_s=sync.sigma_s,
            time_offset_recorded_s=top_view.time_offset_s,
            time_offset_recorded_sigma_s=recorded_sigma,
            sync_rms_m=sync.rms_m,
            top_spheres=mapping,
        )

        def name(tau):
            return crossview.name_top_rows(
                top.assign(t=top.t + top_view.time_offset_s + tau),
                side.assign(t=side.t + side_view.time_offset_s),
                side_view,
                top_view,
                mapping,
            )

        tau = time_offset_s if time_offset_s is not None else 0.0
        named = name(sync.offset_s if np.isfinite(sync.offset_s) else tau)
        if np.isfinite(sync.offset_s):
            # again on the rows named frame by frame: a top track whose disc changed
            # spheres where the discs overlap no longer pulls the offset
            again = synchronise(
                side.assign(t=side.t + side_view.time_offset_s),
                named.assign(track=named.sphere, t=top.t + top_view.time_offset_s),
                side_view,
                top_view,
            )
            if np.isfinite(again.offset_s):
                sync = again
                info.update(
                    time_offset_fit_s=sync.offset_s,
                    time_offset_fit_sigma_s=sync.sigma_s,
                    sync_rms_m=sync.rms_m,
                )
        if time_offset_s is not None:
            source = "given"
        else:
            tau, source = offset_used(sync, recorded_sigma)
        info.update(time_offset_s=tau, time_offset_source=source)
        named = name(tau)
        info["top_named"] = named.assign(t=top.t)
        top = named.assign(t=top.t + top_view.time_offset_s)
        ys, qs = [], []
        for k in (1, 2):
            g = top[top.sphere == k].sort_values("t")
            _, y = top_view.world(g.x_px.to_numpy(), g.y_px.to_numpy())
            yk, qk = _sample(g.t.to_numpy() + tau, y, g.quality.to_numpy(), t)
            ys.append(yk)
            qs.append(qk)
        y1, y2 = ys
        q = q | qs[0] | qs[1]
    else:
        info["time_offset_s"] = np.nan
    no_y = ~(np.isfinite(y1) & np.isfinite(y2))
    q = q | np.where(no_y, int(Quality.DEPTH), 0)
    dx, dz = x2 - x1, z2 - z1
    dy = y2 - y1
    wide = (np.hypot(dx, dy) > 0.1 * (a1 + a2)) & ~no_y
    if wide.any():  # the run's horizontal direction of the line of centres
        hx, hy = np.nanmedian(dx[wide]), np.nanmedian(dy[wide])
        hx, hy = hx / np.hypot(hx, hy), hy / np.hypot(hx, hy)
    else:
        hx, hy = 1.0, 0.0
    # without y the pair is taken in the run's plane of motion: dy = dx tan(psi)
    dy = np.where(no_y, dx * hy / hx if abs(hx) >= MIN_COS_PSI else np.nan, dy)
    dist = np.sqrt(dx * dx + dy * dy + dz * dz)
    wide = np.hypot(dx, dy) > 0.1 * (a1 + a2)
    theta = np.arctan2(dx * hx + dy * hy, -dz)
    gap = dist - (a1 + a2)
    off = np.degrees(np.arctan2(np.abs(dy), np.abs(dx)))
    off = np.where(wide, off, np.degrees(np.arctan2(abs(hy), abs(hx))))
    q = q | np.where(off > MAX_PLANE_DEG, int(Quality.PLANE), 0)
    sign = -1.0 if hx >= 0 else 1.0
    phi1, phi2 = (_zeroed(sign * s.angle.to_numpy()) for s in (s1, s2))
    pair = pd.DataFrame(
        dict(
            t=t,
            x1=x1,
            y1=np.where(no_y, np.nan, y1),
            z1=z1,
            x2=x2,
            y2=np.where(no_y, np.nan, y2),
            z2=z2,
            theta=theta,
            gap=gap,
            xi=2 * gap / (a1 + a2),
            phi1=phi1,
            phi2=phi2,
            quality=q.astype("int64"),
        )
    )
    return PAIR.validate(pair), info


#: The widest turn (degrees) of the line of centres about the vertical over a record, from
#: the 5th to the 95th percentile of its azimuth; far above the azimuth noise of the
#: tracked samples (≤ 1.2°), far below the 80° a pair with swapped views shows.
MAX_AZIMUTH_SPREAD_DEG = 20.0
#: The fewest rows with a measured, wide horizontal separation that the check needs.
MIN_AZIMUTH_ROWS = 10


def azimuth_spread_deg(pair: pd.DataFrame, radii_m: tuple[float, float]) -> float | None:
    """How far (degrees) the line of centres turns about the vertical over the record.

    Two spheres settling under gravity move relative to each other only in the vertical
    plane through their centres (the relative velocity lies in the plane of the line of
    centres and gravity), so the azimuth of the line of centres' horizontal part keeps
    its direction, as a line (mod 180°).  Over the rows with a top-view y and a
    horizontal separation above a tenth of a1 + a2, this is the spread of that azimuth
    from its 5th to its 95th percentile; None with fewer than :data:`MIN_AZIMUTH_ROWS`
    such rows.  A spread above :data:`MAX_AZIMUTH_SPREAD_DEG` contradicts the views: the
    side and top videos swapped, or a camera's axes wrong.
    """
    dx = (pair["x2"] - pair["x1"]).to_numpy()
    dy = (pair["y2"] - pair["y1"]).to_numpy()
    wide = np.isfinite(dy) & (np.hypot(dx, dy) > 0.1 * sum(radii_m))
    if wide.sum() < MIN_AZIMUTH_ROWS:
        return None
    doubled = 2.0 * np.arctan2(dy[wide], dx[wide])  # a line's azimuth: mod 180°, doubled
    centre = np.angle(np.mean(np.exp(1j * doubled)))
    off = np.angle(np.exp(1j * (doubled - centre))) / 2.0
    return float(np.degrees(np.percentile(off, 95) - np.percentile(off, 5)))


#: How many of its own standard errors a fitted offset must lie beyond the recorded
#: offset's uncertainty to replace it (:func:`offset_used`).
CONTRADICT_Z = 3.0


def offset_used(sync: Sync, recorded_sigma_s: float) -> tuple[float, str]:
    """The correction to the recorded top offset that the pair table uses, and why.

    The record stands (correction 0) unless x contradicts it:
    |fitted| > recorded_sigma_s + :data:`CONTRADICT_Z` · sigma_fit.  Where the fit is
    NaN (x does not fix it) the record stands too.
    """
    tau, sigma = sync.offset_s, sync.sigma_s
    if not np.isfinite(tau):
        return 0.0, "recorded: x does not fix the offset"
    limit = recorded_sigma_s + CONTRADICT_Z * sigma
    if abs(tau) > limit:
        return float(tau), (
            f"fitted: x puts the top clock {tau:+.4g} s off the record (±{sigma:.2g} s), "
            f"beyond the record's ±{recorded_sigma_s:.2g} s"
        )
    return 0.0, (
        f"recorded: x's {tau:+.4g} ± {sigma:.2g} s agrees with the record's "
        f"±{recorded_sigma_s:.2g} s"
    )


def _recorded_sigma(view: View, top: pd.DataFrame) -> float:
    """The recorded offset's uncertainty: experiment.toml's, else half a top frame."""
    if view.time_offset_sigma_s is not None:
        return float(view.time_offset_sigma_s)
    times = np.unique(top.t.to_numpy(dtype=float))
    return 0.5 * float(np.median(np.diff(times))) if times.size > 1 else 0.0


def _zeroed(a: np.ndarray) -> np.ndarray:
    ok = np.isfinite(a)
    return a - a[ok][0] if ok.any() else a


def _sample(tk, y, qk, t):
    """y and flags of one top track at side instants t; NaN + SYNC beyond one frame."""
    ok = np.isfinite(y)
    out = np.full(len(t), np.nan)
    flags = np.zeros(len(t), dtype="int64")
    if ok.sum() >= 2:
        out = np.interp(t, tk[ok], y[ok], left=np.nan, right=np.nan)
        period = np.median(np.diff(tk)) if len(tk) > 1 else np.inf
        near = np.abs(tk[ok][np.clip(np.searchsorted(tk[ok], t), 0, ok.sum() - 1)] - t)
        prev = np.abs(tk[ok][np.clip(np.searchsorted(tk[ok], t) - 1, 0, ok.sum() - 1)] - t)
        far = np.minimum(near, prev) > period * 1.01
        flags |= np.where(far, int(Quality.SYNC), 0)
        out = np.where(far, np.nan, out)
    # where the top view lost this sphere in its nearest frame there is no y (the caller
    # flags DEPTH), but the side view's x and z still stand: no MISSING on the pair row
    if len(tk):
        after = np.clip(np.searchsorted(tk, t), 0, len(tk) - 1)
        before = np.clip(after - 1, 0, len(tk) - 1)
        idx = np.where(np.abs(tk[before] - t) < np.abs(tk[after] - t), before, after)
        lost = (qk[idx] & int(Quality.OCCLUDED | Quality.MISSING | Quality.BORDER)) != 0
        out = np.where(lost, np.nan, out)
    return out, flags
