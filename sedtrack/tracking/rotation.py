"""Marker angles: how far each sphere has turned about the view axis.

A painted great-circle stripe whose plane contains the view axis projects to a band
through the disc centre; its image angle ``atan2(row, column)`` is the principal axis
of the marker's second moments about the fitted centre, known modulo 180 degrees.  A
dot projects to a spot whose direction from the centre is known modulo 360 degrees.
Only pixels well inside the rim (``rho < 0.8 r``) and outside any disc in front are
used, each weighted by how far its grey level departs from the disc's.

The image angle increases with a right-handed rotation about the view direction (the
side camera looks along +y, so about +y).  :func:`unwrap_angles` makes a series
continuous, resolving the stripe's 180-degree ambiguity by continuity: between two
frames a sphere is assumed to turn by less than 90 degrees (stripe) or 180 (dot).
"""

from __future__ import annotations

import numpy as np

#: Fraction of the radius inside which marker pixels are used.
INNER = 0.8
#: Minimum marker anisotropy (stripe) or offset (dot) for a measurable angle.
MIN_SIGNAL = 0.05
#: Minimum fraction of the inner disc departing by more than 3 noise: a marker is seen
#: (pure noise departs so in 0.3 % of the pixels).
MIN_AREA = 0.02


def marker_angle(frame: np.ndarray, x: float, y: float, r: float, level: float,
                 kind: str = "stripe", noise: float = 0.0, hide=(),
                 pixel_height: float = 1.0) -> float:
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
    """
    if kind not in ("stripe", "dot"):
        raise ValueError(f"kind: must be 'stripe' or 'dot', got {kind!r}")
    if not np.isfinite([x, y, r, level]).all():
        return np.nan
    h = pixel_height
    ri = INNER * r
    j0, j1 = max(int(x - ri), 0), min(int(x + ri) + 2, frame.shape[1])
    i0, i1 = max(int(y - ri / h), 0), min(int(y + ri / h) + 2, frame.shape[0])
    if j1 <= j0 or i1 <= i0:
        return np.nan
    patch = frame[i0:i1, j0:j1].astype(float)
    dx = np.arange(j0, j1, dtype=float)[None, :] - x
    dy = (np.arange(i0, i1, dtype=float)[:, None] - y) * h
    inside = dx * dx + dy * dy < ri * ri
    for hx, hy, hr in hide:
        inside &= (np.arange(j0, j1)[None, :] - hx) ** 2 + (
            (np.arange(i0, i1)[:, None] - hy) * h) ** 2 > (hr + 1.0) ** 2
    w = np.where(inside, np.clip(np.abs(patch - level) - 3.0 * noise, 0.0, None), 0.0)
    total = w.sum()
    if total <= 0 or np.count_nonzero(w) < MIN_AREA * np.count_nonzero(inside):
        return np.nan
    if kind == "dot":
        mx, my = (w * dx).sum() / total, (w * dy).sum() / total
        return float(np.arctan2(my, mx)) if np.hypot(mx, my) > MIN_SIGNAL * r else np.nan
    sxx, syy, sxy = (w * dx * dx).sum(), (w * dy * dy).sum(), (w * dx * dy).sum()
    aniso = np.hypot(sxx - syy, 2 * sxy) / (sxx + syy)
    if aniso < MIN_SIGNAL:
        return np.nan
    return float(np.mod(0.5 * np.arctan2(2 * sxy, sxx - syy), np.pi))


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
