"""Marker angles: how far each sphere has turned about the view axis.

A painted great-circle stripe whose plane contains the view axis projects to a band
through the disc centre; its image angle ``atan2(row, column)`` is the principal axis
of the marker's second moments about the fitted centre, known modulo 180 degrees.  A
dot projects to a spot whose direction from the centre is known modulo 360 degrees.
Each pixel weighs by how far its grey level departs from the unmarked disc's (the
fitted level, with its shading when fitted) by more than three noise standard
deviations, relative to that level, times a window that falls smoothly from 1 at the
centre to 0 at ``rho = 0.9 r`` (:func:`window`); pixels of any disc in front are left
out; the weighted moments come from ``cv2.moments``.

Two choices keep the angle free of an error that repeats wherever the stripe points
the same way, which over the few tens of degrees a sphere turns in a contact reads as
a scale error of the angle (its causes and sizes: reports/fitting/rotation_bias.md):

- The window.  A hard cut at a radius takes whole pixels in or out, differently on the
  two sides of the band at each angle, and the band's ends weigh most in the second
  moments (by rho squared): a hard cut at 0.8 r turned a noise-free, exactly centred
  stripe by up to 0.25 degrees (0.11 RMS over all angles) at r = 16 px.  A window that
  reaches zero with its slope samples the band almost alike at every angle (0.01
  degrees RMS).
- The weight relative to the disc's level.  Shading and vignetting make the band's
  contrast, so its weight, larger at one end than the other; about a centre off by a
  few hundredths of a pixel across the band, that lopsided weight turns the axis
  (0.2 % of scale on the sphere that orbits, in the pair scene of that report).  The
  relative departure of a stripe of uniform paint is the same all along it.

The image angle increases with a right-handed rotation about the view direction (the
side camera looks along +y, so about +y).  :func:`unwrap_angles` makes a series
continuous, resolving the stripe's 180-degree ambiguity by continuity: between two
frames a sphere is assumed to turn by less than 90 degrees (stripe) or 180 (dot).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

#: Fraction of the radius at which the weight window reaches zero (:func:`window`):
#: 1.6 px inside the rim at r = 16 px, two standard deviations of a 0.8 px blur; at
#: 0.8 r the window's weight is 0.04.
INNER = 0.9
#: Minimum marker anisotropy (stripe) or offset (dot) for a measurable angle.
MIN_SIGNAL = 0.05
#: Minimum fraction of the inner disc departing by more than 3 noise: a marker is seen
#: (pure noise departs so in 0.3 % of the pixels).
MIN_AREA = 0.02


def window(rho2: np.ndarray) -> np.ndarray:
    """The marker weight window (1 − ρ²)² at squared radius ρ² (in units of the cut,
    :data:`INNER` · r), zero beyond it: 1 at the centre, zero with its slope at the cut."""
    return np.square(np.maximum(1.0 - rho2, 0.0))


def marker_angle(
    frame: np.ndarray,
    x: float,
    y: float,
    r: float,
    level: float,
    kind: str = "stripe",
    noise: float = 0.0,
    hide=(),
    pixel_height: float = 1.0,
    shade=None,
) -> float:
    """Image angle of the marker of the disc (x, y, r), radians, or NaN if unmeasurable.

    Parameters
    ----------
    frame : 2-D array
        Grey frame.
    x, y, r, level : float
        Fitted centre (column, row), radius in column pixels and disc grey level.
    kind : {"stripe", "dot"}
        Marker type: stripe angles are in [0, pi), dot angles in (-pi, pi].
    noise : float
        Noise standard deviation; departures below 3 noise are ignored.
    hide : sequence of (x, y, r)
        Discs in front whose pixels are excluded.
    pixel_height : float
        Distance between rows over that between columns (pixel aspect, times 2 for
        a field of an interlaced frame).
    shade : (3,) array, optional
        Shading vector of a shaded fit: the disc's grey level under a pixel is then
        ``level + max(shade . (u, v, w), 0)`` with (u, v, w) the surface normal
        (:func:`edgefit.shading_basis`), not ``level``.
    """
    if kind not in ("stripe", "dot"):
        raise ValueError(f"kind: must be 'stripe' or 'dot', got {kind!r}")
    if not all(math.isfinite(v) for v in (x, y, r, level)):
        return np.nan
    h = pixel_height
    ri = INNER * r
    j0, j1 = max(int(x - ri), 0), min(int(x + ri) + 2, frame.shape[1])
    i0, i1 = max(int(y - ri / h), 0), min(int(y + ri / h) + 2, frame.shape[0])
    if j1 <= j0 or i1 <= i0:
        return np.nan
    patch = frame[i0:i1, j0:j1].astype(np.float32)
    cx, cy = x - j0, y - i0  # centre in patch coordinates
    jj = np.arange(j1 - j0, dtype=np.float32)[None, :] - cx
    ii = (np.arange(i1 - i0, dtype=np.float32)[:, None] - cy) * h
    win = window((jj * jj + ii * ii) / np.float32(ri * ri)).astype(np.float32)
    inside = win > 0
    for hx, hy, hr in hide:
        if math.hypot(x - hx, (y - hy) * h) >= ri + hr + 1.0:
            continue  # that disc (and 1 px around it) does not reach the inner disc
        inside &= (jj + cx + j0 - hx) ** 2 + ((ii / h + cy + i0 - hy) * h) ** 2 > (hr + 1.0) ** 2
    expected = np.float32(level)
    if shade is not None:
        u, v = jj / np.float32(r), ii / np.float32(r)
        w = np.sqrt(np.maximum(1.0 - u * u - v * v, 0.0))
        expected = expected + np.maximum(shade[0] * u + shade[1] * v + shade[2] * w, 0.0)
    w = np.abs(patch - expected)
    w -= np.float32(3.0 * noise)
    np.maximum(w, np.float32(0.0), out=w)
    w *= inside  # the departure beyond 3 noise, inside the inner disc only
    if np.count_nonzero(w) < MIN_AREA * np.count_nonzero(inside):
        return np.nan
    w *= win
    w /= np.maximum(expected, np.float32(1.0))  # relative to the disc's level
    mo = cv2.moments(w)  # raw moments about the patch origin, in C
    m00 = mo["m00"]
    if m00 <= 0:
        return np.nan
    if kind == "dot":
        mx, my = mo["m10"] / m00 - cx, h * (mo["m01"] / m00 - cy)
        return math.atan2(my, mx) if math.hypot(mx, my) > MIN_SIGNAL * r else np.nan
    sxx = mo["m20"] - 2 * cx * mo["m10"] + cx * cx * m00
    syy = h * h * (mo["m02"] - 2 * cy * mo["m01"] + cy * cy * m00)
    sxy = h * (mo["m11"] - cx * mo["m01"] - cy * mo["m10"] + cx * cy * m00)
    aniso = math.hypot(sxx - syy, 2 * sxy) / (sxx + syy)
    if aniso < MIN_SIGNAL:
        return np.nan
    return (0.5 * math.atan2(2 * sxy, sxx - syy)) % math.pi


def unwrap_angles(angles, kind: str = "stripe") -> np.ndarray:
    """Continuous angles from a series known modulo pi (stripe) or 2 pi (dot).

    NaN entries stay NaN and do not break the continuity of the others.
    """
    a = np.asarray(angles, dtype=float)
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a)
    if not ok.any():
        return out
    period = np.pi if kind == "stripe" else 2 * np.pi
    out[ok] = np.unwrap(a[ok], period=period)
    return out
