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
    a = np.abs(cos_a) * width
    b = np.abs(sin_a) * height
    hi = np.maximum(a, b)
    lo = np.maximum(np.minimum(a, b), 1e-6 * (width + height))
    t = np.abs(d)
    plateau = 0.5 * (hi - lo)
    outer = 0.5 * (hi + lo)
    u = np.clip(outer - t, 0.0, None)  # distance from the far end of the support
    tail = u * u / (2.0 * hi * lo)  # area beyond t in the quadratic piece
    half = np.where(t <= plateau, 0.5 - t / hi, tail)
    dens = np.where(t <= plateau, 1.0 / hi, u / (hi * lo))
    cov = np.where(d >= 0, 1.0 - half, half)
    return cov, dens
