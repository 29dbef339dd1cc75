"""What to record instead, computed from a record that was too short for a fit.

Each function reads the record itself (its usable rows, frame rate, the rates at its
ends, the flags of the rows it lost) and says in words how much longer, or from where,
a user should record so that the fit has what it needs: figure 13's two fits
(:func:`trajectory_advice`), the fall estimators of eqs. (3.1) and (3.2)
(:func:`fall_advice`) and fit (c) across inverted pairs (:func:`bins_advice`).  The
durations are extrapolations at the rate the record shows at its end (θ and ln ξ
linear in time over its last :data:`TAIL` usable rows); they say so, and when a rate
does not point towards what is needed the sentence says that instead of a number.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from sedtrack.files.quality import Quality, usable
from sedtrack.fits.trajectory import MIN_POINTS

#: Usable rows at an end of a record over which its rates are taken (at least).
TAIL = 10
#: A rate counts as a trend when it exceeds this many of its standard errors.
SIGNIFICANT = 3.0
#: ... and when ln ξ changes by at least this much over those rows (ξ by 20 %): a pair in
#: contact drifts by less as it rolls over its bumps, and that drift is no approach.
MIN_CHANGE = 0.2


def _s(seconds: float) -> str:
    return f"{seconds:.3g} s"


def frame_rate(t: np.ndarray) -> float:
    """Frames per second of the times ``t`` (s): 1 / the median step (NaN with < 2)."""
    dt = np.diff(np.sort(np.asarray(t, dtype=float)))
    dt = dt[np.isfinite(dt) & (dt > 0)]
    return 1.0 / float(np.median(dt)) if dt.size else math.nan


def _rate(t: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of ``y`` against ``t``; 0 when it is within :data:`SIGNIFICANT`
    standard errors of 0 (the end of the record shows no trend, only noise); NaN with
    fewer than 3 points."""
    ok = np.isfinite(t) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(t[ok]) == 0:
        return math.nan
    fit = stats.linregress(t[ok], y[ok])
    return float(fit.slope) if abs(fit.slope) > SIGNIFICANT * fit.stderr else 0.0


def _tail(n: int, upstream: bool) -> slice:
    """The rows an end's rates are taken over: :data:`TAIL`, or a fifth of ``n`` if more."""
    k = max(TAIL, n // 5)
    return slice(None, k) if upstream else slice(-k, None)


def _lost(pair: pd.DataFrame, good: np.ndarray, at_end: bool) -> str:
    """The flags of the rows beyond the last (first) usable one, e.g. "BORDER|MISSING"."""
    idx = np.flatnonzero(good)
    if idx.size == 0:
        return ""
    rest = (
        pair["quality"].to_numpy()[idx[-1] + 1 :]
        if at_end
        else pair["quality"].to_numpy()[: idx[0]]
    )
    bits = int(np.bitwise_or.reduce(rest)) if rest.size else 0
    return "|".join(f.name for f in Quality if bits & f)


def trajectory_advice(
    pair: pd.DataFrame, upstream: bool, xi_min: float = 0.1, need: int = MIN_POINTS
) -> str:
    """What to record so that figure 13's fit on one side of θ = 90° has ``need`` rows
    with ξ > ``xi_min`` (upstream: the approach, θ < 90°; else the separation, θ > 90°;
    the defaults are those of :func:`sedtrack.fits.trajectory.fit_offset`).

    Pair table columns: ``t`` (s), ``theta`` (rad), ``xi``, ``quality``.
    """
    good = usable(pair, "xi") & np.isfinite(pair["theta"].to_numpy(float))
    rows = pair[good]
    fps = frame_rate(pair["t"])
    frames = (
        f"{need} frames ({_s(need / fps)} at {fps:.3g} frames/s)" if fps > 0 else f"{need} frames"
    )
    if rows.empty:
        return (
            "no row of this record has a usable θ and ξ: check the tracking (the flags in the "
            "pair table) before recording longer"
        )
    t = rows["t"].to_numpy(float)
    theta = np.degrees(rows["theta"].to_numpy(float))
    xi = rows["xi"].to_numpy(float)
    end = _tail(len(t), upstream)
    te, the, xie = (t[-1], theta[-1], xi[-1]) if not upstream else (t[0], theta[0], xi[0])
    where = "ends" if not upstream else "starts"
    out = [f"the usable record {where} at t = {te:.4g} s with θ = {the:.4g}° and ξ = {xie:.3g}"]
    lost = _lost(pair, good, at_end=not upstream)
    rate_theta = _rate(t[end], theta[end])
    rate_ln = _rate(t[end], np.log(np.clip(xi[end], 1e-9, None)))
    if abs(rate_ln * np.ptp(t[end])) < MIN_CHANGE:  # a touching pair's drift, not a gap opening
        rate_ln = 0.0
    if upstream:
        # on the way in ξ falls: how long before the first row it was still above xi_min
        if xie > xi_min:
            out.append(f"ξ is already above {xi_min:g} there; start at least {frames} earlier")
        elif rate_ln < 0:
            back = math.log(xi_min / xie) / -rate_ln
            out.append(
                f"ξ fell at {-rate_ln:.3g} per s in ln ξ over the first rows, so it was "
                f"{xi_min:g} about {_s(back)} before that: start recording at least "
                f"{_s(back + need / fps)} earlier (t ≈ {te - back - need / fps:.4g} s), "
                "with the heavy sphere released that much higher"
            )
        else:
            out.append(
                f"ξ is not falling over the first rows, so the record does not show the "
                f"approach at all: release the heavy sphere higher above the light one and "
                f"record the approach while ξ > {xi_min:g} for at least {frames}"
            )
        if lost:
            out.append(f"the rows before are flagged {lost}: the spheres were not in view")
        return "; ".join(out)
    extra = 0.0
    if the < 90.0 - 1e-3:
        if rate_theta > 0:
            to90 = (90.0 - the) / rate_theta
            extra += to90
            out.append(
                f"θ rose {rate_theta:.3g}°/s over the last rows: about {_s(to90)} more to 90°"
            )
        else:
            out.append(
                f"θ is not rising over the last rows ({rate_theta:.3g}°/s): at this pace the "
                "pair never passes 90°; release it with a larger horizontal offset"
            )
            return "; ".join(out)
    if xie <= xi_min:
        if rate_ln > 0:
            opening = math.log(xi_min / xie) / rate_ln
            extra += opening
            out.append(
                f"ξ grew at {rate_ln:.3g} per s in ln ξ over the last rows: about "
                f"{_s(opening)} more to reach {xi_min:g}"
            )
        else:
            closing = _approach_time(t, theta, xi, xi_min)
            still = (
                f"ξ shows no growth over the last {_s(t[end][-1] - t[end][0])} (the spheres "
                f"still touch, at ξ ≈ {xie:.3g})"
            )
            if closing is None:
                out.append(f"{still}, and the record shows no approach to mirror")
                out.append(f"record on until the gap opens past {xi_min:g}, then {frames} more")
                return "; ".join(out)
            extra += closing
            out.append(
                f"{still}; on the way in the gap closed from {xi_min:g} in {_s(closing)}, "
                "so expect about as long on the way out"
            )
    extra += need / fps
    total = float(pair["t"].max() - pair["t"].min()) + extra
    out.append(
        f"record about {_s(extra)} longer (≈ {_s(total)} in all), so that {frames} "
        f"lie past θ = 90° with ξ > {xi_min:g}"
    )
    if lost:
        out.append(_view_advice(rows, extra, lost))
    return "; ".join(out)


def _approach_time(t, theta, xi, xi_min) -> float | None:
    """Seconds the gap took on the way in from the last upstream row with ξ > xi_min to
    contact (the first row after it with ln ξ within :data:`MIN_CHANGE` of the smallest
    ξ after it), or None when the record has no such approach."""
    above = np.flatnonzero((theta < 90.0) & (xi > xi_min))
    if above.size == 0 or above[-1] + 1 >= xi.size:
        return None
    rest = np.log(np.clip(xi[above[-1] + 1 :], 1e-9, None))
    touch = np.flatnonzero(rest <= rest.min() + MIN_CHANGE)[0]
    return float(t[above[-1] + 1 + touch] - t[above[-1]])


def _view_advice(rows: pd.DataFrame, extra: float, lost: str) -> str:
    """The view the longer record needs: the rows after the last usable one are
    flagged ``lost``; at the heavy sphere's speed over the last rows it falls so far."""
    tail = rows.iloc[-TAIL:]
    speed = abs(_rate(tail["t"].to_numpy(float), tail["z1"].to_numpy(float)))
    reach = (
        f"; at its speed over the last rows ({1e3 * speed:.3g} mm/s) the heavy sphere falls "
        f"about {1e3 * speed * extra:.3g} mm more in that time: lower or enlarge the side "
        "view by that much (or follow the pair)"
        if np.isfinite(speed)
        else ""
    )
    return f"the rows after the last usable one are flagged {lost}: the pair left the view{reach}"


def fall_advice(t: np.ndarray, y: np.ndarray, t0: float, level: float, what: str) -> str:
    """What to record so that a fall after ``t0`` reaches ``level``: ``y`` (the usable
    track: a gap or a fall distance, growing after t0) against ``t`` (s); ``what``
    names ``y`` and its unit in words."""
    fps = frame_rate(t)
    after = t >= t0
    if after.sum() == 0:
        return f"no usable row after the inversion t0 = {t0:g} s: record the fall after t0"
    ta, ya = t[after], y[after]
    out = [
        f"the usable fall runs {_s(ta[-1] - t0)} after t0 = {t0:g} s "
        f"({after.sum()} rows) and reaches {what} = {ya.max():.3g}; the estimators need {level:.3g}"
    ]
    if ya.max() >= level:
        out.append("the level is reached: the failure lies elsewhere (see its reason)")
        return "; ".join(out)
    rate = _rate(ta[-TAIL:], np.log(np.clip(ya[-TAIL:], 1e-12, None)))
    if not rate > 0:
        out.append(f"{what} is not growing at the end: check the inversion time and the tracking")
        return "; ".join(out)
    more = math.log(level / ya[-1]) / rate + 5 / fps
    out.append(
        f"it grows {rate:.3g} per s in its logarithm over the last rows: record about "
        f"{_s(more)} longer after t0 (≈ {_s(ta[-1] - t0 + more)} of fall in all)"
    )
    return "; ".join(out)


def bins_advice(binned: pd.DataFrame | None, need: int, first_deg: float, width_deg: float) -> str:
    """What runs fit (c) lacks: ``binned`` has ``theta_lo, theta_hi, runs`` per reached
    θ bin; it needs ``need`` bins with two or more runs between ``first_deg`` and 90°."""
    binned = (
        binned if binned is not None else pd.DataFrame(columns=["theta_lo", "theta_hi", "runs"])
    )
    full = binned[binned["runs"] >= 2]
    single = binned[binned["runs"] == 1]
    short = max(0, need - len(full))
    out = [f"{len(full)} θ bin(s) hold two or more runs; the fit needs {need}"]
    seconds = [f"{r.theta_lo:g}–{r.theta_hi:g}°" for r in single.itertuples()][:short]
    if seconds:
        out.append("record one more run with θ at inversion in each of " + ", ".join(seconds))
    short -= len(seconds)
    if short > 0:
        reached = set(binned["theta_lo"].round(6))
        free = [
            lo
            for lo in np.arange(math.ceil(first_deg / width_deg) * width_deg, 90.0, width_deg)
            if round(lo, 6) not in reached
        ][:short]
        out.append(
            "and two runs each in "
            + ", ".join(f"{lo:g}–{lo + width_deg:g}°" for lo in free)
            + " (bins no run reached yet)"
        )
    return "; ".join(out)
