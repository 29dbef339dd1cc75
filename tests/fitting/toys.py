"""Toy models with known truth for the fit machinery (independent of the contact model).

- ``line``: y = a + b·t, linear in its parameters, where the covariance and the profile
  intervals are exact and have closed forms.
- ``wave``: y = A·exp(−t/τ)·[sin(x) + 0.8·sin(3x)], x = ωt + φ with ω known.  The phase φ
  is periodic (2π), like β0 in ΦL, and the third harmonic gives χ²(φ) a second, worse
  local minimum half a period away, where a local fit started nearby stays.
"""

from __future__ import annotations

import lmfit
import numpy as np

OMEGA = 1.3
TRUTH = {"a": 2.0, "tau": 4.0, "phi": 1.0}


def wave(p, t, harmonic=0.8, multiple=1):
    x = multiple * (OMEGA * t + p["phi"])
    return p["a"] * np.exp(-t / p["tau"]) * (np.sin(x) + harmonic * np.sin(3 * x))


def wave_residual(p, t, y, harmonic=0.8, multiple=1):
    return wave(p, t, harmonic, multiple) - y


def wave_params(a=1.0, tau=2.0, phi=0.0) -> lmfit.Parameters:
    p = lmfit.Parameters()
    p.add("a", a, min=0)
    p.add("tau", tau, min=0.01)
    p.add("phi", phi)
    return p


def wave_data(seed: int, sigma=0.1, n=200, duration=10.0, truth=TRUTH, **kw):
    t = np.linspace(0, duration, n)
    p = wave_params(**truth)
    return t, wave(p, t, **kw) + np.random.default_rng(seed).normal(0, sigma, n)


def line_residual(p, t, y):
    return p["a"] + p["b"] * t - y


def line_params() -> lmfit.Parameters:
    """a = b = 0, both free: the start of a ``line`` fit."""
    p = lmfit.Parameters()
    p.add("a", 0.0)
    p.add("b", 0.0)
    return p


#: The weak-τ regime: τ = 10 seen over 5 time units, its profile lopsided.
WEAK = {"truth": {"a": 2.0, "tau": 10.0, "phi": 1.0}, "sigma": 0.2, "n": 60, "duration": 5.0}


def covariance_coverage(repeats: int, level=None) -> dict[str, int]:
    """How many of ``repeats`` seeded covariance intervals hold the truth, per parameter."""
    from sedtrack.fits.engine import FitSettings, fit

    settings = FitSettings() if level is None else FitSettings(level=level)
    hits = dict.fromkeys(TRUTH, 0)
    for seed in range(repeats):
        t, y = wave_data(seed=seed)
        res = fit(wave_residual, wave_params(**TRUTH), (t, y), settings)
        if not res.converged:
            raise AssertionError(f"seed {seed}: {res.warnings}")
        for k in hits:
            hits[k] += res[k].lower <= TRUTH[k] <= res[k].upper
    return hits


def profile_coverage(repeats: int) -> dict[str, int]:
    """Seeded profile (and covariance) intervals of the weak τ: how many hold the truth.

    Also counts the lopsided profiles (upper half-width > 1.1 × lower half-width).
    """
    from sedtrack.fits.engine import fit, profile

    truth = WEAK["truth"]
    out = {"profile": 0, "covariance": 0, "lopsided": 0}
    for seed in range(repeats):
        t, y = wave_data(
            seed=seed, sigma=WEAK["sigma"], n=WEAK["n"], duration=WEAK["duration"], truth=truth
        )
        best = fit(wave_residual, wave_params(**truth), (t, y))
        tau, se = best["tau"].value, best["tau"].stderr
        prof = profile(
            wave_residual,
            best,
            "tau",
            np.linspace(max(tau - 3 * se, 0.5), tau + 6 * se, 10),
            (t, y),
        )
        if not (np.isfinite(prof.lower) and np.isfinite(prof.upper)):
            raise AssertionError(f"seed {seed}: {prof.warnings}")
        out["profile"] += prof.lower <= truth["tau"] <= prof.upper
        out["covariance"] += best["tau"].lower <= truth["tau"] <= best["tau"].upper
        out["lopsided"] += (prof.upper - tau) > 1.1 * (tau - prof.lower)
    return out
