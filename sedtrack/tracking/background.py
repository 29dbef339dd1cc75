"""A camera's background over a clip: per-pixel level and noise, polarity, region.

A lab's video shows more than the spheres: uneven backlight, vessel walls, scale
marks, a hand.  Those stay (or, for a shaking camera, move together with the frame,
:mod:`~sedtrack.tracking.registration`); the spheres move.  The *temporal background*
is each pixel's level over a sample of the clip's frames, a statistic the spheres do
not bias (:func:`temporal`), with each pixel's noise beside it; a frame's spheres are
then what departs from it by more than its noise (:func:`deviation`), wherever the
background has structure, and the fit uses the per-pixel level (plus a fitted offset:
the exposure drifts) instead of one level around each disc.

Static structure masks itself: where the background is an edge, a mark or a moving
hand, its pixels' temporal noise is large (compression, shake, motion), so a
departure there counts for little; a region of interest (:func:`region_mask`) leaves
out what the lab knows holds no sphere.

:class:`ViewBackground` carries what tracking needs of one camera; built by
:mod:`~sedtrack.tracking.survey`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

#: A pixel's sample departing towards the spheres' side by more than this many noise
#: standard deviations from the median is taken as a sphere, not background, and left
#: out of the trimmed statistic: Gaussian noise departs so in 0.13 % of the samples.
TRIM = 3.0
#: Fewest samples a pixel's trimmed statistic may rest on; below, its median stands.
MIN_KEPT = 0.25
#: MAD to standard deviation for Gaussian noise.
MAD_SIGMA = 1.4826
#: The noise floor, grey levels: 8-bit quantisation alone leaves 1/sqrt(12).
QUANTUM = 1.0 / np.sqrt(12.0)


def temporal(stack: np.ndarray, polarity: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel background level and noise (grey levels) of a stack of frames.

    The level is the median over the frames; with the spheres' ``polarity`` known (-1
    dark, +1 bright, 0 not known), the samples departing towards the spheres' side by
    more than :data:`TRIM` noise are left out and the median retaken, so a sphere that
    covers a pixel in part of the frames does not pull its level (the plain median of
    a pixel a dark sphere covers in 30 % of the frames reads 0.57 noise dark).  The
    noise is the MAD of the samples kept about the level, times :data:`MAD_SIGMA`,
    floored at :data:`QUANTUM`.  Valid where each pixel shows background in more than
    half the frames: the spheres must move by more than a diameter over the clip
    (:mod:`~sedtrack.tracking.survey` checks it).

    Parameters
    ----------
    stack : (n, rows, cols) array
        Frames, registered to one another where the camera shakes.
    polarity : {-1, 0, 1}
    """
    stack = np.sort(np.asarray(stack, dtype=np.float32), axis=0)
    n = len(stack)
    first, every = np.zeros(stack.shape[1:], np.intp), np.full(stack.shape[1:], n)
    level = _middle(stack, first, every)
    dev = np.abs(stack - level)
    dev.sort(axis=0)  # a sort and two picks: several times faster than np.median
    noise = _floored(MAD_SIGMA * _middle(dev, first, every))
    if polarity == 0:
        return level, noise
    # the samples kept are a run of the sorted ones: those beyond TRIM noise on the
    # spheres' side (the lowest for dark spheres, the highest for bright) are left out
    sphere = polarity * (stack - level) > TRIM * noise
    cut = sphere.sum(axis=0)
    cut = np.where(n - cut >= MIN_KEPT * n, cut, 0)
    lo = cut if polarity < 0 else np.zeros_like(cut)
    kept = n - cut
    trimmed = _middle(stack, lo, kept)
    np.abs(stack - trimmed, out=dev)
    index = np.arange(n)[:, None, None]
    dev[(index < lo) | (index >= lo + kept)] = np.inf  # left out: sorted last
    dev.sort(axis=0)
    spread = MAD_SIGMA * _middle(dev, np.zeros_like(lo), kept)
    return trimmed.astype(np.float32), _floored(spread)


def _floored(noise: np.ndarray) -> np.ndarray:
    """Per-pixel noise no lower than :data:`QUANTUM`, than its neighbourhood's (a box of
    :data:`FLOOR_BOX` px) nor than the frame's median: compression leaves blocks of
    pixels identical from frame to frame (a temporal spread of 0) that change all at
    once when something passes or a key frame comes, and a spread of 0 would make that
    change a sphere."""
    noise = np.maximum(noise.astype(np.float32), QUANTUM)
    local = cv2.blur(noise, (FLOOR_BOX, FLOOR_BOX))
    return np.maximum(np.maximum(noise, local), float(np.median(noise))).astype(np.float32)


#: The neighbourhood of :func:`_floored` (px): two 8 x 8 compression blocks.
FLOOR_BOX = 16


def exposure(frame: np.ndarray, level: np.ndarray, step: int = 4) -> float:
    """A frame's exposure relative to the background: the median of ``frame / level``
    over every ``step``-th pixel of every ``step``-th row with a level above :data:`DARK` (a
    phone adjusts its exposure as the scene changes; the spheres cover too few pixels
    to move the median).  The background a frame is compared with is ``level`` times it."""
    f = frame[::step, ::step].astype(np.float32)
    lv = level[::step, ::step]
    lit = lv > DARK
    if lit.sum() < 16:
        return 1.0
    gain = float(np.median(f[lit] / lv[lit]))
    return gain if np.isfinite(gain) and gain > 0 else 1.0


#: The subsampling of :func:`exposure` by default (every fourth pixel and row).
EXPOSURE_STEP = 4
#: Background levels (grey) below this are too dark to measure an exposure by.
DARK = 16.0


def _middle(ordered: np.ndarray, lo: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The median of each pixel's ``count`` sorted samples from index ``lo`` (axis 0)."""
    a = np.take_along_axis(ordered, (lo + (count - 1) // 2)[None], axis=0)[0]
    b = np.take_along_axis(ordered, (lo + count // 2)[None], axis=0)[0]
    return 0.5 * (a + b)


def pixel_noise(frame: np.ndarray) -> float:
    """A frame's noise standard deviation (grey levels) from its neighbouring pixels:
    ``MAD(I[:, j+1] - I[:, j]) x MAD_SIGMA / sqrt(2)``.  A background's gradient, its
    vignetting and its few edges hardly move it, as they move a frame's spread about
    one level (60 to 140 grey levels across 320 px adds 0.25 to a difference)."""
    f = np.asarray(frame, dtype=np.float32)
    return float(MAD_SIGMA * np.median(np.abs(np.diff(f, axis=1))) / np.sqrt(2.0))


def structure(level: np.ndarray, noise: np.ndarray, region: np.ndarray | None = None) -> float:
    """How far the background departs from one level, in units of its noise.

    The 99.5th percentile of ``|level - median(level)|`` over the region, after a 3 x 3
    median filter (which takes out single-pixel noise but leaves a line two pixels
    wide, as a scale mark is), over the median noise.  One level describes the
    background while this stays below :data:`FLAT` (the fit's outlier threshold is 4
    noise; vignetting of 25 % on a background of 25 grey levels, noise 3, reads 2).
    """
    smooth = cv2.medianBlur(level.astype(np.float32), 3)
    inside = np.ones(level.shape, bool) if region is None else region.astype(bool)
    dev = np.abs(smooth[inside] - np.median(smooth[inside]))
    return float(np.percentile(dev, 99.5) / max(float(np.median(noise[inside])), QUANTUM))


#: Background structure (:func:`structure`) below which one level describes it: the
#: edge fit rejects pixels beyond 4 noise as outliers, so a background within that of
#: one level is a level.
FLAT = 4.0


#: The window of :func:`frame_level`, in sphere radii: a square 6 radii wide is more
#: than half background wherever two touching spheres lie in it (they cover 2 pi r^2 of
#: its 36 r^2).
FRAME_WINDOW = 6.0
#: :func:`frame_level` works on the frame reduced so that a radius spans this many
#: pixels (the background varies over many radii).
FRAME_RADIUS_PX = 8.0


def frame_level(frame: np.ndarray, radius: float) -> np.ndarray:
    """A frame's own background level (float32, grey levels, the frame's shape): the
    median over a square :data:`FRAME_WINDOW` sphere ``radius`` (px) wide about each
    pixel, the stand-in for :func:`temporal` where there is one frame only.

    A median is blind to what covers less than half its window, so the spheres leave
    it and an uneven backlight, a gradient or vignetting, stays.  It is taken on the
    frame reduced by area averaging until a radius spans :data:`FRAME_RADIUS_PX`
    pixels, on the grey levels mapped to 0-255 (``cv2.medianBlur`` of a large window
    takes 8-bit images), and enlarged back bilinearly; the 8-bit mapping rounds to a
    256th of the frame's range.
    """
    f = np.asarray(frame, dtype=np.float32)
    h, w = f.shape
    factor = max(int(radius // FRAME_RADIUS_PX), 1)
    small = cv2.resize(f, (max(w // factor, 1), max(h // factor, 1)), interpolation=cv2.INTER_AREA)
    lo, hi = float(small.min()), float(small.max())
    span = max(hi - lo, 1e-6)
    q = np.rint((small - lo) * (255.0 / span)).astype(np.uint8)
    size = 2 * int(0.5 * FRAME_WINDOW * radius / factor) + 1
    med = cv2.medianBlur(q, max(size, 3)).astype(np.float32) * (span / 255.0) + lo
    return cv2.resize(med, (w, h), interpolation=cv2.INTER_LINEAR)


def deviation(frame: np.ndarray, level: np.ndarray, noise: np.ndarray, polarity: int):
    """A frame's departure from the background towards the spheres' side, in noise
    standard deviations (float32): ``polarity (frame - level) / noise``."""
    d = frame.astype(np.float32) - level
    if polarity < 0:
        np.negative(d, out=d)
    return d / noise


def region_mask(shape: tuple[int, int], corners) -> np.ndarray | None:
    """uint8 mask (1 inside) of a region of interest's polygon (``corners`` (x, y),
    :func:`sedtrack.files.experiment.region_corners`); None for none."""
    if corners is None:
        return None
    mask = np.zeros(shape, np.uint8)
    pts = np.round(np.asarray(corners, dtype=float) * 16).astype(np.int32)
    cv2.fillPoly(mask, [pts], 1, cv2.LINE_8, 4)
    return mask


@dataclass(frozen=True)
class ViewBackground:
    """What tracking knows of a camera's background.

    ``level`` and ``noise`` are per-pixel arrays (None: the background is one level,
    fitted around each disc); ``region`` a uint8 mask where spheres may be (None: the
    whole frame); ``polarity`` -1 for dark spheres, +1 for bright, 0 to measure each
    frame's; ``shifts`` the registration of each frame to the background, or None
    (see :meth:`in_frame`).
    """

    level: np.ndarray | None = None
    noise: np.ndarray | None = None
    region: np.ndarray | None = None
    polarity: int = 0
    register: bool = False

    @property
    def per_pixel(self) -> bool:
        """A per-pixel background (else one level around each disc)."""
        return self.level is not None

    def rows(self, parity: int, row_step: int) -> ViewBackground:
        """This background for one field of an interlaced frame (every ``row_step``-th
        row from ``parity``)."""
        if row_step == 1:
            return self

        def take(a):
            return None if a is None else a[parity::row_step]

        return ViewBackground(
            take(self.level), take(self.noise), take(self.region), self.polarity, self.register
        )
