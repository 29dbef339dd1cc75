"""Test frames drawn independently of the renderer: exact pixel area coverage of discs.

A pixel ``(row i, column j)`` is the unit square centred on integer coordinates
``[j - 1/2, j + 1/2] x [i - 1/2, i + 1/2]`` (OpenCV's convention).  The fraction of it
covered by a disc is computed in closed form from the area of a disc clipped to a
quadrant, so an edge profile here is exact to round-off.  A painted stripe (a band
through the centre, the projection of a great circle containing the view axis) or a
dot is added by 16 x 16 supersampling, which only the marker angle depends on.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


def _first_quadrant(x: np.ndarray, y: np.ndarray, r: float) -> np.ndarray:
    """Area of the disc of radius r at the origin with x' > x, y' > y, for x, y >= 0."""
    inside = x * x + y * y < r * r
    xe = np.sqrt(np.clip(r * r - y * y, 0.0, None))
    xc = np.minimum(x, xe)

    def prim(u):  # antiderivative of sqrt(r^2 - u^2)
        return 0.5 * (
            u * np.sqrt(np.clip(r * r - u * u, 0.0, None))
            + r * r * np.arcsin(np.clip(u / r, -1.0, 1.0))
        )

    return np.where(inside, prim(xe) - prim(xc) - y * (xe - xc), 0.0)


def _segment(t: np.ndarray, r: float) -> np.ndarray:
    """Area of the disc with x' > t."""
    half = 2.0 * _first_quadrant(np.abs(t), np.zeros_like(t), r)
    return np.where(t >= 0, half, np.pi * r * r - half)


def _upper_right(x: np.ndarray, y: np.ndarray, r: float) -> np.ndarray:
    """Area of the disc with x' > x and y' > y, any signs, by reflection."""
    ax, ay = np.abs(x), np.abs(y)
    q = _first_quadrant(ax, ay, r)
    vx, hy = _segment(x, r), _segment(y, r)
    return np.select(
        [(x >= 0) & (y >= 0), (x < 0) & (y >= 0), (x >= 0) & (y < 0)],
        [q, hy - q, vx - q],
        vx - _segment(ay, r) + q,
    )


def disc_coverage(
    shape: tuple[int, int], cx: float, cy: float, r: float, pixel_height: float = 1.0
) -> np.ndarray:
    """Exact fraction of every pixel covered by the disc (cx, cy, r).

    With ``pixel_height`` h != 1 a pixel is h column-pixels tall: the disc is round in
    the world, an ellipse of half-height r / h rows in the image, centred at row cy.
    """
    rows, cols = shape
    h = pixel_height
    x = np.arange(cols, dtype=float) - cx
    y = (np.arange(rows, dtype=float) - cy) * h
    x0, x1 = x[None, :] - 0.5, x[None, :] + 0.5
    y0, y1 = y[:, None] - 0.5 * h, y[:, None] + 0.5 * h

    def lower_left(a, b):  # area with x' < a, y' < b = upper-right of (-a, -b)
        a, b = np.broadcast_arrays(a, b)
        return _upper_right(-a, -b, r)

    area = lower_left(x1, y1) - lower_left(x0, y1) - lower_left(x1, y0) + lower_left(x0, y0)
    return area / h


@dataclass(frozen=True)
class Disc:
    """One sphere's image: centre and radius in pixels, grey level, optional marker.

    ``marker_deg`` is the stripe's image angle atan2(row, column) in degrees (or the
    dot's direction from the centre); ``marker`` is "stripe", "dot" or None.
    """

    x: float
    y: float
    r: float
    level: float = 200.0
    marker: str | None = None
    marker_deg: float = 0.0
    marker_level: float = 60.0
    marker_width: float = 0.25  # stripe width or dot radius, in units of r


def _marker_coverage(shape, d: Disc, ss: int = 16) -> np.ndarray:
    """Fraction of each pixel inside both the disc and its marker, by supersampling."""
    out = np.zeros(shape)
    i0, i1 = max(int(d.y - d.r) - 1, 0), min(int(d.y + d.r) + 2, shape[0])
    j0, j1 = max(int(d.x - d.r) - 1, 0), min(int(d.x + d.r) + 2, shape[1])
    if i0 >= i1 or j0 >= j1:
        return out
    sub = (np.arange(ss) + 0.5) / ss - 0.5
    yy = (np.arange(i0, i1)[:, None] + sub[None, :]).ravel()
    xx = (np.arange(j0, j1)[:, None] + sub[None, :]).ravel()
    dx, dy = xx[None, :] - d.x, yy[:, None] - d.y
    a = np.deg2rad(d.marker_deg)
    if d.marker == "stripe":
        inside = np.abs(-np.sin(a) * dx + np.cos(a) * dy) < 0.5 * d.marker_width * d.r
    else:  # a dot half-way out along the marker direction
        ox, oy = 0.5 * d.r * np.cos(a), 0.5 * d.r * np.sin(a)
        inside = (dx - ox) ** 2 + (dy - oy) ** 2 < (d.marker_width * d.r) ** 2
    inside &= dx * dx + dy * dy < d.r * d.r
    cov = inside.reshape(i1 - i0, ss, j1 - j0, ss).mean(axis=(1, 3))
    out[i0:i1, j0:j1] = cov
    return out


def draw(
    shape,
    discs,
    background: float = 40.0,
    noise: float = 0.0,
    seed: int = 0,
    front: int | None = None,
    pixel_height: float = 1.0,
    blur: float = 0.0,
) -> np.ndarray:
    """An 8-bit grey frame of ``discs`` on a uniform background (or a given frame).

    Discs that overlap are composited back to front: the last one in ``discs`` is in
    front unless ``front`` names another index.  ``blur`` > 0 convolves the exact image
    with a Gaussian of that standard deviation (px; ``cv2.GaussianBlur``, kernel to 4
    sigma, so a sampled Gaussian: its variance differs from sigma^2 by under 1 % for
    sigma >= 0.5).  Gaussian noise of standard deviation ``noise`` grey levels is then
    added before rounding to 8 bits.  Markers assume square pixels (``pixel_height`` 1).
    """
    order = list(range(len(discs)))
    if front is not None:
        order.remove(front)
        order.append(front)
    img = np.broadcast_to(np.asarray(background, dtype=float), shape).copy()
    for k in order:
        d = discs[k]
        cov = disc_coverage(shape, d.x, d.y, d.r, pixel_height)
        img = img * (1.0 - cov) + d.level * cov
        if d.marker is not None:
            img += (d.marker_level - d.level) * _marker_coverage(shape, d)
    if blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur, borderType=cv2.BORDER_REPLICATE)
    if noise > 0:
        img = img + np.random.default_rng(seed).normal(0.0, noise, shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def pair_sequence(
    n_frames: int,
    gap: float = 0.4,
    radius: float = 30.0,
    noise: float = 0.0,
    shape=(240, 320),
    marker: str | None = "stripe",
    seed: int = 0,
):
    """Side-view frames of the heavy sphere rolling round the light one at a fixed gap.

    The light sphere sinks slowly; the line of centres turns from 5 to 85 degrees, and
    the markers turn at different rates.  Returns (frames, truth) with truth rows
    ``x1, y1, x2, y2, angle1_deg, angle2_deg`` (image coordinates and image angles).
    """
    truth, frames = [], []
    for i in range(n_frames):
        th = np.deg2rad(5 + 80 * i / max(n_frames - 1, 1))
        x2, y2 = shape[1] / 2 + 20.25, shape[0] / 2 + 0.4 + 0.3 * i
        d = 2 * radius + gap
        x1, y1 = x2 - d * np.sin(th), y2 - d * np.cos(th)
        a1, a2 = 10 + 2.0 * i, 50 + 3.5 * i
        discs = [Disc(x1, y1, radius, 200, marker, a1), Disc(x2, y2, radius, 200, marker, a2)]
        frames.append(draw(shape, discs, 40, noise, seed + i))
        truth.append((x1, y1, x2, y2, a1, a2))
    return frames, np.array(truth)
