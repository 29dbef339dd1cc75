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


def levels(frame: np.ndarray, background=None) -> Levels:
    """Background, noise and contrast of a frame (subsampled for speed).

    The background is the median (or the given model); the noise the MAD of the
    differences; the contrast the median signed deviation of the pixels beyond
    max(6 noise, 10 grey levels), with the sign of the more numerous side.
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
        centre, rad, fill, axis, half_width = _hull_geometry(pts)
        r = min(half_width, rad) if radius_px is None else min(radius_px, rad)
        mid = pts.mean(axis=0)
        # the enclosing circle's centre is the midpoint of the two discs for equal radii
        c = np.asarray(centre) if np.hypot(*(centre - mid)) < 0.5 * r else mid
        off = max(rad - r, 0.5)
        split = np.array([[*(c + off * axis), r], [*(c - off * axis), r]])
        if fill > ONE_DISC_FILL or left == 1:
            out.append((np.array([[centre[0], centre[1], rad]]), split if left >= 2 else None))
            left -= 1
            continue
        out.append((split, None))
        left -= 2
    return out
