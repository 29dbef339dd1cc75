"""Figure 15's fit: ξL, ξS, μf, ΦL from separations measured at several θ across many runs.

The measured points are the per-θ-bin mean and standard deviation of ξ0 across
inverted-pair runs (each ξ0 from the fall time of eq. (3.2); binned by
:func:`sedtrack.fits.theta_bins.points_by_theta`).  The model is the distribution of ξ at each θ
over the first-contact ensemble of eq. (5.1): β0 uniform on [−ΦL, 0], θ0 weighted by
sinθ0 cosθ0 on [0, θ], as weighted samples plus a point mass at ξS
(:func:`sedtrack.model.encounter.sample_separations`, its batched ``method="fast"``, which needs
small bumps).  The fit matches the distribution's mean to each bin's mean, weighted by
the bin's standard error SD/√n (n runs), so ``scale_covar=False`` by default: the
errors are known, and χ²_ν ≈ 1 checks them.

Which parameters are free is the caller's choice and is stated in the result (the
``fixed`` estimates and ``notes``): by default ξL and μf are free, while ξS and ΦL are
held fixed (paper §5: ξS from eq. (3.2) at small θ, ΦL from micrographs), as are γ, λ
and the closure always.  The time scale u1⁰/a1 does not enter: ξ is read as a function
of θ.

Approximations, stated: the model is evaluated at each bin's midpoint θ, not averaged
over the bin's unknown spread of θ; the ensemble is a finite quadrature
(``n_theta0 × n_beta0`` interactions) whose error against the converged average is
measured in reports/accuracy/ensembles.md, not removed here.

The accuracy and coverage of this fit on seeded repeats at figure 15's parameters,
and the bias of fitting one closure's data with the other, are in
reports/fitting/separations.md and reports/fitting/coverage.md.  ⟨ξ⟩ changes little
with μf, so μf's standard error is much larger than the bins': read μf's interval, or
profile it (:func:`sedtrack.fits.engine.profile` with :class:`SeparationResidual`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import lmfit
import numpy as np
import pandas as pd

from sedtrack.files.toml_schema import integer
from sedtrack.fits.engine import FitResult, FitSettings, fit, profile, with_systematics
from sedtrack.fits.settings import MU_F_RANGE, SEPARATION_PARAMS, SeparationSettings
from sedtrack.model.contact.params import ContactParams
from sedtrack.model.encounter import sample_separations
from sedtrack.model.encounter.ensemble import theta0_nodes

#: The contact parameters eq. (5.1) depends on that a separation fit may vary.
PARAMS = SEPARATION_PARAMS
#: Free by default (§5: ξS from (3.2) at small θ, ΦL from micrographs).
DEFAULT_FREE = SeparationSettings.free
#: Bounds of each parameter during a fit (dimensionless; ΦL in radians).
BOUNDS = {
    "xi_L": (1e-4, 0.5),
    "xi_S": (1e-5, 0.5),
    "mu_f": MU_F_RANGE,
    "phi_L": (math.radians(1.0), math.pi / 2),
}
#: Residual of a trial point where the contact model failed: large, finite.
PENALTY = 1e3
#: Columns a binned table must have (those of :func:`sedtrack.fits.theta_bins.points_by_theta`).
COLUMNS = ("theta_mid", "runs", "mean_xi", "sd_xi")


@dataclass(frozen=True)
class Distribution:
    """The distribution of ξ at one θ: weighted samples plus a point mass at ξS.

    ``weights`` and ``p_S`` sum to 1 (:meth:`sedtrack.model.encounter.Ensemble.distribution`).
    """

    theta: float
    samples: np.ndarray
    weights: np.ndarray
    p_S: float
    xi_S: float

    @property
    def mean(self) -> float:
        """⟨ξ(θ)⟩ of eq. (5.1)."""
        return float(np.dot(self.weights, self.samples) + self.p_S * self.xi_S)

    @property
    def sd(self) -> float:
        """Standard deviation of ξ across the ensemble (figure 15's model spread)."""
        m = self.mean
        var = np.dot(self.weights, (self.samples - m) ** 2) + self.p_S * (self.xi_S - m) ** 2
        return float(math.sqrt(max(var, 0.0)))


@dataclass(frozen=True)
class SeparationModel:
    """What a separation fit always holds fixed: γ, λ, the closure and the ensemble size.

    Parameters
    ----------
    gamma, lam : float
        Density ratio γ and size ratio λ (validated as :class:`ContactParams` does).
    closure : {"paper", "consistent"}
        The contact model's closure.
    n_theta0, n_beta0 : int
        Quadrature nodes of eq. (5.1) in u = sin²θ0 and in β0, in [2, 1024].
    """

    gamma: float
    lam: float
    closure: str = "consistent"
    n_theta0: int = 16
    n_beta0: int = 16

    def __post_init__(self) -> None:
        integer("n_theta0", self.n_theta0, 2, 1024)
        integer("n_beta0", self.n_beta0, 2, 1024)
        # γ, λ and the closure are validated by the contact model's own checks
        ContactParams(
            xi_L=0.05,
            xi_S=0.01,
            phi_L=0.5,
            gamma=self.gamma,
            lam=self.lam,
            mu_f=0.1,
            closure=self.closure,
        )

    def params(self, xi_L: float, xi_S: float, mu_f: float, phi_L: float) -> ContactParams:
        """The full contact parameters (validated; ΦL in radians)."""
        return ContactParams(
            xi_L=xi_L,
            xi_S=xi_S,
            phi_L=phi_L,
            gamma=self.gamma,
            lam=self.lam,
            mu_f=mu_f,
            closure=self.closure,
        )

    def distributions(self, values: Mapping[str, float], theta) -> tuple[Distribution, ...]:
        """The distribution of ξ at each θ (rad, in (0, π/2]) over the (5.1) ensemble."""
        p = self.params(**{k: float(values[k]) for k in PARAMS})
        ens = sample_separations(
            p, theta, n_theta0=self.n_theta0, n_beta0=self.n_beta0, method="fast"
        )
        return tuple(
            Distribution(float(t), *ens.distribution(i), xi_S=p.xi_S)
            for i, t in enumerate(ens.theta)
        )

    def means(self, values: Mapping[str, float], theta) -> np.ndarray:
        """⟨ξ(θ)⟩ of eq. (5.1) at each θ (rad), from :meth:`distributions`."""
        return np.array([d.mean for d in self.distributions(values, theta)])


class SeparationResidual:
    """The fit's residual ``(params, theta, mean_xi, se)``: (⟨ξ⟩ − mean)/se per bin.

    Also what :func:`sedtrack.fits.engine.profile` takes to profile a parameter of a
    :func:`fit_separations` result.  The last ensemble is cached; ``failures`` lists the
    trial points where the contact model raised (their residuals are :data:`PENALTY`).
    """

    def __init__(self, model: SeparationModel):
        self.model = model
        self._key, self._value = None, None
        self.failures: list[str] = []

    def __call__(self, p, theta, mean_xi, se):
        key = tuple(float(p[k]) for k in PARAMS)
        if key != self._key:
            try:
                value = self.model.means(dict(zip(PARAMS, key, strict=True)), theta)
            except (ArithmeticError, ValueError, RuntimeError) as err:  # say where, go on
                at = ", ".join(f"{k} = {v:.6g}" for k, v in zip(PARAMS, key, strict=True))
                self.failures.append(f"{at}: {type(err).__name__}: {err}")
                value = np.full(theta.shape, np.nan)
            self._key, self._value = key, value
        r = (self._value - mean_xi) / se
        return np.where(np.isfinite(r), r, PENALTY)


def measured_bins(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """θ (rad), mean ξ and its standard error SD/√n per usable bin, and bins dropped.

    A bin is usable with at least two runs and a finite, positive SD (one run has no
    spread to weight it by).
    """
    if not isinstance(table, pd.DataFrame) or any(c not in table for c in COLUMNS):
        raise ValueError(
            f"table: must be a DataFrame with columns {', '.join(COLUMNS)} "
            "(sedtrack.fits.theta_bins.points_by_theta)"
        )
    theta_deg = table["theta_mid"].to_numpy(dtype=float)
    if not np.all((theta_deg > 0) & (theta_deg <= 90)):
        raise ValueError(f"table: theta_mid = {theta_deg.tolist()!r} must be in (0, 90] degrees")
    runs = table["runs"].to_numpy(dtype=float)
    mean, sd = table["mean_xi"].to_numpy(dtype=float), table["sd_xi"].to_numpy(dtype=float)
    use = (runs >= 2) & np.isfinite(sd) & (sd > 0) & np.isfinite(mean)
    return (np.radians(theta_deg[use]), mean[use], sd[use] / np.sqrt(runs[use]), int((~use).sum()))


#: The spread of ξ0 across runs a bin's mean is weighted by: ``measured`` (the sample
#: SD across its runs) or ``model`` (the (5.1) distribution's own SD at the fitted
#: parameters, with each run's measurement σ: a bin of two or three runs cannot
#: estimate a spread).
SPREADS = ("measured", "model")


class ModelSpread:
    """The residual of a fit whose bins' standard errors are the model's: at each bin,
    sqrt(SD²(θ) + σ²)/√n, SD the (5.1) distribution's at the parameters ``at`` (held
    during a fit, :func:`fit_separations` updates them once) and σ the runs' mean
    measurement error."""

    def __init__(self, residual: SeparationResidual, runs, sigma_run, at: Mapping[str, float]):
        self.residual, self.runs, self.sigma_run = residual, runs, sigma_run
        self.at = dict(at)
        self.se = None

    def update(self, theta, at: Mapping[str, float]) -> None:
        """The standard errors at the parameters ``at``."""
        self.at = dict(at)
        sd = np.array([d.sd for d in self.residual.model.distributions(self.at, theta)])
        self.se = np.sqrt(sd**2 + self.sigma_run**2) / np.sqrt(self.runs)

    def __call__(self, p, theta, mean_xi, se):
        return self.residual(p, theta, mean_xi, self.se)


#: Steps of a fit (c) profile, in covariance standard errors, each side (:data:`PROFILE`).
PROFILE_STEPS = (0.5, 1.0, 2.0, 3.5, 6.0)


def fit_separations(
    table: pd.DataFrame,
    model: SeparationModel,
    values: Mapping[str, float],
    free: Sequence[str] = DEFAULT_FREE,
    settings: FitSettings | None = None,
    spread: str = "measured",
    scale_sigma: float = 0.0,
) -> FitResult:
    """Fit the (5.1) means to measured per-θ-bin means of ξ (figure 15).

    Parameters
    ----------
    table : DataFrame
        Per θ bin: ``theta_mid`` (deg), ``runs``, ``mean_xi``, ``sd_xi``
        (:func:`sedtrack.fits.theta_bins.points_by_theta`).  Bins with fewer than two runs are
        dropped, and the result says how many.
    model : SeparationModel
        γ, λ, the closure and the ensemble size, always fixed.
    values : mapping
        ``xi_L, xi_S, mu_f, phi_L`` (ΦL in radians): starting values of the free
        parameters, the values of the fixed ones.
    free : sequence of str
        The parameters to vary (default ξL, μf); the others are fixed, and reported so.
    settings : FitSettings, optional
        Default ``scale_covar=False``: the standard errors SD/√n are taken as known.
    spread : {"measured", "model"}
        Whether each bin's SD is the measured one across its runs, or the model's
        (:data:`SPREADS`, :class:`ModelSpread`; then the table's ``sigma_xi``, the runs'
        mean measurement σ, is added in quadrature when present).
    scale_sigma : float
        The camera scale's 1σ relative uncertainty ε, common to every run: it moves
        every ξ0 alike, by ε(2 + ξ0); refitted with the means so moved, the change is
        the systematic part of every interval
        (:func:`sedtrack.fits.engine.with_systematics`).

    An interval that a covariance would carry past a parameter's bound (μf < 0, ξL at
    ξS) is the profile likelihood's instead, cut at the bound, which the result then
    says the data do not determine (``at_limit``).
    """
    missing = [k for k in PARAMS if k not in values]
    if missing:
        raise ValueError(f"values: missing {', '.join(missing)}; give all of {PARAMS}")
    free = tuple(free)
    if not free or len(set(free)) != len(free) or any(k not in PARAMS for k in free):
        raise ValueError(f"free = {free!r}: a non-empty set of distinct names from {PARAMS}")
    theta, mean, se, dropped = measured_bins(table)
    if theta.size <= len(free):
        raise ValueError(
            f"table: {theta.size} usable bins (≥ 2 runs, SD > 0) for "
            f"{len(free)} free parameters; need more bins than parameters"
        )
    first = float(theta0_nodes(model.n_theta0)[0])
    if theta.min() < first:  # no first contact of the ensemble precedes such a bin
        raise ValueError(
            f"table: a bin at theta = {math.degrees(theta.min()):.4g}° lies "
            f"below the ensemble's first contact angle {math.degrees(first):.4g}°"
            f" (n_theta0 = {model.n_theta0}); drop it or raise n_theta0"
        )
    settings = settings or FitSettings(scale_covar=False)
    p = lmfit.Parameters()
    for k in PARAMS:
        low, high = BOUNDS[k]
        v = float(values[k])
        if not low <= v <= high:
            raise ValueError(
                f"values[{k!r}] = {v!r} is outside the allowed range [{low:g}, {high:g}]"
            )
        if k == "xi_L" and "xi_S" not in free:  # ξL > ξS, ξS fixed
            low = max(low, float(values["xi_S"]) * (1 + 1e-6))
        p.add(k, v, vary=k in free, min=low, max=high)
    if spread not in SPREADS:
        raise ValueError(f"spread = {spread!r}: must be one of {', '.join(SPREADS)}")
    residual = SeparationResidual(model)
    fitted = residual
    if spread == "model":
        used = table[table["runs"].to_numpy(dtype=float) >= 1]
        used = used[np.isin(np.radians(used["theta_mid"].to_numpy(float)), theta)]
        sigma_run = used["sigma_xi"].to_numpy(float) if "sigma_xi" in used else np.zeros(theta.size)
        fitted = ModelSpread(residual, used["runs"].to_numpy(float), sigma_run, values)
        fitted.update(theta, values)
        res = fit(fitted, p, (theta, mean, se), settings)
        fitted.update(theta, {k: res[k].value for k in PARAMS})  # once, at the fit
        res = fit(fitted, res.raw.params, (theta, mean, se), settings)
    else:
        res = fit(residual, p, (theta, mean, se), settings)
    args = (theta, mean, se)
    stopped = not res.raw.success or (
        settings.max_nfev is not None and res.nfev >= settings.max_nfev
    )
    for name in () if stopped else free:  # a fit that stopped early has no intervals
        res = _bounded_interval(fitted, res, name, args)
    # a best fit on a physical bound whose interval the profile cut there is an answer
    # (the data do not determine that end), not a failed fit
    limited = {e.name for e in res.estimates if e.at_limit}
    if res.at_bound and set(res.at_bound) <= limited and res.raw.success:
        kept = tuple(w for w in res.warnings if "ended at its" not in w)
        res = replace(res, converged=True, at_bound=(), warnings=kept)
    sys_notes = []
    if stopped:
        pass
    elif scale_sigma > 0:
        label = f"camera scale (±{100 * scale_sigma:.3g} %)"
        again = fit(fitted, res.raw.params, (theta, mean + scale_sigma * (2 + mean), se), settings)
        moved = {label: {k: abs(again[k].value - res[k].value) for k in free}}
        sys_notes.append(
            f"systematic, {label}: " + ", ".join(f"{k} {v:.2g}" for k, v in moved[label].items())
        )
        res = with_systematics(res, moved)
    else:
        sys_notes.append(
            "systematic: the camera scale's uncertainty is not stated (experiment.toml "
            "scale_sigma_frac), so it is not in the intervals"
        )
    fixed = [
        f"{k} = {math.degrees(values[k]):g}°" if k == "phi_L" else f"{k} = {values[k]:g}"
        for k in PARAMS
        if k not in free
    ]
    notes = [
        f"fixed: {', '.join(fixed + [f'gamma = {model.gamma:g}', f'lam = {model.lam:g}'])}"
        f", closure {model.closure!r}",
        f"model: eq. (5.1) ensemble of {model.n_theta0} x {model.n_beta0} first contacts "
        "(fast path), evaluated at each bin's midpoint theta",
        f"bins weighted by the {spread} spread of ξ0 across runs",
        *sys_notes,
    ]
    warnings = list(res.warnings)
    if dropped:
        warnings.append(f"{dropped} bins dropped: fewer than two runs or no spread")
    if residual.failures:
        warnings.append(
            f"the contact model failed at {len(residual.failures)} trial points "
            f"(penalised), first: {residual.failures[0]}"
        )
    if not res.converged:
        warnings.insert(
            0, "the separation fit did not converge: its values and intervals are not estimates"
        )
    warnings += [w for w in res.warnings if w not in warnings]
    return FitResult(**{**res.__dict__, "warnings": tuple(warnings), "notes": tuple(notes)})


def _bounded_interval(residual, res: FitResult, name: str, args) -> FitResult:
    """``res`` with ``name``'s interval from its profile likelihood when the covariance
    interval reaches past the parameter's bound (or is not finite), or when the contact
    model failed at trial points of the fit (its penalty is a wall the covariance does
    not see: a best fit against it has a covariance interval of no width); cut at the
    bound (:func:`sedtrack.fits.engine.profile`, steps :data:`PROFILE_STEPS`).  An end
    the profile found at a point where the model fails is the model's limit, not the
    data's, and is said so (``at_limit``)."""
    e, p = res[name], res.raw.params[name]
    failed = bool(_residual_of(residual).failures)
    if not failed and np.isfinite(e.stderr) and e.lower > p.min and e.upper < p.max:
        return res
    step = e.stderr if np.isfinite(e.stderr) and e.stderr > 0 else 0.1 * (p.max - p.min)
    if failed:  # a covariance next to a wall is no scale for the profile's steps
        step = max(step, 0.1 * (p.max - p.min))
    offsets = step * np.asarray(PROFILE_STEPS)
    grid = np.unique(np.clip(np.concatenate([e.value - offsets, e.value + offsets]), p.min, p.max))
    prof = profile(residual, res, name, grid, args, stop_beyond=True, xtol=0.05 * step)
    est = prof.estimate(res)
    walls = _model_walls(residual, res, prof, args, 0.05 * step)
    notes = []
    if walls:
        sides = {*filter(None, est.at_limit.replace("both", "lower upper").split()), *walls}
        est = replace(est, at_limit="both" if len(sides) == 2 else sides.pop())
        notes = [
            f"{name}: the contact model fails beyond the {side} end of the interval "
            f"({getattr(est, side):.6g}); that end is the model's limit: these data do "
            f"not determine it"
            for side in sorted(walls)
        ]
    out = res.with_estimate(est)
    return replace(out, warnings=out.warnings + prof.warnings + tuple(notes))


def _residual_of(fitted) -> SeparationResidual:
    """The :class:`SeparationResidual` of a fit's residual (itself, or a ModelSpread's)."""
    return fitted.residual if isinstance(fitted, ModelSpread) else fitted


def _model_walls(residual, res: FitResult, prof, args, xtol: float) -> set[str]:
    """The sides ("lower", "upper") of a profile whose end is where the contact model
    fails: the scan's outermost point on that side was penalised (every bin's residual
    :data:`PENALTY`), a refit just inside the end (2 ``xtol``: the end is located to
    ``xtol``) is not, and one just beyond it, started there, is; a crossing of the
    data's threshold is not penalised on either side.  A refit inside that is penalised
    too (the others' start lies where the model fails) leaves the end the data's."""
    name, value = prof.name, res[prof.name].value
    wall = len(args[0]) * PENALTY**2 * (1 - 1e-9)
    solver = res.settings.solver()

    def refit(v, start):
        p = start.copy()
        p[name].set(value=v, vary=False)
        return lmfit.minimize(residual, p, args=tuple(args), **solver)

    out = set()
    for side, sign in (("lower", -1.0), ("upper", 1.0)):
        past = prof.curve[sign * (prof.curve.value - value) > 0]
        end = getattr(prof, side)
        if past.empty or not np.isfinite(end):
            continue
        outer = past.iloc[0] if side == "lower" else past.iloc[-1]
        if outer.chisqr < wall:
            continue
        inside = refit(end - sign * 2 * xtol, res.raw.params)
        if inside.chisqr < wall and refit(end + sign * 2 * xtol, inside.params).chisqr >= wall:
            out.add(side)
    return out
