"""Figure 14's fit: β0, μf and ξL from both spheres' rotation angles during contact.

The contact model (:func:`sedtrack.model.contact.simulate.simulate`, paper §2) gives φ1 and φ2
along the encounter from first contact at θ0 to θ = π/2.  Measured rotations are
compared with it *as functions of θ*, not of time: θ increases monotonically through
an encounter, and using it as the abscissa removes the two time nuisances, the
contact instant t_c and the rate u1⁰/a1 of T = (t − t_c)·u1⁰/a1 (the viscosity, which
moves 18% between 22 and 25 °C), which only stretch and shift the time axis.

Free: β0 (periodic in ΦL: fitted on the circle, with no bound, and reported in
(−ΦL, 0], :data:`sedtrack.files.units.BETA0_RANGE`), μf, ξL, and the two angle offsets
c1, c2 (the tracker zeroes each angle at its first frame, the model at contact).  The
contact angle θ0 should be given (then it is fixed): free (bounded to the 20°
before the first measured θ), it trades off against β0 and the offsets, so that β0 may
not be identified at all (reports/fitting/rotations_profile.md).  Fixed, and stated in
the result: ξS, ΦL, γ, λ, the closure (and θ0 when given).  Angles in radians, as
:mod:`sedtrack.model` uses them; the caller converts degrees at the boundary.

Why β0 is hard, and what is done about it (reports/fitting/rotations*.md):

- β0 is mostly an offset.  Moving the bump shifts φ1, φ2 by nearly a constant, which
  c1, c2 absorb; only the part of ∂φ/∂β0 that varies along θ (the stage changes it
  moves) identifies β0, so β0 correlates strongly with c1 and with ξL.
- χ² has a kink in β0 where the start changes stage: at β0 = −√(κλ(ξL − ξS)) the
  candidate bump no longer reaches above ξS and contact begins on the small bumps.
  The varying part of ∂φ1/∂β0 jumps there; when the truth lies within a standard
  error of the kink (the figure-4 scene, reports/fitting/rotations_profile.md), the
  curvature at the minimum (the covariance) describes one side of the kink only.
  β0's interval is therefore its profile likelihood's by default (``profiled``,
  :func:`profile_interval`), which follows χ² across the kink.
- The objective has several minima, and from ξL = 3 ξS local fits from a few β0 starts
  can end in a wrong one that reports success (figure 14's scene).  The local
  fits start from the best distinct points of a coarse (β0, ξL) scan
  (:func:`scan_starts`), in which c1, c2 are solved exactly.
- The tracker's angle errors are correlated from frame to frame, which makes intervals
  computed for independent errors too narrow.  By default (``errors="ar1"``) the fit is
  repeated with an AR(1) error model along each sphere's angles, prewhitened (feasible
  generalised least squares, :func:`sedtrack.fits.engine.ar1_refit`; the module docstring of
  :mod:`sedtrack.fits.engine` gives the reasons and references), and the intervals, β0's
  profile included, are those of the prewhitened fit; ρ and τ_int = (1 + ρ)/(1 − ρ) of
  each sphere are in the result (``serial``) and its notes.  The lag is one fitted row
  (rows in θ order, which is frame order during contact, except where tracking noise
  swaps neighbours in θ; unusable rows are dropped, so a row lag can span two frames).

- Errors the data cannot average out: the tracked angles' scale (``angle_scale_sigma``,
  the tracker's residual angle bias on rendered scenes of the experiment,
  reports/fitting/rotation_bias.md) and θ0's uncertainty move every point alike, so
  they are the systematic part of every interval (:func:`systematic_shifts`,
  :func:`sedtrack.fits.engine.with_systematics`); the coverage of the intervals so
  made, at table level and on rendered scenes, is in reports/fitting/coverage.md.

The accuracy and the coverage of these fits on seeded repeats (figure 14's conditions,
the figure-4 scene, AR(1) angle errors, the tracked data_samples/pair_contact) are in
reports/fitting/rotations.md, rotations_profile.md, rotations_ar1.md,
rotations_ar1_white.md and coverage.md.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import replace

import lmfit
import numpy as np
import pandas as pd

from sedtrack.files.units import BETA0_RANGE, fold_beta0
from sedtrack.fits.engine import (
    FitResult,
    FitSettings,
    Prewhitened,
    Residual,
    ar1_refit,
    multistart,
    profile,
    with_systematics,
)
from sedtrack.fits.settings import MU_F_RANGE, ROTATION_ERRORS, FixedContact
from sedtrack.model.contact.simulate import simulate


@functools.lru_cache(maxsize=1024)
def _model_path(
    fixed: FixedContact, beta0: float, mu_f: float, xi_L: float, theta0: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ, φ1, φ2 along the model's contact (cached: the start scan evaluates the same
    grid for every data set of one pair, and a profile revisits its neighbours)."""
    path = simulate(fixed.params(mu_f, xi_L), theta0, beta0, record="state").path
    th = path["theta"].to_numpy()
    if np.any(np.diff(th) < 0):
        raise ValueError("the model's θ decreases during the encounter: θ is no abscissa")
    return th, path["phi1"].to_numpy(), path["phi2"].to_numpy()


def model_rotations(
    fixed: FixedContact, beta0: float, mu_f: float, xi_L: float, theta0: float, theta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """φ1(θ) and φ2(θ) of the model from contact at ``theta0``, at the angles ``theta``.

    ``beta0`` is folded into (−ΦL, 0] first (:func:`sedtrack.files.units.fold_beta0`:
    the bumps repeat every ΦL).
    """
    th, phi1, phi2 = _model_path(fixed, fold_beta0(beta0, fixed.phi_L), mu_f, xi_L, theta0)
    return np.interp(theta, th, phi1, right=np.nan), np.interp(theta, th, phi2, right=np.nan)


#: The parameters that need a new simulation (the offsets c1, c2 do not).
MODEL_PARAMS = ("beta0", "mu_f", "xi_L", "theta0")

#: How far before the first measured θ contact may have begun (rad, 20°).
THETA0_WINDOW = math.radians(20.0)


class RotationResidual:
    """The fit's residual ``(params, theta, phi1, phi2, sigma)``: both angles over their noise.

    Also what :func:`sedtrack.fits.engine.profile` takes to profile a parameter of a
    :func:`fit_rotations` result.  The last simulation is cached, since lmfit's finite
    differences in the offsets c1, c2 repeat it; ``failures`` lists the trial points
    where the contact model raised (their residuals are a finite penalty), and
    ``last_failed`` says whether the last point evaluated was one (or gave no value).
    """

    def __init__(self, fixed: FixedContact):
        self.fixed = fixed
        self._key, self._value = None, None
        self.failures: list[str] = []
        self.last_failed = False

    def __call__(self, p, theta, phi1, phi2, sigma):
        key = tuple(float(p[k]) for k in MODEL_PARAMS)
        if key != self._key:
            try:
                value = model_rotations(self.fixed, *key, theta)
            except (ArithmeticError, ValueError) as err:  # the model failed here: say so
                at = ", ".join(f"{k} = {v:.6g}" for k, v in zip(MODEL_PARAMS, key, strict=True))
                self.failures.append(f"{at}: {type(err).__name__}: {err}")
                nan = np.full(theta.shape, np.nan)
                value = (nan, nan)
            self._key, self._value = key, value
            # failed, or nothing at all to compare (the model ended before the data began)
            self.last_failed = bool(np.isnan(value[0]).all() and np.isnan(value[1]).all())
        m1, m2 = self._value
        r = np.concatenate([m1 + p["c1"] - phi1, m2 + p["c2"] - phi2]) / sigma
        # past the model's θ = π/2 there is nothing to compare: a large, finite penalty
        return np.where(np.isfinite(r), r, 1e3)


#: The coarse scan that seeds the local fits: β0 at this many points over one period
#: (at least twice the starts asked for, :func:`scan_grid`), ξL at these multiples of ξS
#: (with the given start), μf and θ0 at their starts.
SCAN_BETA0 = 12
SCAN_XI_L = (1.5, 2.5, 4.0, 6.0, 9.0)


def scan_grid(phi_L: float, n: int) -> np.ndarray:
    """The scan's β0 values: ``max(SCAN_BETA0, 2 n)`` cell centres over [−ΦL, 0), so that
    ``n`` starts two grid steps apart exist."""
    m = max(SCAN_BETA0, 2 * n)
    return -phi_L + phi_L * (np.arange(m) + 0.5) / m


def scan_starts(
    residual: RotationResidual,
    params: lmfit.Parameters,
    theta: np.ndarray,
    phi1: np.ndarray,
    phi2: np.ndarray,
    n: int,
) -> pd.DataFrame:
    """The ``n`` best points of a coarse (β0, ξL) grid, as starts of the local fits.

    Local fits from a few β0 starts alone end in the wrong minimum when ξL starts far
    from the truth (figure 14's scene: ξL −50% from ξL = 3 ξS with two β0 starts).  On
    the grid (:func:`scan_grid` × :data:`SCAN_XI_L`) the offsets c1, c2 enter linearly
    and are solved exactly (each the mean of measured − model), so each point costs one
    simulation.  A point where the contact model failed (``residual.last_failed``) has
    no χ²: it scores +inf and is dropped, since its constant penalty would otherwise be
    absorbed by the offsets and score 0.  The starts kept are the best remaining points
    whose β0 lie at least two grid steps apart (periodically), so that distinct minima
    are tried; fewer than ``n`` when failures leave fewer; columns ``beta0, xi_L,
    chisqr``.  Raises ValueError when the model failed at every point.
    """
    phi_L = residual.fixed.phi_L
    p = params.copy()
    betas = scan_grid(phi_L, n)
    lo, hi = p["xi_L"].min, p["xi_L"].max
    xis = sorted(
        {float(np.clip(f * residual.fixed.xi_S, lo, hi)) for f in SCAN_XI_L}
        | {float(p["xi_L"].value)}
    )
    rows = []
    for b in betas:
        for x in xis:
            p["beta0"].set(value=b)
            p["xi_L"].set(value=x)
            p["c1"].set(value=0.0)
            p["c2"].set(value=0.0)
            r = residual(p, theta, phi1, phi2, 1.0)  # model − measured, radians
            r1, r2 = r[: theta.size], r[theta.size :]
            chi = float(np.sum((r1 - r1.mean()) ** 2) + np.sum((r2 - r2.mean()) ** 2))
            rows.append((b, x, math.inf if residual.last_failed else chi))
    grid = pd.DataFrame(rows, columns=["beta0", "xi_L", "chisqr"])
    grid = grid[np.isfinite(grid["chisqr"])].sort_values("chisqr")
    if grid.empty:
        raise ValueError(
            f"the contact model failed at all {len(rows)} points of the start "
            f"scan, first: {residual.failures[0]}"
        )
    step = phi_L / betas.size
    kept: list[int] = []
    for i, b in zip(grid.index, grid["beta0"], strict=True):
        gaps = [abs(b - grid.at[j, "beta0"]) for j in kept]
        if all(min(g, phi_L - g) >= 2 * step - 1e-12 for g in gaps):
            kept.append(i)
        if len(kept) == n:
            break
    return grid.loc[kept].reset_index(drop=True)


#: The profile scan's steps, in units of the covariance standard error (each side).
PROFILE_STEPS = (0.5, 1.0, 2.0, 3.0, 5.0, 8.0)
#: The smallest and largest standard error the scan steps by, relative to the value's
#: natural scale (β0: ΦL; μf: 1; ξL: ξL): a covariance that collapsed or blew up at a kink
#: still gives a scan that resolves the interval and stays within a period.
PROFILE_STEP_RANGE = (1e-3, 0.05)
#: Crossings are located to this fraction of the scan step (so of a standard error):
#: the interval's ends themselves vary from sample to sample by a fair fraction of a
#: standard error, so a twentieth of one hardly moves the coverage.
PROFILE_XTOL = 0.05
#: Levenberg–Marquardt's relative tolerances in fit (b) (:class:`FitSettings`): β0 to
#: 1e-6 of a radian, far below its standard error, and cheaper than MINPACK's default.
TOLERANCE = 1e-6


def profile_interval(
    residual: Residual, best: FitResult, name: str, args, phi_L: float
) -> FitResult:
    """``best`` with the interval of ``name`` from its profile likelihood (fitting.profile).

    The scan steps by the covariance standard error (:data:`PROFILE_STEPS`, the step
    clipped to :data:`PROFILE_STEP_RANGE` of the value's scale) and stops on each side
    at the first value beyond the threshold; the profile's warnings (an open end, a
    refit below the best fit) are the result's.  β0's scan stays within ±ΦL/2, where
    the neighbouring period's minimum begins.  ``residual`` is the one ``best`` was
    fitted with: a :class:`RotationResidual`, or the prewhitened one of
    :func:`ar1_rotations`.
    """
    e = best[name]
    scale = {"beta0": phi_L, "mu_f": 1.0}.get(name, abs(e.value))
    lo, hi = (f * scale for f in PROFILE_STEP_RANGE)
    step = float(np.clip(e.stderr, lo, hi)) if np.isfinite(e.stderr) else hi
    offsets = step * np.asarray(PROFILE_STEPS)
    if name == "beta0":
        offsets = offsets[offsets < phi_L / 2]
    values = np.concatenate([e.value - offsets[::-1], e.value + offsets])
    if name != "beta0":  # inside the parameter's bounds, up to them (μf ≥ 0, ξL > ξS)
        p = best.raw.params[name]
        values = np.unique(np.clip(values, p.min, p.max))
    prof = profile(residual, best, name, values, args, stop_beyond=True, xtol=PROFILE_XTOL * step)
    res = best.with_estimate(prof.estimate(best))
    return replace(res, warnings=res.warnings + prof.warnings)


#: Finite-difference steps of :func:`systematic_shifts` (β0, c1, c2 in rad; ξL relative).
SHIFT_STEPS = {"beta0": 1e-3, "mu_f": 1e-3, "xi_L": 1e-3, "c1": 1e-4, "c2": 1e-4}


def systematic_shifts(
    residual: Residual, best: FitResult, args: tuple, sources: dict
) -> dict[str, dict[str, float]]:
    """The 1σ change of each fitted parameter that each systematic source causes.

    ``sources`` maps a label to ``("scale", k, s)`` (sphere k+1's angles scaled by
    1 + s) or ``("theta0", 0, δ)`` (θ0 moved by δ, rad).  Each is propagated to first
    order, as the covariance is: with A the Jacobian of ``residual`` (the fit's own,
    prewhitened when the errors are AR(1)) in the varied parameters by finite
    differences (:data:`SHIFT_STEPS`), and Δr the change of the residual the source
    makes, the parameters move by −(AᵀA)⁻¹AᵀΔr.  Costs one model evaluation per
    model parameter and per θ0 source.
    """
    if not sources:
        return {}
    p0 = best.raw.params
    r0 = np.asarray(residual(p0, *args), dtype=float)
    names = list(best.raw.var_names)
    cols = []
    for name in names:
        h = SHIFT_STEPS.get(name, 1e-4) * (abs(p0[name].value) if name == "xi_L" else 1.0)
        p = p0.copy()
        p[name].set(value=p0[name].value + h)
        cols.append((np.asarray(residual(p, *args), dtype=float) - r0) / h)
    jac = np.column_stack(cols)
    theta, phi1, phi2, sigma = args
    out = {}
    for label, (kind, k, size) in sources.items():
        if kind == "scale":
            data = (theta, phi1 * (1 + size), phi2) if k == 0 else (theta, phi1, phi2 * (1 + size))
            dr = np.asarray(residual(p0, *data, sigma), dtype=float) - r0
        else:
            p = p0.copy()
            p["theta0"].set(value=p0["theta0"].value + size)
            dr = np.asarray(residual(p, *args), dtype=float) - r0
        dp = -np.linalg.lstsq(jac, dr, rcond=None)[0]
        out[label] = {n: abs(float(v)) for n, v in zip(names, dp, strict=True)}
    return out


def _systematics_notes(shifts: dict[str, dict[str, float]]) -> list[str]:
    """One line per systematic source: its 1σ effect on β0 (deg), μf and ξL."""
    return [
        f"systematic, {label}: β0 {math.degrees(d.get('beta0', 0.0)):.2g}°, "
        f"μf {d.get('mu_f', 0.0):.2g}, ξL {d.get('xi_L', 0.0):.2g}"
        for label, d in shifts.items()
    ]


#: The error models of :func:`fit_rotations`.


def ar1_rotations(
    residual: RotationResidual, white: FitResult, args: tuple
) -> tuple[FitResult, Prewhitened]:
    """The independent-error fit ``white`` refitted with AR(1) errors along each sphere's
    angles (:func:`sedtrack.fits.engine.ar1_refit`, segments "phi1", "phi2" of the residual
    :class:`RotationResidual`); the result and its prewhitened residual (for
    :func:`profile_interval`).  One local fit from ``white``'s values, β0 wrapped into
    (−ΦL, 0] as :func:`fit_rotations` reports it; ``white``'s start table is kept.
    """
    n = args[0].size
    phi_L = residual.fixed.phi_L

    def refit(whitened, params):
        return multistart(
            whitened,
            params,
            "beta0",
            [params["beta0"].value],
            args,
            white.settings,
            period=phi_L,
            origin=-phi_L,
            closed="right",
        )

    res, whitened = ar1_refit(residual, white, {"phi1": n, "phi2": n}, args, refit)
    return replace(res, starts=white.starts), whitened


def fit_rotations(
    theta: Sequence[float],
    phi1: Sequence[float],
    phi2: Sequence[float],
    sigma: float,
    fixed: FixedContact,
    theta0: float | None = None,
    mu_f: float = 0.1,
    xi_L: float | None = None,
    beta0_starts: int = 4,
    settings: FitSettings | None = None,
    profiled: Sequence[str] = ("beta0",),
    errors: str = "ar1",
    angle_scale_sigma: float | tuple[float, float] = 0.0,
    theta0_sigma: float = 0.0,
) -> FitResult:
    """Fit β0, μf, ξL (and θ0, c1, c2) to measured rotations against θ (radians).

    Parameters
    ----------
    theta, phi1, phi2 : arrays
        The contact part of a pair table (θ increasing, below π/2), radians.
    sigma : float
        The angles' noise (rad), for χ²; intervals use it when ``settings.scale_covar``
        is False, and are rescaled by the fit's reduced χ² otherwise.
    fixed : FixedContact
        ξS, ΦL, γ, λ and the closure.
    theta0 : float, optional
        The angle at first contact, when known (then fixed); free otherwise, where it
        trades off against β0 and the offsets (see the module docstring).
    mu_f, xi_L : float
        Starting values (ξL default: 3 ξS).
    beta0_starts : int
        Local fits, started from the best distinct points of a coarse (β0, ξL) scan
        over one period of β0 (:func:`scan_starts`, its β0 grid grown to give this
        many); the notes state how many starts were used (fewer where the contact model
        failed on the scan).  Failures of the contact model are warnings when the local
        fits met them, notes when only the scan (its points dropped) or the profile
        refits did.
    profiled : sequence of str
        Parameters whose interval is their profile likelihood's (:func:`profile_interval`,
        method "profile") instead of the covariance's; default β0, whose χ² is kinked
        where the stage sequence changes (module docstring).  ``()``: covariance only.
    errors : {"ar1", "white"}
        The angles' error model: "ar1" (default) refits with errors correlated from row
        to row along each sphere's angles (:func:`ar1_rotations`) and reports ρ and
        τ_int in ``serial``; "white" treats them as independent.
    angle_scale_sigma : float or (float, float)
        1σ relative error of the tracked angles' scale, for φ1 and φ2 (one value: both),
        the tracking bias measured on rendered scenes of the experiment; a systematic
        part of every interval (:func:`systematic_shifts`).
    theta0_sigma : float
        1σ error of the given θ0 (rad), another systematic part.
    """
    theta, phi1, phi2 = (np.asarray(v, dtype=float) for v in (theta, phi1, phi2))
    if not (theta.shape == phi1.shape == phi2.shape) or theta.size < 8:
        raise ValueError("theta, phi1, phi2: need equal lengths, at least 8 points")
    if np.any(np.diff(theta) <= 0) or theta[-1] >= math.pi / 2:
        raise ValueError("theta: must increase and stay below pi/2 (90 degrees)")
    if not sigma > 0:
        raise ValueError(f"sigma = {sigma!r}: must be > 0 (radians)")
    if unknown := set(profiled) - {"beta0", "mu_f", "xi_L"}:
        raise ValueError(
            f"profiled = {tuple(profiled)!r}: {sorted(unknown)} not among beta0, mu_f, xi_L"
        )
    if beta0_starts < 1:
        raise ValueError(f"beta0_starts = {beta0_starts!r}: must be at least 1")
    if errors not in ROTATION_ERRORS:
        raise ValueError(f"errors = {errors!r}: must be one of {', '.join(ROTATION_ERRORS)}")
    settings = settings or FitSettings(tolerance=TOLERANCE)
    p = lmfit.Parameters()
    p.add("beta0", -fixed.phi_L / 2)
    p.add("mu_f", mu_f, min=MU_F_RANGE[0], max=MU_F_RANGE[1])
    p.add("xi_L", xi_L if xi_L is not None else 3 * fixed.xi_S, min=fixed.xi_S * 1.05, max=0.5)
    if theta0 is None:  # contact began before the first point, within THETA0_WINDOW of it
        low = max(theta[0] - THETA0_WINDOW, 0.01)
        p.add("theta0", max(theta[0] - 0.02, low), min=low, max=float(theta[0]))
    elif not 0 < theta0 <= theta[0]:
        raise ValueError(f"theta0 = {theta0!r}: must be in (0, theta[0]] (radians)")
    else:
        p.add("theta0", theta0, vary=False)
    p.add("c1", float(phi1[0]))
    p.add("c2", float(phi2[0]))
    residual = RotationResidual(fixed)
    starts = scan_starts(residual, p, theta, phi1, phi2, beta0_starts)
    scanned, residual.failures = residual.failures, []  # the scan's failures were dropped
    args = (theta, phi1, phi2, sigma)
    res = multistart(
        residual,
        p,
        "beta0",
        starts["beta0"].tolist(),
        args,
        settings,
        period=fixed.phi_L,
        origin=-fixed.phi_L,
        others=[{"xi_L": x} for x in starts["xi_L"]],
        closed="right",
    )
    fitted: Residual = residual
    if errors == "ar1":
        res, fitted = ar1_rotations(residual, res, args)
    local, residual.failures = residual.failures, []
    for name in profiled:
        res = profile_interval(fitted, res, name, args, fixed.phi_L)
    scales = np.broadcast_to(np.asarray(angle_scale_sigma, dtype=float), (2,))
    sources = {
        f"angle scale of phi{k + 1} (±{100 * v:.3g} %)": ("scale", k, float(v))
        for k, v in enumerate(scales)
        if v > 0
    }
    if theta0_sigma > 0 and theta0 is not None:
        sources[f"theta0 (±{math.degrees(theta0_sigma):.3g}°)"] = ("theta0", 0, theta0_sigma)
    shifts = systematic_shifts(fitted, res, args, sources)
    res = with_systematics(res, shifts)
    notes = [
        f"fixed: xi_S = {fixed.xi_S:g}, phi_L = {math.degrees(fixed.phi_L):g}°, "
        f"gamma = {fixed.gamma:g}, lam = {fixed.lam:g}, closure {fixed.closure!r}",
        f"local fits from {len(starts)} scan starts ({beta0_starts} asked for; "
        f"{scan_grid(fixed.phi_L, beta0_starts).size} β0 values scanned)",
    ]
    if res.serial is not None:
        notes.append(res.serial.describe())
    notes += _systematics_notes(shifts)
    b = res["beta0"]
    if b.lower <= -fixed.phi_L or b.upper > 0:
        notes.append(
            f"β0's interval [{math.degrees(b.lower):.4g}°, {math.degrees(b.upper):.4g}°] "
            f"crosses an end of the range {BETA0_RANGE} its value is reported in: it is "
            f"an arc of the circle of period ΦL = {math.degrees(fixed.phi_L):g}° "
            "(the large bumps repeat every ΦL)"
        )
    for count, where in (
        (len(scanned), "start-scan points (dropped from the scan)"),
        (len(residual.failures), "profile refit points (penalised)"),
    ):
        if count:
            notes.append(f"the contact model failed at {count} {where}")
    failed = (
        ()
        if not local
        else (
            f"the contact model failed at {len(local)} trial points of the local fits "
            f"(penalised), first: {local[0]}",
        )
    )
    return replace(res, warnings=res.warnings + failed, notes=tuple(notes))
