"""Eqs. (3.1) and (3.2) applied to measured tracks: crossing times with their uncertainty.

The plane fall (3.1) is read from the heavy sphere's centre height z1(t) in a pair table:
the fall distance is the centre displacement d(t) = z_rest − z1(t) (gravity along −z
after the inversion), so no plane line is needed; z_rest is the median height before t0
(or the first sample when the video starts after t0 — the sphere has moved by
U0·δ0/a·t ≪ a then).  The inverted pair (3.2) is read from ξ(t) = 2 gap/(a1 + a2).

Crossing times.  The first sample where a running mean over 2w + 1 samples reaches a
level is found (so a single noisy sample cannot trigger it), and a quadratic is fitted by
least squares to the 2w + 1 samples around it (a straight line if the quadratic has no
real root there); its root is the crossing, and the fit's covariance gives the variance of
the height there, divided by the squared slope for the time variance.  w starts at
:data:`HALF_WINDOW` and doubles while the rise across the window is not resolved above
the noise (very noisy or very slow tracks).  The tracking noise σ is an input, or estimated from the
track itself by the median absolute second difference (white noise: Var Δ² = 6σ²; the
fall's own curvature contributes d''Δt², below 1e-3 px at video rates).

Both estimators refuse (ValueError, with the reason) a track with NaN in its used part, a
track that does not reach the last level, and a track that goes back after t0 by more than
white noise can: the largest drop max_{i<j}(y_i − y_j) of n Gaussian samples rarely exceeds
2σ√(2 ln n) (twice the expected extreme), so the tolerance is σ(2√(2 ln n) + 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sedtrack.estimators.formulas import (
    Estimate,
    roughness_from_fall_times,
    roughness_uncertainty,
    separation_from_times,
    separation_uncertainty,
)

#: Samples on each side of a crossing used by the local quadratic.
HALF_WINDOW = 5
#: Margin, in noise levels, above the extreme-value drop 2σ√(2 ln n) of white noise.
MONOTONE_MARGIN = 3.0


@dataclass(frozen=True)
class Crossing:
    """A crossing time (s, from t0) with its 1σ from tracking noise; ``extrapolated``
    when it lies past the record's last sample (:func:`crossing`)."""

    time: float
    sigma: float
    extrapolated: bool = False


def _clean(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size < 2 * HALF_WINDOW + 2:
        raise ValueError(f"{name}: need a 1-D track of at least {2 * HALF_WINDOW + 2} samples")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(f"{name}: NaN or inf at sample {bad}; drop or fill bad frames first")
    return arr


def noise_level(y) -> float:
    """Robust white-noise σ of a sampled smooth signal: MAD(Δ²y)/(0.6745·√6)."""
    y = np.asarray(y, dtype=float)
    second = np.diff(y, 2)
    mad = float(np.median(np.abs(second - np.median(second))))
    return mad / (0.6744897501960817 * math.sqrt(6.0))


def _median3(y: np.ndarray) -> np.ndarray:
    """Running median of three samples (the two end samples kept)."""
    if y.size < 3:
        return y
    out = y.copy()
    out[1:-1] = np.median(np.stack([y[:-2], y[1:-1], y[2:]]), axis=0)
    return out


def scatter_level(y) -> float:
    """The noise's own standard deviation, correlated from sample to sample or not: the
    largest of the white-noise level (:func:`noise_level`) and the robust SD (MAD) of
    the residuals about local quadratics (Savitzky–Golay) over 2·HALF_WINDOW + 1 samples
    and over a twentieth of the record, each divided by √(1 − 3/window) for the fit's
    own share.  Tracking errors last several frames (ξ of a rendered inverted pair:
    lag-1 correlation 0.97), which second differences do not see."""
    from scipy.signal import savgol_filter

    y = np.asarray(y, dtype=float)
    out = noise_level(y)
    # a window of 2w + 1 samples sees fast errors; one of a twentieth of the record
    # (well beyond a wandering error's correlation, still short of the fall's
    # curvature at video rates) also sees slow ones
    for n in (2 * HALF_WINDOW + 1, 2 * (y.size // 40) + 1):
        if n < 2 * HALF_WINDOW + 1 or y.size < n:
            continue
        r = y - savgol_filter(y, n, 2)
        mad = float(np.median(np.abs(r - np.median(r))))
        out = max(out, mad / 0.6744897501960817 / math.sqrt(1.0 - 3.0 / n))
    return out


def _check_monotone(name: str, y: np.ndarray, sigma: float) -> None:
    """Refuse a track that goes back by more than its noise allows: not a fall from rest.

    The check reads the running median of three samples, so one isolated tracking
    outlier (a single frame off by many σ, as a one-frame fit glitch gives) does not
    refuse a fall; a reversal that lasts two samples or more still does.  The noise
    level is the larger of ``sigma`` and the track's own scatter about a local fit
    (:func:`scatter_level`), so errors correlated from frame to frame do not read as
    a reversal.
    """
    sigma = max(sigma, scatter_level(y))
    y = _median3(y)
    drop = float(np.max(np.maximum.accumulate(y) - y))
    sigmas = 2.0 * math.sqrt(2.0 * math.log(max(y.size, 2))) + MONOTONE_MARGIN
    tol = sigmas * sigma + 1e-12 * float(np.max(np.abs(y)) or 1.0)
    if drop > tol:
        raise ValueError(
            f"{name}: non-monotone track after t0 (goes back by {drop:.3g}, more than "
            f"{sigmas:.3g} noise levels = {tol:.3g}); not a fall from rest"
        )


def _crossing_in_window(t, y, level, sigma, w) -> Crossing | None:
    """Crossing from a local fit over 2w + 1 samples, or None if the window cannot resolve it."""
    smooth = np.convolve(y, np.ones(2 * w + 1) / (2 * w + 1), mode="valid")
    above = np.flatnonzero(smooth >= level)
    if above.size == 0:
        return None
    i = int(above[0]) + w  # index in y of the window centre
    tc, yc = t[i - w : i + w + 1], y[i - w : i + w + 1]
    centre = float(tc.mean())
    scale = float(np.ptp(tc)) or 1.0
    s = (tc - centre) / scale
    for degree in (2, 1):
        design = np.vander(s, degree + 1)
        coef, *_ = np.linalg.lstsq(design, yc, rcond=None)
        shifted = coef.copy()
        shifted[-1] -= level
        roots = np.roots(shifted)
        roots = roots[np.abs(roots.imag) < 1e-12].real
        roots = roots[np.abs(roots) <= 1.0]  # inside (or at the edge of) the window
        if roots.size:
            break
    else:
        return None
    root = float(roots[np.argmin(np.abs(roots))])
    slope = float(np.polyval(np.polyder(coef), root)) / scale
    # The window must rise clearly above the noise, else its slope is not resolved.
    if not slope * scale > 4.0 * sigma / math.sqrt(2 * w + 1) or not slope > 0:
        return None
    powers = root ** np.arange(degree, -1, -1)
    cov = sigma**2 * np.linalg.inv(design.T @ design)
    var_y = float(powers @ cov @ powers)
    return Crossing(centre + root * scale, math.sqrt(max(var_y, 0.0)) / slope)


#: How far past the record's last sample a crossing may be extrapolated, as a fraction
#: of the time the end window spans (:func:`crossing`).
MAX_EXTRAPOLATION = 0.5


def crossing(
    t: np.ndarray, y: np.ndarray, level: float, sigma: float, log: bool = False
) -> Crossing:
    """First time the increasing track ``y(t)`` reaches ``level`` (local least squares).

    The half window starts at :data:`HALF_WINDOW` samples and doubles (up to 8×) while the
    rise across it does not stand clear of the noise.  Where the crossing lies too near
    the record's end for a window centred on it (or just past the end), the law's own
    straight line through the last 2w + 1 samples (w the half window, or twice it)
    gives it (:func:`_end_crossing`: y
    linear in t, or ln y with ``log``, eq. (3.2)'s near-contact law), up to
    :data:`MAX_EXTRAPOLATION` of the window's span past the last sample, with the line's
    uncertainty.  Beyond that the message says how much longer to record.
    """
    if np.any(y >= level):
        for factor in (1, 2, 4, 8):
            w = HALF_WINDOW * factor
            if 2 * w + 1 > y.size:
                break
            found = _crossing_in_window(t, y, level, sigma, w)
            if found is not None:
                return found
    for factor in (1, 2):
        w = HALF_WINDOW * factor
        if 2 * w + 1 > y.size:
            break
        found = _end_crossing(t, y, level, sigma, w, log)
        if isinstance(found, Crossing):
            return found
    if not np.any(y >= level):
        more = f"; {found}" if isinstance(found, str) else ""
        raise ValueError(
            f"the track never reaches {level:.6g} (its maximum is {y.max():.6g}){more}"
        )
    raise ValueError(
        f"cannot locate the crossing of {level:.6g}: the track is too noisy "
        "around it, or does not rise there"
    )


def _end_crossing(t, y, level, sigma, w, log) -> Crossing | str | None:
    """The crossing on the straight line (in ln y with ``log``) through the last 2w + 1
    samples: a :class:`Crossing` when it lies within the window or up to
    :data:`MAX_EXTRAPOLATION` of its span past the end, else what to record (a string),
    or None when the window does not rise clearly above the noise."""
    tc, yc = t[-(2 * w + 1) :], y[-(2 * w + 1) :]
    if log and not np.all(yc > 0):
        return None
    g, gl = (np.log(yc), math.log(level)) if log else (yc, level)
    shape = 1.0 / yc if log else np.ones(yc.shape)  # the noise of g per sample, / sigma
    centre, span = float(tc.mean()), float(np.ptp(tc)) or 1.0
    design = np.vander((tc - centre) / span, 2)
    weights = 1.0 / shape
    coef, *_ = np.linalg.lstsq(design * weights[:, None], g * weights, rcond=None)
    slope = coef[0] / span
    cov = sigma**2 * np.linalg.inv((design * weights[:, None] ** 2).T @ design)
    if not slope * span > 4.0 * float(np.sqrt(cov[0, 0])) or not slope > 0:
        return None
    root = (gl - coef[1]) / coef[0]  # in units of span, from the window's centre
    time = centre + root * span
    if time < tc[0]:
        return None  # the level lies before this window: not an end crossing
    if time > t[-1] + MAX_EXTRAPOLATION * span:
        return (
            f"the line through its last {2 * w + 1} samples reaches it "
            f"{time - t[-1]:.3g} s after the record ends: record at least "
            f"{time - t[-1] + span:.2g} s longer"
        )
    grad = np.array([-root / coef[0], -1.0 / coef[0]]) * span  # d time / d (coef)
    return Crossing(time, float(np.sqrt(grad @ cov @ grad)), time > t[-1])


def _after(t: np.ndarray, t0: float) -> np.ndarray:
    keep = t >= t0
    if np.count_nonzero(keep) < 2 * HALF_WINDOW + 2:
        raise ValueError(f"fewer than {2 * HALF_WINDOW + 2} samples after t0 = {t0!r}")
    return keep


def _check_t0(t0: float, sigma_t0: float) -> None:
    if not math.isfinite(t0):
        raise ValueError(f"t0 = {t0!r}: the inversion instant must be a finite time (s)")
    if not (math.isfinite(sigma_t0) and sigma_t0 >= 0):
        raise ValueError(f"sigma_t0 = {sigma_t0!r}: must be finite and >= 0 (s)")


@dataclass(frozen=True)
class Prepared:
    """A checked track: times, values, the mask of samples at or after t0, noise σ."""

    t: np.ndarray
    y: np.ndarray
    after: np.ndarray
    sigma: float


def prepare(
    t, y, name: str, t0: float, sigma_t0: float, noise: float | None, rising: bool = True
) -> Prepared:
    """Check a track and its t0; estimate the noise; refuse a non-monotone fall.

    ``rising``: the fall increases ``y`` (ξ) or, if False, decreases it (z1).
    """
    t = _clean("t", t)
    y = _clean(name, y)
    if t.shape != y.shape or np.any(np.diff(t) <= 0):
        raise ValueError(f"t and {name} must have the same length and t must increase")
    _check_t0(t0, sigma_t0)
    after = _after(t, t0)
    sigma = noise_level(y[after]) if noise is None else float(noise)
    if not (math.isfinite(sigma) and sigma >= 0):
        raise ValueError(f"the noise of {name} = {noise!r}: must be finite and >= 0")
    _check_monotone(name, y[after] if rising else -y[after], sigma)
    return Prepared(t, y, after, sigma)


def check_radius(radius_m: float) -> float:
    """The sphere radius, refused unless finite and positive."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f"radius_m = {radius_m!r}: must be > 0 (m)")
    return float(radius_m)


def rest_height(t: np.ndarray, z: np.ndarray, t0: float) -> float:
    """z_rest: the median height before t0, or the first sample when none precedes it."""
    before = t < t0
    return float(np.median(z[before])) if np.any(before) else float(z[0])


def roughness_from_track(
    t, z1, radius_m: float, t0: float, sigma_t0: float, noise_m: float | None = None
) -> Estimate:
    """δ0/a by eq. (3.1) from a plane fall's centre height z1(t) (m, z up).

    Parameters
    ----------
    t, z1 : array_like
        Frame times (s, increasing) and the sphere centre height (m).
    radius_m : float
        Sphere radius a (m).
    t0, sigma_t0 : float
        Inversion instant and its 1σ (s).
    noise_m : float, optional
        Tracking noise of z1 (m); estimated from the track when omitted.
    """
    radius_m = check_radius(radius_m)
    p = prepare(t, z1, "z1", t0, sigma_t0, noise_m, rising=False)
    d = rest_height(p.t, p.y, t0) - p.y[p.after]
    tk = p.t[p.after] - t0
    sigma = p.sigma
    ca = crossing(tk, d, radius_m, sigma)
    cd = crossing(tk, d, 2.0 * radius_m, sigma)
    value = roughness_from_fall_times(ca.time, cd.time)
    s_noise, s_t0 = roughness_uncertainty(ca.time, cd.time, ca.sigma, cd.sigma, sigma_t0)
    return Estimate(
        "delta0_over_a",
        value,
        value * s_noise,
        value * s_t0,
        "eq. (3.1) crossing times",
        (("t_a_s", ca.time), ("t_d_s", cd.time), ("noise_m", sigma)),
    )


def separation_from_track(
    t,
    xi,
    t0: float,
    sigma_t0: float,
    xi1: float = 0.05,
    xi2: float = 0.10,
    noise: float | None = None,
) -> Estimate:
    """ξ0 by eq. (3.2) from an inverted pair's ξ(t) and the levels ξ1 < ξ2 (paper: 0.05, 0.10)."""
    p = prepare(t, xi, "xi", t0, sigma_t0, noise)
    tk, xk, sigma = p.t[p.after] - t0, p.y[p.after], p.sigma
    if not 0 < xi1 < xi2 < 1:
        raise ValueError(f"need 0 < xi1 < xi2 < 1, got xi1 = {xi1!r}, xi2 = {xi2!r}")
    c1 = crossing(tk, xk, xi1, sigma, log=True)
    c2 = crossing(tk, xk, xi2, sigma, log=True)
    value = separation_from_times(c1.time, c2.time, xi1, xi2)
    s_noise, s_t0 = separation_uncertainty(c1.time, c2.time, xi1, xi2, c1.sigma, c2.sigma, sigma_t0)
    return Estimate(
        "xi0",
        value,
        value * s_noise,
        value * s_t0,
        "eq. (3.2) crossing times",
        (("t1_s", c1.time), ("t2_s", c2.time), ("noise", sigma)),
    )
