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


def edge_coverage(
    d: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray, width: float = 1.0, height: float = 1.0
):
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
    """Coverage and its derivative from the signed distance and the :func:`footprint`.

    The projected density is flat, ``1 / hi``, for ``|d| <= (hi - lo) / 2`` and falls
    linearly to 0 at ``|d| = (hi + lo) / 2``; the covered fraction is its integral.
    """
    t = np.abs(d)
    inv = 1.0 / hi
    u = np.maximum(0.5 * (hi + lo) - t, 0.0)  # distance from the far end of the support
    ramp = u * (inv / lo)
    dens = np.minimum(ramp, inv)  # the ramp reaches the flat density where the flat part starts
    half = np.where(ramp < inv, 0.5 * u * ramp, 0.5 - t * inv)
    return np.where(d >= 0, 1.0 - half, half), dens
