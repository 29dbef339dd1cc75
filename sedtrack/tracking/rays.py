"""Edge rays: a disc's rim found along radial rays, and a circle fitted through it.

The start of a one-frame fit (:func:`sedtrack.tracking.locate.locate`): from a circle
within a few pixels, each of :data:`N_RAYS` rays from its centre is sampled every
:data:`STEP` px (bilinear, ``cv2.remap``, all rays of all discs at once) across the
rim, and the rim is where the profile crosses half-way between the grey levels just
inside and just outside it (the outermost such crossing: a marker or the shading only
changes the level inside).  An algebraic circle (Kasa's: ``x^2 + y^2 + D x + E y + F
= 0``, linear least squares) through the crossings, the crossings more than three
robust standard deviations off it left out, is the disc.  Rays whose outer part
reaches another disc, or leaves the frame, are not used.  Two passes: the second from
the first's circle, nearer, with a shorter reach.

Its error on sharp, exactly drawn discs is a few hundredths of a pixel: no model of
the pixel or of the shading, only a start for the edge fit
(:mod:`~sedtrack.tracking.edgefit`), which needs one within :data:`edgefit.NEAR_LIMIT
<sedtrack.tracking.edgefit.NEAR_LIMIT>`.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Rays per disc.
N_RAYS = 72
#: Spacing of the samples along a ray (px).
STEP = 0.5
#: How far each pass samples inside and outside its circle's rim (px).
REACH = (6.0, 3.0)
#: The levels inside and outside are the means of the samples this far (px) and
#: more from the circle, up to the reach.
LEVEL_GAP = 1.5
#: Fewest rays a circle rests on (as a fraction of :data:`N_RAYS`).
MIN_RAYS = 0.3
#: The other discs' rims are kept this far (px) from any sample of a ray used.
CLEARANCE = 1.5


def _outermost(prof: np.ndarray, level: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each profile (last axis, samples :data:`STEP` apart) last falls through
    ``level`` (its shape without the last axis): the fractional sample index, linear
    between the two samples, and whether it falls through at all."""
    above = prof >= level[..., None]
    down = above[..., :-1] & ~above[..., 1:]
    last = down.shape[-1] - 1 - np.argmax(down[..., ::-1], axis=-1)
    a = np.take_along_axis(prof, last[..., None], axis=-1)[..., 0]
    b = np.take_along_axis(prof, last[..., None] + 1, axis=-1)[..., 0]
    return last + (a - level) / np.where(a > b, a - b, 1.0), down.any(axis=-1)


def _crossings(frame: np.ndarray, circles: np.ndarray, reach: float, polarity: int, wide=True):
    """Rim points (x, y) along each ray of each disc, NaN where a ray gives none, and
    (``wide``, else None) the distance (px) from the rim's 3/4 level to its 1/4 level:
    arrays (k, N_RAYS)."""
    k = len(circles)
    t = np.linspace(0.0, 2.0 * np.pi, N_RAYS, endpoint=False)
    s = np.arange(-reach, reach + 0.5 * STEP, STEP)  # along the ray, from the rim
    cos, sin = np.cos(t), np.sin(t)
    dist = circles[:, 2:3, None] + s[None, None, :]  # (k, 1, S)
    xs = circles[:, 0:1, None] + cos[None, :, None] * dist  # (k, N, S)
    ys = circles[:, 1:2, None] + sin[None, :, None] * dist
    h, w = frame.shape
    usable = ((xs.min(axis=2) >= 0) & (xs.max(axis=2) <= w - 1) & (ys.min(axis=2) >= 0)) & (
        ys.max(axis=2) <= h - 1
    )
    for m in range(k):  # rays that reach another disc
        for j in range(k):
            if j != m:
                d = np.hypot(xs[m] - circles[j, 0], ys[m] - circles[j, 1])
                usable[m] &= d.min(axis=1) > circles[j, 2] + CLEARANCE
    img = frame if frame.dtype == np.float32 else frame.astype(np.float32)
    prof = cv2.remap(
        img,
        xs.reshape(k * N_RAYS, -1).astype(np.float32),
        ys.reshape(k * N_RAYS, -1).astype(np.float32),
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    ).reshape(k, N_RAYS, -1)
    if polarity < 0:
        prof = -prof
    inside = prof[..., s <= -LEVEL_GAP].mean(axis=2)
    outside = prof[..., s >= LEVEL_GAP].mean(axis=2)
    step = inside - outside
    at, ok = _outermost(prof, outside + 0.5 * step)
    edge = circles[:, 2:3] + s[0] + at * STEP  # distance from the centre
    ok &= usable & (step > 0)
    x = np.where(ok, circles[:, 0:1] + cos * edge, np.nan)
    y = np.where(ok, circles[:, 1:2] + sin * edge, np.nan)
    if not wide:
        return x, y, None
    hi, ok_hi = _outermost(prof, outside + 0.75 * step)
    lo, ok_lo = _outermost(prof, outside + 0.25 * step)
    return x, y, np.where(ok & ok_hi & ok_lo, (lo - hi) * STEP, np.nan)


def _kasa(x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
    """The least-squares algebraic circle (x, y, r) through points, None if fewer than 3."""
    if x.size < 3:
        return None
    a = np.column_stack([x, y, np.ones_like(x)])
    try:  # the normal equations: three unknowns, well conditioned round a circle
        d, e, f = np.linalg.solve(a.T @ a, a.T @ -(x * x + y * y))
    except np.linalg.LinAlgError:
        return None
    cx, cy = -0.5 * d, -0.5 * e
    r2 = cx * cx + cy * cy - f
    return np.array([cx, cy, np.sqrt(r2)]) if r2 > 0 else None


def _circle(x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
    """:func:`_kasa` through the finite points, those beyond three robust standard
    deviations (at least 0.2 px) off the first fit left out; None with too few."""
    keep = np.isfinite(x)
    if keep.sum() < MIN_RAYS * N_RAYS:
        return None
    c = _kasa(x[keep], y[keep])
    for _ in range(2):
        if c is None:
            return None
        res = np.abs(np.hypot(x - c[0], y - c[1]) - c[2])
        spread = 1.4826 * np.median(res[keep])
        kept = keep & (res <= max(3.0 * spread, 0.2))
        if kept.sum() < MIN_RAYS * N_RAYS:
            return None
        if np.array_equal(kept, keep):
            break
        keep = kept
        c = _kasa(x[keep], y[keep])
    return c


def edge_circles(frame: np.ndarray, circles, polarity: int):
    """The circles (k, 3: x column, y row, r, px) through the rims near ``circles``
    (each within a few px), for discs ``polarity`` +1 brighter or -1 darker than the
    background, and the median over the rays of the rims' 3/4-to-1/4 width (px, NaN
    if none measured); None when a disc's rim is not found along enough rays."""
    c = np.asarray(circles, dtype=float)[:, :3].copy()
    width = np.full(1, np.nan)
    for i, reach in enumerate(REACH):
        xs, ys, width = _crossings(frame, c, reach, polarity, wide=i == len(REACH) - 1)
        found = [_circle(x, y) for x, y in zip(xs, ys, strict=True)]
        if any(f is None for f in found):
            return None
        c = np.array(found)
    return c, float(np.nanmedian(width)) if np.isfinite(width).any() else np.nan


#: Rims whose profiles fall from 3/4 to 1/4 of their step over less than this (px,
#: :func:`edge_circles`) are sharp: the exact pixel sampled bilinearly measures about
#: 0.75 px, limb darkening widens it a little, a Gaussian blur of 0.5 px brings it to
#: about 0.9 and one of 0.8 px to 1.25 (tests/tracking/test_rays.py).
SHARP_WIDTH = 0.9
