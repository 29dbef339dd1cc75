"""Finding the discs in a whole frame: background, polarity, blobs and starting circles.

The starting circles only need to be within a few pixels: :mod:`~sedtrack.tracking.
edgefit` refines them.  A blob is a connected region of pixels that differ from the
background by more than half the disc contrast, after a morphological closing that
bridges a painted marker reaching the rim.  A blob whose convex hull fills its
enclosing circle is one disc; otherwise it holds two (touching or overlapping), whose
centres lie on the hull's long axis.

:func:`blobs` uses OpenCV; :func:`blobs_reference` is the same with scipy.ndimage,
for testing.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

#: A blob whose convex hull fills more than this fraction of its enclosing circle is one disc.
ONE_DISC_FILL = 0.8


@dataclass(frozen=True)
class Levels:
    """Background level, robust noise standard deviation and signed disc contrast."""

    background: float
    noise: float
    contrast: float


def median_background(frames) -> np.ndarray:
    """Per-pixel median of a sample of frames: the background model of a moving scene.

    Valid where each pixel shows background in more than half the frames, i.e. the
    spheres move by more than a diameter over the sample.
    """
    stack = np.stack([np.asarray(f, dtype=np.float32) for f in frames])
    return np.median(stack, axis=0)


def levels(frame: np.ndarray, background=None, polarity: int = 0) -> Levels:
    """Background, noise and contrast of a frame (subsampled for speed).

    The background is the median (or the given model); the noise the MAD of the
    differences; the contrast the median signed deviation of the pixels beyond
    max(6 noise, 10 grey levels), with the sign of the more numerous side, or of
    ``polarity`` (-1 dark spheres, +1 bright) when given.
    """
    sub = frame[::2, ::2].astype(np.float32)
    if isinstance(background, np.ndarray):
        diff = sub - background[::2, ::2]
        bg = float(np.median(background))
    else:
        bg = float(np.median(sub)) if background is None else float(background)
        diff = sub - bg
    noise = 1.4826 * float(np.median(np.abs(diff)))
    thr = max(6.0 * noise, 10.0)
    bright, dark = diff[diff > thr], diff[diff < -thr]
    if bright.size == 0 and dark.size == 0:
        return Levels(bg, noise, 0.0)
    if polarity:
        side = bright if polarity > 0 else dark
        if side.size == 0:
            return Levels(bg, noise, 0.0)
    else:
        side = bright if bright.size >= dark.size else dark
    return Levels(bg, noise, float(np.median(side)))


def foreground(frame: np.ndarray, lv: Levels, background=None) -> np.ndarray:
    """uint8 mask of pixels beyond half the contrast from the background."""
    bg = background if isinstance(background, np.ndarray) else lv.background
    diff = (frame.astype(np.float32) - bg) * np.sign(lv.contrast)
    return (diff > 0.5 * abs(lv.contrast)).astype(np.uint8)


def _closing_size(mask: np.ndarray, radius_px, n: int) -> int:
    r = radius_px if radius_px else np.sqrt(max(mask.sum(), 1) / (n * np.pi))
    return int(max(3, 2 * int(0.2 * r) + 1))


def _largest(mask: np.ndarray, n: int) -> np.ndarray:
    """The ``n`` largest connected regions of ``mask`` (uint8): what sizes the closing
    of a deviation map where no radius is hinted.  The whole foreground would not: a
    flickering static structure (a specular streak down a vessel, a line under
    compression) adds its pixels, and a closing sized by them joins a sphere to it."""
    count, lab, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= n + 1:
        return mask
    keep = 1 + np.argsort(-stats[1:, cv2.CC_STAT_AREA])[:n]
    return np.isin(lab, keep).astype(np.uint8)


def _regions_cv(mask: np.ndarray, min_area: int):
    _, lab, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = [i for i in range(1, len(stats)) if stats[i, cv2.CC_STAT_AREA] >= min_area]
    keep.sort(key=lambda i: -stats[i, cv2.CC_STAT_AREA])
    return [np.column_stack(np.nonzero(lab == i)[::-1]).astype(np.float32) for i in keep]


def _regions_nd(mask: np.ndarray, min_area: int):
    lab, count = ndimage.label(mask, structure=np.ones((3, 3)))
    areas = ndimage.sum(mask, lab, index=np.arange(1, count + 1))
    keep = [i + 1 for i in np.argsort(-areas, kind="stable") if areas[i] >= min_area]
    return [np.column_stack(np.nonzero(lab == i)[::-1]).astype(np.float32) for i in keep]


def _close(mask, size, reference: bool):
    if reference:
        yy, xx = np.mgrid[:size, :size] - (size - 1) / 2
        kern = xx * xx + yy * yy <= ((size - 1) / 2) ** 2 + 0.5
        return ndimage.binary_closing(mask, structure=kern, border_value=0).astype(np.uint8)
    kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kern)


def _hull_geometry(pts: np.ndarray):
    """Enclosing circle, hull fill fraction, long axis and half-width of a point set."""
    (cx, cy), rad = cv2.minEnclosingCircle(pts)
    hull = cv2.convexHull(pts)
    fill = cv2.contourArea(hull) / (np.pi * max(rad, 1e-9) ** 2)
    c = pts - pts.mean(axis=0)
    w, v = np.linalg.eigh(c.T @ c)
    axis = v[:, -1]
    half_width = 0.5 * float(np.ptp(c @ v[:, 0])) + 0.5
    return np.array([cx, cy]), float(rad) + 0.5, fill, axis, half_width


def blobs(mask: np.ndarray, n: int, radius_px=None, reference: bool = False):
    """Starting circles (x, y, r) grouped by blob, at most ``n`` in all.

    Returns a list of (circles, split) pairs, largest blob first: ``circles`` is a
    (k, 3) array; ``split`` is, for a blob taken as one disc while two more discs are
    expected, the (2, 3) alternative of two overlapping discs of the hinted radius
    along the blob's long axis (else None), to try when one disc fits badly.
    """
    closed = _close(mask, _closing_size(mask, radius_px, n), reference)
    min_area = int(0.1 * np.pi * radius_px**2) if radius_px else 20
    regions = (_regions_nd if reference else _regions_cv)(closed, max(min_area, 4))
    out, left = [], n
    for pts in regions:
        if left == 0:
            break
        circles, split = _starting_circles(pts, left, radius_px)
        out.append((circles, split))
        left -= len(circles)
    return out


def _starting_circles(pts: np.ndarray, left: int, radius_px=None):
    """One blob's starting circles (k, 3) and, for one disc while two more are
    expected, the split alternative (see :func:`blobs`)."""
    centre, rad, fill, axis, half_width = _hull_geometry(pts)
    r = min(half_width, rad) if radius_px is None else min(radius_px, rad)
    mid = pts.mean(axis=0)
    # the enclosing circle's centre is the midpoint of the two discs for equal radii
    c = np.asarray(centre) if np.hypot(*(centre - mid)) < 0.5 * r else mid
    off = max(rad - r, 0.5)
    split = np.array([[*(c + off * axis), r], [*(c - off * axis), r]])
    if fill > ONE_DISC_FILL or left == 1:
        return np.array([[centre[0], centre[1], rad]]), split if left >= 2 else None
    return split, None


#: A pixel departing from the background by more than this many of its noise standard
#: deviations (:func:`sedtrack.tracking.background.deviation`) is foreground: Gaussian
#: noise does so in 3e-5 of the pixels, which the blobs' minimum area leaves out.
Z_FOREGROUND = 4.0
#: Blobs smaller than this (px) are left out: a disc of radius 1.2 px; the smallest the
#: edge fit is meant for is 3 px, whose area is 28 px.
MIN_BLOB = 4
#: The most a candidate's score loses for lying far from the prediction (natural log:
#: a blob 20 times stronger far away wins over a weak one where the sphere was due).
PREDICTION_CAP = 3.0
#: Candidates kept per frame, strongest first.
MAX_CANDIDATES = 12


@dataclass(frozen=True)
class Candidate:
    """A blob of a deviation map: its starting circles and split alternative (as
    :func:`blobs`), its strength ``snr`` (the sum of its deviations over the square
    root of its area: the contrast-to-noise ratio of a matched filter), its
    ``roundness`` (convex-hull area over the enclosing circle's: 1 for a disc, 0.5-0.8
    for two touching discs, less for a line) and its ``score`` (:func:`candidates`)."""

    circles: np.ndarray
    split: np.ndarray | None
    snr: float
    roundness: float
    score: float


def candidates(
    z: np.ndarray,
    n: int,
    radius_px: float | None = None,
    region: np.ndarray | None = None,
    predicted: np.ndarray | None = None,
) -> list[Candidate]:
    """Candidate blobs of a deviation map ``z`` (noise units, the spheres' side
    positive), best first, at most :data:`MAX_CANDIDATES`.

    Foreground is ``z`` > :data:`Z_FOREGROUND` inside ``region``, closed as
    :func:`blobs` closes a mask; each blob's extent is then its pixels beyond half its
    peak deviation (the 90th percentile), as the level mask takes half the contrast.
    The score adds, in natural-log units, the strength (``log snr``), the roundness
    (``log roundness``), agreement with the radius hint (``-(log(r / hint) / 0.25)^2 /
    2``: a quarter of the radius is one standard deviation, as a blob's half-contrast
    extent moves with blur and shading) and with the predicted circles (``-(d / r)^2 /
    2`` for the nearest, ``predicted`` (k, 3) x, y, r), never size alone.
    """
    fg = (z > Z_FOREGROUND).astype(np.uint8)
    if region is not None:
        fg &= region
    if not fg.any():
        return []
    closed = _close(fg, _closing_size(fg if radius_px else _largest(fg, n), radius_px, n), False)
    count, lab, stats, _ = cv2.connectedComponentsWithStats(closed, connectivity=8)
    order = sorted(
        (i for i in range(1, count) if stats[i, cv2.CC_STAT_AREA] >= MIN_BLOB),
        key=lambda i: -stats[i, cv2.CC_STAT_AREA],
    )[: 4 * MAX_CANDIDATES]
    out = []
    for i in order:
        x0, y0, w, h = (int(v) for v in stats[i, :4])
        box = (slice(y0, y0 + h), slice(x0, x0 + w))
        inside = lab[box] == i
        zi = np.where(inside, z[box], 0.0)
        vals = zi[inside]
        peak = float(np.percentile(vals, 90))
        half = inside & (zi > 0.5 * peak)
        if half.sum() < MIN_BLOB:
            continue
        ys, xs = np.nonzero(half)
        pts = np.column_stack([xs + x0, ys + y0]).astype(np.float32)
        snr = float(vals.sum() / np.sqrt(vals.size))
        circles, split = _starting_circles(pts, n, radius_px)
        _, _, fill, _, _ = _hull_geometry(pts)
        score = np.log(max(snr, 1e-9)) + np.log(max(fill, 1e-3))
        r_eq = float(np.sqrt(half.sum() / (np.pi * len(circles))))
        if radius_px:
            score -= 0.5 * (np.log(r_eq / radius_px) / 0.25) ** 2
        if predicted is not None and np.isfinite(predicted).all() and len(predicted):
            d = np.hypot(
                circles[:, None, 0] - predicted[None, :, 0],
                circles[:, None, 1] - predicted[None, :, 1],
            ).min()
            # saturated: the prediction picks among comparable blobs, but a lost track
            # must not hold a much stronger blob far away off
            score -= min(0.5 * (d / max(float(np.max(predicted[:, 2])), 1.0)) ** 2, PREDICTION_CAP)
        out.append(Candidate(circles, split, snr, float(fill), float(score)))
    out.sort(key=lambda c: -c.score)
    return out[:MAX_CANDIDATES]
