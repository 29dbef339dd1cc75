"""Whole-track estimators: fit the entire fall with a fall law (lmfit), t0 given.

The track after the inversion instant t0 is fitted by least squares (lmfit,
``least_squares``) with a :class:`~sedtrack.estimators.falls.FallLaw` — the paper's
leading-order law or the exact mobility — instead of reading two crossing times:

* plane (eq. 3.1's experiment): z1(t) = z_rest − a[x(t) − x0], x(t) = G⁻¹(G(x0) + k(t − t0)),
  x0 = δ0/a.  Parameters ln x0, k = U0/a (a nuisance, or fixed when U0 was measured from
  the isolated settling), z_rest.
* inverted pair (eq. 3.2's experiment): ξ(t) = G⁻¹(G(ξ0) + k(t − t0)); parameters ln ξ0 and
  the rate k (a nuisance, or fixed from the known u1⁰, λ, γ).

t0 is not a parameter: the fall is autonomous, so a shift of t0 trades against x0 with no
trace in the track's shape (docs/model.md).  Its uncertainty is propagated by refitting at
t0 ± σ_t0; the noise part is lmfit's standard error (covariance scaled by the reduced χ²,
so it holds when σ is unknown), widened for residuals correlated from frame to frame
(:func:`serial_inflation`).  Intervals are reported as value·exp(±1.96σ_ln).
Samples are used up to a fall of ``max_fall`` (2.5 radii for the plane; ξ ≤ 0.5 for the
pair), inside the laws' tabulated range.
"""

from __future__ import annotations

import math

import lmfit
import numpy as np

from sedtrack.estimators.falls import FallLaw
from sedtrack.estimators.formulas import Estimate
from sedtrack.estimators.tracks import check_radius, crossing, prepare, rest_height

Z95 = 1.959963984540054


def _initial_rate(
    law: FallLaw,
    x0: float,
    t: np.ndarray,
    x: np.ndarray,
    sigma: float,
    levels: tuple[float, float],
    log: bool = False,
) -> float:
    """k from two crossing times of the (estimated) track, for a starting value."""
    c1 = crossing(t, x, levels[0], sigma, log)
    c2 = crossing(t, x, levels[1], sigma, log)
    dg = float(law.elapsed(levels[0], levels[1]))
    return dg / max(c2.time - c1.time, 1e-12)


def _fit(t, y, t0, model, params, sigma):
    def residual(p, tt, yy):
        return (model(p, tt) - yy) / sigma

    out = lmfit.minimize(residual, params, args=(t, y), method="least_squares")
    if not out.success:
        raise ValueError(f"the fit did not converge: {out.message}")
    return out


#: |ρ| of the AR(1) reading is held below this (τ_int ≤ 39).
RHO_MAX = 0.95
#: Sokal's window: the autocorrelations are summed up to the first lag M with
#: M ≥ SOKAL_C · τ̂(M) (:func:`serial_inflation`).
SOKAL_C = 5.0


def serial_inflation(residual: np.ndarray) -> tuple[float, float]:
    """(τ_int, factor): the residuals' integrated autocorrelation time and the factor
    √τ_int by which errors so correlated widen a fitted parameter's standard error (the
    effective sample size is n/τ_int).

    τ_int = 1 + 2 Σ_{k=1}^{M} ρ̂_k, with Sokal's (1989) automatic window: M the first lag
    with M ≥ :data:`SOKAL_C` · τ̂(M), where the sum has settled (its standard error is
    about √(2(2M + 1)/n)·τ, Madras & Sokal 1988), or when larger (the window cuts a
    slow error's tail, the residuals are short) the τ_int of an AR(1) reading of lag 1
    or of a white-plus-AR(1) reading of the first lags; at least 1.  A tracked position
    errs by a white part and a slowly wandering part at once, whose sum an AR(1) model
    reads with its lag-1 correlation alone and so underestimates τ_int; the
    white-plus-AR(1) reading separates the two."""
    d = np.asarray(residual, dtype=float)
    n = d.size
    d = d - d.mean()
    var = float(d @ d)
    if n < 8 or not var > 0:
        return 1.0, 1.0
    f = np.fft.rfft(d, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / var  # ρ̂_0 = 1
    tau = 1.0
    for m in range(1, n // 2):
        tau += 2 * acf[m]
        if m >= SOKAL_C * tau:
            break
    # an AR(1) reading of lag 1 (bias-corrected, Marriott & Pope 1954) sees a single
    # slow error fully where the finite window cuts its tail; a white part plus one AR(1)
    # part reads ρ_k = A φ^k (fitted to lags 1 … K in log): the largest of the three
    rho = min(max((n * acf[1] * var / float(d[:-1] @ d[:-1]) + 1) / (n - 3), 0.0), RHO_MAX)
    tau = max(tau, (1 + rho) / (1 - rho), 1.0)
    k = np.arange(1, max(min(20, n // 10), 3) + 1)
    if np.all(acf[k] > 0.05):
        slope, intercept = np.polyfit(k, np.log(acf[k]), 1)
        phi, a = min(math.exp(slope), RHO_MAX), min(math.exp(intercept), 1.0)
        tau = max(tau, 1 + 2 * a * phi / (1 - phi))
    return tau, math.sqrt(tau)


def inversion_sensitivity(law: FallLaw, rate_per_s: float) -> float:
    """d ln x0/dτ: how much lower (relatively) the estimate reads per second that the
    inversion takes.  A vessel turning at a steady rate for τ s pulls the sphere off
    only in its second half (the ramp of :mod:`sedtrack.scenes.motion`), and the fall
    then runs as if inverted at t0 + τ(1 − 1/π); with the law autonomous that delay
    cannot be told from a smaller x0 (near contact m ≈ m1 x, so ln x0 moves by
    −k m1 τ(1 − 1/π)), by any estimator: the track does not show it, experiment.toml
    must record the inversion's duration."""
    return -rate_per_s * law.slope0 * (1.0 - 1.0 / math.pi)


def _estimate(
    quantity: str, method: str, results: list, key: str, sigma_t0: float, extra: tuple
) -> Estimate:
    best = results[0]
    ln_x0 = best.params[key].value
    stderr = best.params[key].stderr
    if stderr is None or not math.isfinite(stderr):
        raise ValueError(f"{method}: the fit cannot resolve {quantity} (singular covariance)")
    tau_int, factor = serial_inflation(best.residual)
    stderr *= factor
    s_t0 = (
        abs(results[1].params[key].value - results[2].params[key].value) / 2.0
        if sigma_t0 > 0
        else 0.0
    )
    value = math.exp(ln_x0)
    total = math.hypot(stderr, s_t0)
    return Estimate(
        quantity,
        value,
        value * stderr,
        value * s_t0,
        method,
        extra
        + (
            ("ci95_low", value * math.exp(-Z95 * total)),
            ("ci95_high", value * math.exp(Z95 * total)),
            ("redchi", float(best.redchi)),
            ("n_points", float(best.ndata)),
            ("residual_tau_int", tau_int),
        ),
    )


def _fit_with_t0(t, y, t0, sigma_t0, model, params, sigma):
    """Best fit at t0 and, when σ_t0 > 0, the refits at t0 ± σ_t0."""
    best = _fit(t, y, t0, model(t0), params, sigma)
    if sigma_t0 <= 0:
        return [best, best, best]
    return [best] + [
        _fit(t, y, t0 + d, model(t0 + d), best.params, sigma) for d in (sigma_t0, -sigma_t0)
    ]


def fit_plane_fall(
    t,
    z1,
    radius_m: float,
    t0: float,
    sigma_t0: float,
    law: FallLaw,
    noise_m: float | None = None,
    u0_m_s: float | None = None,
    max_fall: float = 2.5,
) -> Estimate:
    """δ0/a from the whole plane fall z1(t) (m) with ``law`` (whole-track estimator).

    Parameters as :func:`sedtrack.estimators.tracks.roughness_from_track`, plus the
    fall law, a measured Stokes velocity ``u0_m_s`` (fixes k = U0/a; free otherwise)
    and ``max_fall`` (radii of fall used).
    """
    radius_m = check_radius(radius_m)
    p = prepare(t, z1, "z1", t0, sigma_t0, noise_m, rising=False)
    t, z, after, sigma = p.t, p.y, p.after, p.sigma
    z_rest = rest_height(t, z, t0)
    d = (z_rest - z) / radius_m
    if d[after].max() < 2.0:
        raise ValueError(
            f"the track falls only {d[after].max():.3g} radii; a whole-track fit needs at least 2"
        )
    stop = (
        int(np.flatnonzero(after & (d > max_fall))[0]) if np.any(after & (d > max_fall)) else t.size
    )
    tt, zz = t[:stop], z[:stop]
    sig = max(sigma, 1e-9 * radius_m)
    # Starting values: x0 = 1e-3 (the fit is insensitive to it), k from two crossings.
    x0_guess = 1e-3
    rate0 = _initial_rate(law, x0_guess, t[after] - t0, d[after], sig / radius_m, (1.0, 2.0))
    params = lmfit.Parameters()
    params.add("ln_x0", value=math.log(x0_guess), min=math.log(1e-8), max=math.log(0.5))
    params.add("rate", value=rate0, min=rate0 * 1e-3, vary=u0_m_s is None)
    if u0_m_s is not None:
        params["rate"].set(value=u0_m_s / radius_m, min=-np.inf)
    params.add("z_rest", value=z_rest)

    def model(t0_):
        def f(p, times):
            x0 = math.exp(p["ln_x0"].value)
            x = law.position(x0, p["rate"].value * (times - t0_), clip=True)
            return p["z_rest"].value - radius_m * (x - x0)

        return f

    results = _fit_with_t0(tt, zz, t0, sigma_t0, model, params, sig)
    best = results[0]
    rate = float(best.params["rate"].value)
    return _estimate(
        "delta0_over_a",
        f"whole-track fit, {law.name}",
        results,
        "ln_x0",
        sigma_t0,
        (
            ("rate_per_s", rate),
            ("z_rest_m", float(best.params["z_rest"].value)),
            ("noise_m", sigma),
            ("rel_bias_per_s_of_inversion", inversion_sensitivity(law, rate)),
        ),
    )


def fit_pair_fall(
    t,
    xi,
    t0: float,
    sigma_t0: float,
    law: FallLaw,
    noise: float | None = None,
    rate_per_s: float | None = None,
    xi_max: float = 0.5,
) -> Estimate:
    """ξ0 from the whole inverted-pair track ξ(t) with ``law`` (whole-track estimator).

    ``rate_per_s`` fixes k (known u1⁰, λ, γ; see :func:`falls.pair_rate`); free otherwise.
    """
    p = prepare(t, xi, "xi", t0, sigma_t0, noise)
    t, x, after, sigma = p.t, p.y, p.after, p.sigma
    top = float(x[after].max())
    if top < 0.05:
        raise ValueError(f"the track reaches only xi = {top:.3g}; a whole-track fit needs 0.05")
    over = after & (x > xi_max)
    stop = int(np.flatnonzero(over)[0]) if np.any(over) else t.size
    tt, xx = t[:stop], x[:stop]
    sig = max(sigma, 1e-12)
    x0_guess = float(np.median(x[~after])) if np.any(~after) else float(x[0])
    hi = min(top, xi_max) * 0.9
    lo = max(x0_guess, 0.0) + 0.3 * (hi - max(x0_guess, 0.0))
    rate0 = _initial_rate(law, 1e-3, t[after] - t0, x[after], sig, (lo, hi), log=True)
    params = lmfit.Parameters()
    params.add("ln_x0", value=math.log(max(x0_guess, 1e-7)), min=math.log(1e-8), max=math.log(0.5))
    params.add("rate", value=rate0, min=rate0 * 1e-3, vary=rate_per_s is None)
    if rate_per_s is not None:
        params["rate"].set(value=rate_per_s, min=-np.inf)

    def model(t0_):
        def f(p, times):
            return law.position(
                math.exp(p["ln_x0"].value), p["rate"].value * (times - t0_), clip=True
            )

        return f

    results = _fit_with_t0(tt, xx, t0, sigma_t0, model, params, sig)
    rate = float(results[0].params["rate"].value)
    return _estimate(
        "xi0",
        f"whole-track fit, {law.name}",
        results,
        "ln_x0",
        sigma_t0,
        (
            ("rate_per_s", rate),
            ("noise", sigma),
            ("rel_bias_per_s_of_inversion", inversion_sensitivity(law, rate)),
        ),
    )
