"""The fraction of a square pixel covered by a straight edge, and its derivative.

A disc edge, seen at the scale of one pixel, is a straight line whose normal makes an
angle alpha with the pixel axes.  The projection of the unit square onto that normal
is the sum of two uniform variables of widths ``a = |cos alpha|`` and ``b = |sin
alpha|``: a trapezoidal density.  Its distribution function, evaluated at the signed
distance ``d`` of the pixel centre inside the edge, is the covered fraction, exact for
a half-plane; for a circle of radius r the curvature changes it by O(1/(24 r)), a
symmetric error that moves a fitted radius by ~1e-3 px at r = 30 and no centre.
"""

from __future__ import annotations

import numpy as np


def edge_coverage(d: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
                  width: float = 1.0, height: float = 1.0):
    """Covered fraction of a ``width`` x ``height`` pixel and its derivative along ``d``.

    Parameters
    ----------
    d : array
        Signed distance of the pixel centre inside the edge, pixels.
    cos_a, sin_a : array
        Components of the edge normal.
    width, height : float
        Pixel size (the height differs for a pixel aspect other than 1 or for the
        fields of an interlaced frame); a larger "pixel" is a blurred edge model
        used to widen the basin of convergence in the first steps of a fit.

    Returns
    -------
    cov, dcov : arrays
        Coverage in [0, 1] and d(cov)/d(d).
    """
    hi, lo = footprint(cos_a, sin_a, width, height)
    return coverage(d, hi, lo)


def footprint(cos_a, sin_a, width: float = 1.0, height: float = 1.0):
    """Longer and shorter widths (hi, lo) of the pixel's projection onto the normal."""
    a = np.abs(cos_a) * width
    b = np.abs(sin_a) * height
    return np.maximum(a, b), np.maximum(np.minimum(a, b), 1e-6 * (width + height))


def coverage(d: np.ndarray, hi: np.ndarray, lo: np.ndarray):
    """Coverage and its derivative from the signed distance and the :func:`footprint`."""
    t = np.abs(d)
    u = np.clip(0.5 * (hi + lo) - t, 0.0, None)  # distance from the far end of the support
    flat = t <= 0.5 * (hi - lo)
    inv = 1.0 / hi
    half = np.where(flat, 0.5 - t * inv, u * u * (0.5 * inv / lo))
    dens = np.where(flat, inv, u * (inv / lo))
    return np.where(d >= 0, 1.0 - half, half), dens
