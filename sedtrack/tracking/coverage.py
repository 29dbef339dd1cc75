"""The fraction of a square pixel covered by a straight edge, and its derivative.

A disc edge, seen at the scale of one pixel, is a straight line whose normal makes an
angle alpha with the pixel axes.  The projection of the unit square onto that normal
is the sum of two uniform variables of widths ``a = |cos alpha|`` and ``b = |sin
alpha|``: a trapezoidal density.  Its distribution function, evaluated at the signed
distance ``d`` of the pixel centre inside the edge, is the covered fraction, exact for
a half-plane; for a circle of radius r the curvature changes it by O(1/(24 r)), a
symmetric error that moves a fitted radius slightly (by O(1/r) of a pixel) and no centre.

Optical blur is a Gaussian point spread of standard deviation ``sigma``: the blurred
coverage is the distribution function of the trapezoid's two uniform variables plus a
normal one (:func:`blurred_coverage`), in closed form from the second primitive of the
normal distribution function.  ``sigma`` 0 is the exact trapezoid above.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr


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
        fields of an interlaced frame); a larger "pixel" is a blurred edge model,
        which widens the basin of convergence in the first steps of a fit.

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


#: Footprints narrower than this (px) are taken as a single uniform variable in
#: :func:`blurred_coverage`: the second difference over ``lo`` would lose digits (1e-16
#: of values ~10 over hi * lo), and leaving it out changes the coverage by lo^2 / 24
#: times its third derivative, below 1e-7 for sigma >= 0.05 px.
THIN = 1e-4
_SQRT_2PI = np.sqrt(2.0 * np.pi)


def _normal(x: np.ndarray, sigma: float):
    """Phi(x / sigma) and phi(x / sigma) / sigma: the blur's distribution and density."""
    z = x / sigma
    return ndtr(z), np.exp(-0.5 * z * z) / (_SQRT_2PI * sigma)


def blurred_coverage(d: np.ndarray, hi: np.ndarray, lo: np.ndarray, sigma: float):
    """Coverage of a pixel footprint (:func:`footprint`) blurred by a Gaussian.

    The covered fraction is P(U1 + U2 + N < d) with U1, U2 uniform of widths ``hi``,
    ``lo`` (the pixel's projection on the edge normal) and N normal of standard deviation
    ``sigma`` (px): a second difference of ``G2(x) = ((x^2 + sigma^2) Phi(x / sigma) +
    x sigma^2 phi_sigma(x)) / 2``, the second primitive of ``Phi(x / sigma)``, over the
    footprint's corners ``d +- hi / 2 +- lo / 2``, divided by ``hi lo`` (a first
    difference of ``G1(x) = x Phi + sigma^2 phi_sigma`` over ``hi`` when ``lo`` <
    :data:`THIN`).  The derivative with respect to sigma follows from the heat
    equation, ``dF / d sigma = sigma d^2 F / d d^2``.

    Returns
    -------
    cov, dens, dsigma : arrays
        Coverage, d(cov)/d(d) and d(cov)/d(sigma).
    """
    s2 = sigma * sigma
    thin = lo < THIN
    a, b = 0.5 * hi, np.where(thin, 0.0, 0.5 * lo)
    corners = (d + a + b, d + a - b, d - a + b, d - a - b)
    sign = (1.0, -1.0, -1.0, 1.0)
    cov = np.zeros(np.broadcast(d, hi).shape)
    dens = np.zeros_like(cov)
    curv = np.zeros_like(cov)
    cov_t, dens_t, curv_t = np.zeros_like(cov), np.zeros_like(cov), np.zeros_like(cov)
    for k, (x, sg) in enumerate(zip(corners, sign, strict=True)):
        big, small = _normal(x, sigma)
        g1 = x * big + s2 * small  # primitive of Phi
        g2 = 0.5 * ((x * x + s2) * big + x * s2 * small)  # its primitive
        cov += sg * g2
        dens += sg * g1
        curv += sg * big
        if k in (0, 3):  # the thin form: corners d +- hi / 2, a first difference
            st = 1.0 if k == 0 else -1.0
            cov_t += st * g1
            dens_t += st * big
            curv_t += st * small
    area = hi * np.where(thin, 1.0, lo)
    cov = np.where(thin, cov_t / hi, cov / area)
    dens = np.where(thin, dens_t / hi, dens / area)
    curv = np.where(thin, curv_t / hi, curv / area)
    return np.clip(cov, 0.0, 1.0), dens, sigma * curv
