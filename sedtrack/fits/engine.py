"""Least-squares fits with honest uncertainties, on lmfit.

The fits of the paper's figures 13-15 (Δŷ0 and ξ from a trajectory, β0, μf, ξL from
the rotations, ξL, ξS, μf, ΦL from the separations of eq. (5.1)) share one machinery,
built here independently of the contact model:

- :func:`fit`: one least-squares fit returning a :class:`FitResult` with values,
  standard errors, confidence intervals at a stated level, the correlation matrix,
  which parameters were fixed, and whether the fit converged (a fit that did not
  converge, ended on a parameter bound, or whose covariance could not be estimated,
  says so).
- :func:`multistart`: several fits from a grid of starts of one parameter, for
  objectives with several minima; β0 is periodic in ΦL, so its χ² has one minimum
  per period and local fits started in the wrong one stay there.
- :func:`profile`: the profile likelihood of one parameter (each other parameter
  refitted at every fixed value), with the interval where Δχ² stays below the
  threshold, for weakly constrained parameters (μf) whose covariance interval is
  not to be trusted.

Intervals.  With ``scale_covar=True`` (the noise level is estimated from the
residuals, lmfit's default) the covariance interval is value ± t·stderr with Student's
t on ndata − nvarys degrees of freedom, and the profile threshold on Δχ²/χ²_ν is t²
(the F(1, ν) quantile); with ``scale_covar=False`` (residuals already divided by known
standard deviations) they are z·stderr and Δχ² ≤ z².  For a model linear in its
parameters both intervals are exact and equal; the tests check that.

Physical bounds.  A profile scanned up to a parameter's bound (μf ≥ 0, ξL > ξS) whose
Δχ² stays below the threshold there ends the interval at the bound and says the data
do not determine that end (:attr:`Estimate.at_limit`), instead of a covariance interval
running symmetrically through it.

Errors the data cannot average out (:func:`with_systematics`).  The camera scale, a
tracking bias measured on rendered scenes, the first-contact angle: each moves every
point alike, so no number of points reduces it.  The caller propagates each (the
parameter's change for a 1σ error of the source) and the interval becomes the
quadrature sum of its statistical part and z times their quadrature sum; both parts
stay in the estimate (``stat_lower``, ``stat_upper``, ``sys_sigma``).

Serially correlated errors (:func:`ar1_refit`).  Both intervals assume independent
errors; errors correlated from one point to the next (a tracker's angle errors are, frame
to frame) make them too narrow by about the square root of the integrated
autocorrelation time τ_int = 1 + 2 Σ_k ρ_k (the effective sample size is n/τ_int).  The
remedy chosen is feasible generalised least squares with an AR(1) error model in each
segment of the residual (Prais & Winsten 1954; Cochrane & Orcutt 1949): ρ of each
segment is estimated from the independent-error fit's residuals (lag-1 autocorrelation,
corrected for its O(1/n) bias, Marriott & Pope 1954), the residual is prewhitened
(:func:`prewhiten`) and the fit repeated, so the covariance and the profile likelihood
of the refit are those of independent errors again, with no change to either machinery.
Why not the alternatives: a kernel (Newey & West 1987; Bartlett or Parzen lag window,
Priestley 1981, ch. 6) estimate of τ_int from residuals is unbiased only with a lag cut
M several τ_int long, and over the ~60 points of one encounter at ρ = 0.7 (τ_int = 5.7)
its standard error is then of the order of τ_int itself (Madras & Sokal 1988, var τ̂ ≈
2(2M + 1)τ²/n), while at the usual cut (Newey–West's M = 4 (n/100)^(2/9) = 3) the
Bartlett sum's expectation is 2.7; a block bootstrap needs blocks several τ_int long,
so only a few blocks per encounter, and refits of a costly model per resample.  The
AR(1) model has one parameter per segment, estimated to ±√((1 − ρ²)/n); its τ_int =
(1 + ρ)/(1 − ρ) (:func:`integrated_time`) is reported, and the whitened residuals' own
lag-1 autocorrelation is checked (a warning for errors far from AR(1); it does not
see a second, slower time scale, see :data:`WHITE_Z`).  With
independent errors ρ̂ ≈ 0 and the refit reproduces the first fit to within noise.  The
cost is one more local fit (and the profiles are run on the prewhitened residual).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import lmfit
import numpy as np
import pandas as pd
from scipy import optimize, stats

#: The default confidence level: one standard deviation of a normal distribution.
ONE_SIGMA = float(stats.norm.cdf(1) - stats.norm.cdf(-1))

Residual = Callable[..., np.ndarray]


@dataclass(frozen=True)
class FitSettings:
    """How a fit is run.

    Parameters
    ----------
    level : float
        Confidence level of the intervals, in (0, 1); default one sigma (0.6827).
    scale_covar : bool
        True when the residuals are not divided by known standard deviations, so the
        noise level is estimated from the fit (see the module docstring).
    max_nfev : int or None
        Stop after this many evaluations of the residual; the fit then reports that it
        did not converge.
    tolerance : float or None
        The relative tolerances ``ftol`` and ``xtol`` of Levenberg–Marquardt (MINPACK's
        default 1.5e-8 when None): a costly model may stop sooner.
    """

    level: float = ONE_SIGMA
    scale_covar: bool = True
    max_nfev: int | None = None
    tolerance: float | None = None

    def __post_init__(self):
        if not 0 < self.level < 1:
            raise ValueError(f"level = {self.level!r}: must be in (0, 1)")
        if self.max_nfev is not None and self.max_nfev < 1:
            raise ValueError(f"max_nfev = {self.max_nfev!r}: must be at least 1")
        if self.tolerance is not None and not 0 < self.tolerance < 1:
            raise ValueError(f"tolerance = {self.tolerance!r}: must be in (0, 1)")

    def solver(self) -> dict:
        """Keyword arguments of ``lmfit.minimize`` for these settings."""
        out = {"method": "leastsq", "scale_covar": self.scale_covar, "max_nfev": self.max_nfev}
        if self.tolerance is not None:
            out.update(ftol=self.tolerance, xtol=self.tolerance)
        return out

    def quantile(self, dof: int) -> float:
        """The two-sided multiplier of the standard error: t on ``dof``, or z."""
        p = 0.5 + self.level / 2
        if self.scale_covar:
            if dof < 1:
                raise ValueError(f"dof = {dof}: the noise cannot be estimated from the fit")
            return float(stats.t.ppf(p, dof))
        return float(stats.norm.ppf(p))


@dataclass(frozen=True)
class Estimate:
    """One parameter's estimate: value, standard error and interval (NaN if unknown).

    ``lower``, ``upper`` bound the whole interval at the fit's level: the statistical
    one (``stat_lower``, ``stat_upper``: covariance or profile, from the data's scatter)
    widened on each side, in quadrature, by ``z · sys_sigma`` (:func:`with_systematics`),
    the 1σ of the errors the data cannot average out (camera scale, tracking bias,
    timing).  ``at_limit`` names the side(s), "lower", "upper" or "both", where the
    interval reached the parameter's physical bound (μf ≥ 0, ξL > ξS …) before the
    data bounded it: the data do not determine that end, the bound does.
    """

    name: str
    value: float
    stderr: float
    lower: float
    upper: float
    fixed: bool
    method: str  # "covariance", "profile" or "fixed"
    sys_sigma: float = 0.0
    stat_lower: float = np.nan
    stat_upper: float = np.nan
    at_limit: str = ""

    def __post_init__(self):
        # without systematics the statistical interval is the interval
        if np.isnan(self.stat_lower) and np.isnan(self.stat_upper) and self.sys_sigma == 0:
            object.__setattr__(self, "stat_lower", self.lower)
            object.__setattr__(self, "stat_upper", self.upper)


#: Fit parameters that are angles: radians in the fits, degrees (``NAME_deg``) where people
#: read them (:meth:`FitResult.report`, :func:`sedtrack.fits.records.estimates_table`).
ANGLES = ("beta0", "theta0", "c1", "c2", "phi_L")
#: The columns of an estimate in the parameter's unit (degrees for :data:`ANGLES`).
VALUE_COLUMNS = ("value", "stderr", "lower", "upper", "stat_lower", "stat_upper", "sys_sigma")


@dataclass(frozen=True, repr=False)
class FitResult:
    """The outcome of a fit; ``print(result)`` shows its report (:meth:`report`).

    ``converged`` is False when the optimiser stopped early or failed, or when a varied
    parameter ended on one of its bounds (``at_bound`` names them: the minimum lies
    beyond the bound, or the model cannot fit the data); ``warnings`` says why, and also
    when the covariance (so every covariance interval) could not be estimated.
    ``notes`` state what a model held fixed beyond the parameters listed
    (for example the contact parameters of a rotation fit).  ``correlations`` is the
    correlation matrix of the varied parameters.  ``serial`` is the AR(1) error model
    the fit was prewhitened with (:func:`ar1_refit`), None for independent errors.
    """

    estimates: tuple[Estimate, ...]
    correlations: pd.DataFrame
    converged: bool
    message: str
    chisqr: float
    redchi: float
    ndata: int
    nvarys: int
    nfev: int
    settings: FitSettings
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    at_bound: tuple[str, ...] = ()
    starts: pd.DataFrame | None = None
    serial: SerialCorrelation | None = None
    raw: Any = field(default=None, repr=False, compare=False)

    def __getitem__(self, name: str) -> Estimate:
        for e in self.estimates:
            if e.name == name:
                return e
        raise KeyError(name)

    @property
    def fixed(self) -> list[str]:
        """The names of the parameters held fixed."""
        return [e.name for e in self.estimates if e.fixed]

    def table(self) -> pd.DataFrame:
        """One row per parameter: value, stderr, interval, fixed, method; for reports."""
        return pd.DataFrame([e.__dict__ for e in self.estimates])

    def table_for_people(self) -> pd.DataFrame:
        """:meth:`table` with the angles (:data:`ANGLES`) in degrees, named ``NAME_deg``,
        and the level of every interval in a ``level`` column.

        ``lower, upper`` bound the whole interval, ``stat_lower, stat_upper`` its
        statistical part, ``sys_sigma`` the 1σ of the systematic part; ``at_limit`` names
        an end a physical bound set (:class:`Estimate`)."""
        table = self.table()
        angle = table["name"].isin(ANGLES).to_numpy()
        for col in VALUE_COLUMNS:
            table[col] = np.where(angle, np.degrees(table[col].to_numpy(float)), table[col])
        table["name"] = [f"{n}_deg" if a else n for n, a in zip(table["name"], angle, strict=True)]
        table.insert(table.columns.get_loc("lower"), "level", self.settings.level)
        return table

    def report(self) -> str:
        """The fit in words and a table, as lmfit's ``fit_report``: status, χ², the estimates
        with their intervals at :attr:`FitSettings.level` (angles in degrees), the
        correlations of the varied parameters, the notes and the warnings."""
        status = "converged" if self.converged else "NOT converged"
        if self.at_bound:
            status += f" (at a bound: {', '.join(self.at_bound)})"
        lines = [
            f"[[Fit]] {status}",
            f"    data points {self.ndata}, varied {self.nvarys}, evaluations {self.nfev}",
            f"    chi-square {self.chisqr:.6g}, reduced chi-square {self.redchi:.6g}",
            f"[[Estimates]] intervals at level {self.settings.level:.3f} (angles in degrees)",
        ]
        table = self.table_for_people().drop(columns=["fixed", "level"])
        lines += [
            "    " + row
            for row in table.to_string(index=False, float_format=lambda v: f"{v:.6g}").splitlines()
        ]
        names = list(self.correlations.index)
        pairs = [
            (a, b, float(self.correlations.loc[a, b]))
            for i, a in enumerate(names)
            for b in names[i + 1 :]
        ]
        if pairs:
            lines.append("[[Correlations]] of the varied parameters")
            lines += [f"    C({a}, {b}) = {r:+.3f}" for a, b, r in pairs]
        for head, items in (("[[Notes]]", self.notes), ("[[Warnings]]", self.warnings)):
            if items:
                lines.append(head)
                lines += [f"    {item}" for item in items]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def __repr__(self) -> str:
        values = ", ".join(f"{e.name}={e.value:.6g}" for e in self.estimates if not e.fixed)
        return f"<FitResult {'converged' if self.converged else 'not converged'}: {values}>"

    def with_estimate(self, estimate: Estimate) -> FitResult:
        """This result with one parameter's estimate replaced (e.g. by its profile)."""
        return _replace(
            self,
            estimates=tuple(estimate if e.name == estimate.name else e for e in self.estimates),
        )


def _replace(result: FitResult, **changes) -> FitResult:
    return FitResult(**{**result.__dict__, **changes})


def fit(
    residual: Residual,
    params: lmfit.Parameters,
    args: Sequence[Any] = (),
    settings: FitSettings | None = None,
) -> FitResult:
    """One least-squares fit (Levenberg-Marquardt) of ``residual(params, *args)``.

    Parameters with ``vary=False`` are fixed and reported as such.  Covariance
    intervals follow the module docstring.
    """
    settings = settings or FitSettings()
    raw = lmfit.minimize(residual, params, args=tuple(args), **settings.solver())
    notes = []
    stopped = settings.max_nfev is not None and raw.nfev >= settings.max_nfev
    converged = bool(raw.success) and not stopped
    if stopped:
        notes.append(f"did not converge: stopped after {raw.nfev} evaluations (max_nfev)")
    elif not raw.success:
        notes.append(f"did not converge: {raw.message}")
    at_bound = _at_bound(raw.params)
    converged = converged and not at_bound
    notes += [
        f"did not converge: {name} ended at its {side} bound {b:.6g}" for name, side, b in at_bound
    ]
    if not raw.errorbars:
        notes.append("the covariance could not be estimated: no covariance intervals")
    dof = raw.ndata - raw.nvarys
    q = settings.quantile(dof) if raw.errorbars else np.nan
    estimates = []
    for name, p in raw.params.items():
        if not p.vary:
            estimates.append(Estimate(name, p.value, 0.0, p.value, p.value, True, "fixed"))
            continue
        se = p.stderr if raw.errorbars and p.stderr is not None else np.nan
        estimates.append(
            Estimate(name, p.value, se, p.value - q * se, p.value + q * se, False, "covariance")
        )
    names = list(raw.var_names)
    if raw.errorbars and raw.covar is not None:
        sd = np.sqrt(np.diag(raw.covar))
        corr = raw.covar / np.outer(sd, sd)
    else:
        corr = np.full((len(names), len(names)), np.nan)
    return FitResult(
        estimates=tuple(estimates),
        correlations=pd.DataFrame(corr, index=names, columns=names),
        converged=converged,
        message=str(raw.message),
        chisqr=float(raw.chisqr),
        redchi=float(raw.redchi),
        ndata=int(raw.ndata),
        nvarys=int(raw.nvarys),
        nfev=int(raw.nfev),
        settings=settings,
        warnings=tuple(notes),
        at_bound=tuple(name for name, _, _ in at_bound),
        raw=raw,
    )


#: A varied parameter within this fraction of its bounded range (or, with one bound,
#: of max(1, |bound|)) of a bound has ended there: lmfit's bounded transform reaches a
#: bound only asymptotically, so an optimum pushed onto it stops a few 1e-9 away.
BOUND_TOL = 1e-6


def _at_bound(params: lmfit.Parameters) -> list[tuple[str, str, float]]:
    """(name, 'lower' or 'upper', bound) of each varied parameter that ended on a bound."""
    out = []
    for name, p in params.items():
        if not p.vary:
            continue
        lo, hi = p.min, p.max
        span = hi - lo if np.isfinite(lo) and np.isfinite(hi) else None
        for side, b in (("lower", lo), ("upper", hi)):
            if np.isfinite(b):
                tol = BOUND_TOL * (span if span is not None else max(1.0, abs(b)))
                if abs(p.value - b) <= tol:
                    out.append((name, side, float(b)))
    return out


def wrap(value: float, period: float, origin: float = 0.0, closed: str = "left") -> float:
    """``value`` moved by whole periods into [origin, origin + period), or into
    (origin, origin + period] with ``closed="right"``."""
    if closed == "right":
        return origin + period - (origin + period - value) % period
    if closed != "left":
        raise ValueError(f"closed = {closed!r}: must be 'left' or 'right'")
    return origin + (value - origin) % period


def multistart(
    residual: Residual,
    params: lmfit.Parameters,
    name: str,
    starts: Sequence[float],
    args: Sequence[Any] = (),
    settings: FitSettings | None = None,
    period: float | None = None,
    origin: float = 0.0,
    others: Sequence[Mapping[str, float]] | None = None,
    closed: str = "left",
) -> FitResult:
    """The best of several fits started at ``params[name] = s`` for each ``s`` in ``starts``.

    ``others``, one mapping per start, sets other parameters' start values with it
    (e.g. the best points of a coarse scan, :func:`sedtrack.fits.rotations.scan_starts`).

    The converged fit with the smallest χ² wins (any fit, if none converged, with a
    warning).  For a periodic parameter (``period``, e.g. β0 with period ΦL) the
    reported value is wrapped into [origin, origin + period) (``closed="right"``:
    (origin, origin + period]), its interval moved with it.  ``result.starts``
    tabulates every start: its final value, χ², and whether it converged, so a
    second minimum is visible.  A second minimum whose χ² is within the confidence
    threshold of the best, at a value more than two intervals away, is a warning: the
    data do not tell the two apart.
    """
    if len(starts) == 0:
        raise ValueError("starts is empty: give at least one start value")
    if name not in params or not params[name].vary:
        raise ValueError(f"name = {name!r}: not a varied parameter of params")
    others = [{}] * len(starts) if others is None else list(others)
    if len(others) != len(starts):
        raise ValueError(f"others: {len(others)} mappings for {len(starts)} starts")
    fits = []
    for s, more in zip(starts, others, strict=True):
        p = params.copy()
        p[name].set(value=s)
        for k, v in more.items():
            p[k].set(value=v)
        fits.append(fit(residual, p, args, settings))
    values = [
        wrap(f[name].value, period, origin, closed) if period else f[name].value for f in fits
    ]
    table = pd.DataFrame(
        {
            "start": list(starts),
            "value": values,
            "chisqr": [f.chisqr for f in fits],
            "converged": [f.converged for f in fits],
        }
    )
    pool = [i for i, f in enumerate(fits) if f.converged] or list(range(len(fits)))
    best_i = min(pool, key=lambda i: fits[i].chisqr)
    best = fits[best_i]
    notes = list(best.warnings)
    if not any(f.converged for f in fits):
        notes.append(f"none of the {len(fits)} starts converged")
    est = best[name]
    if period:
        shift = values[best_i] - est.value
        est = replace(
            est,
            value=est.value + shift,
            lower=est.lower + shift,
            upper=est.upper + shift,
            stat_lower=est.stat_lower + shift,
            stat_upper=est.stat_upper + shift,
        )
    threshold = _threshold(best)
    half = est.upper - est.lower
    for i in pool:
        gap = abs(values[i] - values[best_i])
        if period:
            gap = min(gap, period - gap)
        if (fits[i].chisqr - best.chisqr) / _scale(best) < threshold and gap > 2 * half:
            notes.append(
                f"{name}: a second minimum at {values[i]:.6g} fits as well as "
                f"{values[best_i]:.6g}; the data do not distinguish them"
            )
            break
    return _replace(best.with_estimate(est), warnings=tuple(notes), starts=table)


def with_systematics(result: FitResult, shifts: Mapping[str, Mapping[str, float]]) -> FitResult:
    """``result`` with the errors its data cannot average out in every interval.

    ``shifts[source][name]`` is the 1σ change of parameter ``name`` (its own unit) that
    source ``source`` causes (a camera scale off by its uncertainty, an angle scale,
    the first-contact angle …; the caller propagates each, e.g. by refitting perturbed
    data).  Sources are independent: each parameter's ``sys_sigma`` is their quadrature
    sum, and each end of its interval moves away from the value by the quadrature sum
    of its statistical distance and z·sys_sigma (z the normal quantile of the fit's
    level), not past the parameter's bounds.  The statistical interval stays in
    ``stat_lower``, ``stat_upper``.
    """
    z = float(stats.norm.ppf(0.5 + result.settings.level / 2))
    params = result.raw.params if result.raw is not None else {}
    out = []
    for e in result.estimates:
        sys = math.sqrt(sum(float(s.get(e.name, 0.0)) ** 2 for s in shifts.values()))
        if e.fixed or sys == 0:
            out.append(e)
            continue
        lo = e.value - math.hypot(e.value - e.stat_lower, z * sys)
        hi = e.value + math.hypot(e.stat_upper - e.value, z * sys)
        if e.name in params:
            lo, hi = max(lo, params[e.name].min), min(hi, params[e.name].max)
        out.append(replace(e, lower=lo, upper=hi, sys_sigma=sys))
    return _replace(result, estimates=tuple(out))


def _scale(result: FitResult) -> float:
    """The χ² scale of Δχ²: the reduced χ² when the noise is estimated, else 1."""
    return result.redchi if result.settings.scale_covar else 1.0


def _threshold(result: FitResult) -> float:
    """The Δχ² (scaled) bound of the confidence region of one parameter."""
    return result.settings.quantile(result.ndata - result.nvarys) ** 2


@dataclass(frozen=True)
class Profile:
    """A profile likelihood: χ² against one parameter, the others refitted.

    ``curve`` has columns ``value, chisqr, delta`` (Δχ² scaled as in the module
    docstring) and ``converged``; ``lower``/``upper`` bound the interval where
    ``delta`` ≤ ``threshold``.  Where the profile stays below the threshold up to the
    parameter's bound, that end is the bound and ``at_limit`` names the side ("lower",
    "upper" or "both"); where the scan stopped short of the threshold and of the
    bound, the end is NaN; either way with a warning.
    """

    name: str
    curve: pd.DataFrame
    threshold: float
    lower: float
    upper: float
    warnings: tuple[str, ...]
    at_limit: str = ""

    def estimate(self, best: FitResult) -> Estimate:
        """The parameter's estimate in ``best`` with this profile's interval."""
        e = best[self.name]
        return Estimate(
            e.name,
            e.value,
            e.stderr,
            self.lower,
            self.upper,
            False,
            "profile",
            at_limit=self.at_limit,
        )


def profile(
    residual: Residual,
    best: FitResult,
    name: str,
    values: Sequence[float],
    args: Sequence[Any] = (),
    *,
    stop_beyond: bool = False,
    xtol: float | None = None,
) -> Profile:
    """The profile likelihood of ``name`` around the fit ``best``, on the grid ``values``.

    At each value the parameter is fixed and the others are refitted, each fit
    started from its neighbour's on the way out from the best fit.  Where the scaled
    Δχ² crosses the threshold between two grid values, the crossing is located by
    root-finding on the refitted profile (brentq), not interpolated: to round-off by
    default, to ``xtol`` (absolute, in the parameter's unit) when given.  With
    ``stop_beyond`` each side of the scan stops at its first grid value beyond the
    threshold (the interval needs no more; a costly model is refitted less), so the
    curve does not show a second dip further out.
    """
    if xtol is not None and not xtol > 0:
        raise ValueError(f"xtol = {xtol!r}: must be > 0")
    if best.raw is None or name not in best.raw.params or not best.raw.params[name].vary:
        raise ValueError(f"name = {name!r}: not a varied parameter of the fit")
    values = np.sort(np.asarray(values, dtype=float))
    if values.size < 2:
        raise ValueError("values: give at least two grid values")
    v0 = best[name].value
    scale, threshold = _scale(best), _threshold(best)
    settings = best.settings

    def refit(v: float, start: lmfit.Parameters) -> tuple[float, lmfit.Parameters, bool]:
        p = start.copy()
        p[name].set(value=v, vary=False)
        r = lmfit.minimize(residual, p, args=tuple(args), **settings.solver())
        return float(r.chisqr), r.params, bool(r.success)

    rows: dict[float, tuple[float, bool]] = {}
    starts: dict[float, lmfit.Parameters] = {v0: best.raw.params}
    for side in (values[values >= v0], values[values < v0][::-1]):
        start = best.raw.params
        for v in side:
            chi, start, ok = refit(float(v), start)
            rows[float(v)], starts[float(v)] = (chi, ok), start
            if stop_beyond and (chi - best.chisqr) / scale > threshold:
                break
    grid = sorted(rows)
    curve = pd.DataFrame(
        {
            "value": grid,
            "chisqr": [rows[v][0] for v in grid],
            "delta": [(rows[v][0] - best.chisqr) / scale for v in grid],
            "converged": [rows[v][1] for v in grid],
        }
    )
    notes = []
    if not curve["converged"].all():
        notes.append(f"{name}: {int((~curve['converged']).sum())} profile refits did not converge")
    if (curve["delta"] < -1e-6 * threshold).any():
        notes.append(f"{name}: the profile goes below the best fit: the fit was not at the minimum")

    def crossing(inner: float, outer: float) -> float:
        def g(v):
            return (refit(v, starts[inner])[0] - best.chisqr) / scale - threshold

        tol = xtol if xtol is not None else 1e-12 * max(1.0, abs(v0))
        return float(optimize.brentq(g, inner, outer, xtol=tol))

    bounds, limited = [], []
    p = best.raw.params[name]
    for side, label, limit in (
        (curve[curve.value <= v0][::-1], "lower", p.min),
        (curve[curve.value >= v0], "upper", p.max),
    ):
        out = side[side.delta > threshold]
        if out.empty:
            end = side.value.iloc[-1]
            if np.isfinite(limit) and abs(end - limit) <= BOUND_TOL * max(1.0, abs(limit)):
                notes.append(
                    f"{name}: the interval reaches its {label} bound {limit:.6g}; these "
                    f"data do not determine its {label} end"
                )
                bounds.append(float(limit))
                limited.append(label)
                continue
            notes.append(
                f"{name}: the profile stays below the threshold up to the {label} end "
                f"of the scan ({end:.6g}): the {label} end of the interval is open"
            )
            bounds.append(np.nan)
            continue
        k = side.index.get_loc(out.index[0])
        bounds.append(crossing(side.value.iloc[k - 1] if k > 0 else v0, side.value.iloc[k]))
    at_limit = "both" if len(limited) == 2 else (limited[0] if limited else "")
    return Profile(name, curve, threshold, bounds[0], bounds[1], tuple(notes), at_limit)


# ------------------------------------------------------------- serially correlated errors

#: |ρ| is held below this: at ρ → 1 the whitened residual loses all but the increments
#: (τ_int = 39 at 0.95, more than half the points of one encounter).
RHO_MAX = 0.95
#: The whitened residuals' lag-1 autocorrelation is a warning beyond WHITE_Z/√n: three
#: standard errors of the lag-1 autocorrelation of n independent errors.  A weak check:
#: ρ is estimated from the same lag, so the whitened lag-1 correlation is small by
#: construction (sd 0.02–0.09, :class:`SerialCorrelation`).  It flags oscillating errors
#: but rarely errors with a second, slower time scale, whose τ_int the AR(1) reading
#: underestimates (reports/fitting/rotations_ar1*.md).
WHITE_Z = 3.0


def ar1_coefficient(r: np.ndarray) -> float:
    """The AR(1) coefficient ρ of the series ``r`` (in its order), corrected for bias.

    The least-squares estimate ρ̂ = Σ_t d_t d_(t+1) / Σ_(t<n−1) d_t², d = r − r̄, of a
    stationary AR(1) series of n points with an estimated mean has expectation
    ρ − (1 + 3ρ)/n + O(n⁻²) (Marriott & Pope 1954, Kendall 1954); the value returned
    solves that for ρ: (n ρ̂ + 1)/(n − 3).  Not clipped (see :data:`RHO_MAX`).
    """
    r = np.asarray(r, dtype=float)
    n = r.size
    if n < 8:
        raise ValueError(f"r: {n} points; the autocorrelation needs at least 8")
    d = r - r.mean()
    den = float(d[:-1] @ d[:-1])
    if not den > 0:
        raise ValueError("r: constant series, no autocorrelation")
    return (n * float(d[:-1] @ d[1:]) / den + 1) / (n - 3)


def integrated_time(rho: float) -> float:
    """τ_int = 1 + 2 Σ_k ρ^k = (1 + ρ)/(1 − ρ) of an AR(1) series (the factor by which its
    errors inflate the variance of a mean; the effective sample size is n/τ_int)."""
    if not -1 < rho < 1:
        raise ValueError(f"rho = {rho!r}: must be in (-1, 1)")
    return (1 + rho) / (1 - rho)


def prewhiten(r: np.ndarray, rho: float) -> np.ndarray:
    """Prais–Winsten transform of an AR(1) series of marginal variance σ²: the first point
    unchanged, then (r_t − ρ r_{t−1})/√(1 − ρ²); independent, variance σ², when ρ is right.
    ρ = 0 returns ``r``."""
    r = np.asarray(r, dtype=float)
    if not -1 < rho < 1:
        raise ValueError(f"rho = {rho!r}: must be in (-1, 1)")
    out = r.copy()
    out[1:] = (r[1:] - rho * r[:-1]) / np.sqrt(1 - rho * rho)
    return out


@dataclass(frozen=True)
class SerialCorrelation:
    """The AR(1) error model of each segment of a residual (see :func:`ar1_refit`).

    ``rho`` is the coefficient used (clipped to ±:data:`RHO_MAX`), ``tau_int`` its
    integrated autocorrelation time, ``n`` the segment's points, ``whitened_rho`` the
    lag-1 autocorrelation left in the refit's whitened residuals: of order ρ₂ − ρ₁², so
    near 0 when the errors are AR(1) (its spread: reports/fitting/rotations_ar1*.md),
    beyond :data:`WHITE_Z`/√n a warning.
    """

    segments: tuple[str, ...]
    n: tuple[int, ...]
    rho: tuple[float, ...]
    tau_int: tuple[float, ...]
    whitened_rho: tuple[float, ...]

    def describe(self) -> str:
        """One line for a report: ρ and τ_int per segment."""
        parts = [
            f"{s}: rho = {r:.3f}, tau_int = {t:.2f} (n = {n}, whitened lag-1 {w:+.3f})"
            for s, n, r, t, w in zip(
                self.segments, self.n, self.rho, self.tau_int, self.whitened_rho, strict=True
            )
        ]
        return "errors AR(1) along each segment, fit prewhitened (Prais–Winsten): " + "; ".join(
            parts
        )

    def record(self) -> dict:
        """Strict-JSON-able: the model and, per segment, n, ρ, τ_int and the whitened lag-1."""
        return {
            "model": "AR(1) per segment, prewhitened (Prais-Winsten)",
            "segments": {
                s: {"n": n, "rho": r, "tau_int": t, "whitened_lag1": w}
                for s, n, r, t, w in zip(
                    self.segments, self.n, self.rho, self.tau_int, self.whitened_rho, strict=True
                )
            },
        }


class Prewhitened:
    """``residual`` with each consecutive segment (of ``sizes`` points) prewhitened with
    its own ρ (:func:`prewhiten`); the segments must fill the residual."""

    def __init__(self, residual: Residual, sizes: Sequence[int], rho: Sequence[float]):
        if len(sizes) != len(rho):
            raise ValueError(f"sizes, rho: {len(sizes)} segments and {len(rho)} coefficients")
        self.residual, self.sizes, self.rho = residual, tuple(sizes), tuple(rho)
        self._cuts = np.cumsum(self.sizes)[:-1]

    def split(self, r: np.ndarray) -> list[np.ndarray]:
        """``r`` cut into the segments (ValueError when the sizes do not fill it)."""
        if r.size != sum(self.sizes):
            raise ValueError(
                f"residual of {r.size} points; segments {self.sizes} sum to {sum(self.sizes)}"
            )
        return np.split(r, self._cuts)

    def __call__(self, params, *args):
        parts = self.split(np.asarray(self.residual(params, *args), dtype=float))
        return np.concatenate([prewhiten(r, c) for r, c in zip(parts, self.rho, strict=True)])


def ar1_refit(
    residual: Residual,
    best: FitResult,
    segments: Mapping[str, int],
    args: Sequence[Any] = (),
    refit: Callable[[Residual, lmfit.Parameters], FitResult] | None = None,
) -> tuple[FitResult, Prewhitened]:
    """``best`` refitted with AR(1) errors in each segment; the result and its residual.

    ``segments`` names the consecutive parts of the residual and their lengths (e.g. one
    per sphere's angle), each a series in the order its errors are correlated in (frame
    order).  ρ of each is :func:`ar1_coefficient` of ``best``'s residuals there (clipped
    to ±:data:`RHO_MAX`, with a note), the residual is wrapped in :class:`Prewhitened`
    and refitted from ``best``'s values, by ``refit(residual, params)`` when given (e.g.
    a one-start :func:`multistart` that wraps a periodic parameter), else :func:`fit`
    with ``best``'s settings.  The result's ``serial`` holds ρ, τ_int and the whitened
    residuals' lag-1 autocorrelation; a warning when that exceeds :data:`WHITE_Z`/√n
    (the errors are not AR(1)-like and the intervals may still be too narrow).  Profile
    a parameter of the result with the returned residual (:func:`profile`).
    """
    names, sizes = tuple(segments), tuple(segments.values())
    r0 = np.asarray(residual(best.raw.params, *args), dtype=float)
    parts = Prewhitened(residual, sizes, [0.0] * len(sizes)).split(r0)
    raw_rho = [ar1_coefficient(r) for r in parts]
    rho = [float(np.clip(c, -RHO_MAX, RHO_MAX)) for c in raw_rho]
    whitened = Prewhitened(residual, sizes, rho)
    if refit is None:
        res = fit(whitened, best.raw.params, args, best.settings)
    else:
        res = refit(whitened, best.raw.params)
    left = [ar1_coefficient(r) for r in whitened.split(whitened(res.raw.params, *args))]
    serial = SerialCorrelation(
        names, sizes, tuple(rho), tuple(integrated_time(c) for c in rho), tuple(left)
    )
    notes = [
        f"{s}: estimated rho = {c:.3f} clipped to {k:+.2f} (RHO_MAX)"
        for s, c, k in zip(names, raw_rho, rho, strict=True)
        if c != k
    ]
    notes += [
        f"{s}: the whitened residuals keep a lag-1 autocorrelation {w:+.3f} (more "
        f"than {WHITE_Z:g}/sqrt({n})): the errors are not AR(1)-like, the intervals "
        "may still be too narrow"
        for s, n, w in zip(names, sizes, left, strict=True)
        if abs(w) > WHITE_Z / n**0.5
    ]
    return _replace(res, warnings=res.warnings + tuple(notes), serial=serial), whitened
