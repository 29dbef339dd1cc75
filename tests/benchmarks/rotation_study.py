"""Seeded repeats of figure 14's fit on a named scene, and their tables (for the studies).

Shared by tests/benchmarks/test_rotation_fit_study.py and test_rotation_profile_study.py:
each repeat fits with the covariance intervals (``profiled=()``) and then profiles the
parameters asked for with :func:`sedtrack.fits.rotations.profile_interval` (what
``fit_rotations`` does for β0 by default), so both intervals of one repeat come from
the same fit.  The fits assume independent errors (``errors="white"``, as the scenes'
noise is); the AR(1) error model is studied in test_rotation_ar1_study.py.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from sedtrack.fits.engine import ONE_SIGMA
from sedtrack.fits.rotations import RotationResidual, fit_rotations, profile_interval
from sedtrack.model.contact.simulate import simulate
from tests.benchmarks import coverage_table

REPEATS = 40
#: Local fits per repeat (from the best distinct points of the coarse scan).
STARTS = 2
#: Parameter: the factor it is shown with, its unit, issue 8's acceptance and its limit.
SHOWN = {
    "beta0": (math.degrees(1), "deg", "within 1°", 1.0),
    "mu_f": (1.0, "-", "within 0.02", 0.02),
    "xi_L": (None, "% of ξL", "within 5%", 5.0),
}


#: How the study names the profiled parameters in its text.
SYMBOL = {"beta0": "β0", "mu_f": "μf", "xi_L": "ξL"}


def repeats(
    scene, closure: str | None = None, profiled: tuple[str, ...] = ("beta0",), n: int = REPEATS
) -> list[dict]:
    """One row per seed 0 … n−1: (value, lower, upper) per parameter (and per profiled
    parameter under ``profiles``), times, warnings."""
    rows = []
    for seed in range(n):
        theta, phi1, phi2 = scene.data(seed, closure)
        t0 = time.perf_counter()
        res = fit_rotations(
            theta,
            phi1,
            phi2,
            scene.noise,
            scene.fixed,
            theta0=scene.theta0,
            beta0_starts=STARTS,
            profiled=(),
            errors="white",
        )
        row = {k: (res[k].value, res[k].lower, res[k].upper) for k in SHOWN}
        row.update(
            seconds=time.perf_counter() - t0,
            converged=res.converged,
            warnings=res.warnings,
            profiles={},
        )
        t0 = time.perf_counter()
        for name in profiled:
            prof = profile_interval(
                RotationResidual(scene.fixed),
                res,
                name,
                (theta, phi1, phi2, scene.noise),
                scene.fixed.phi_L,
            )
            e = prof[name]
            row["profiles"][name] = (e.value, e.lower, e.upper)
            row["warnings"] += prof.warnings[len(res.warnings) :]
        row["profile_seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def section(title: str, scene, rows: list[dict]) -> list[str]:
    """A recovery table: errors, acceptance, and each interval's coverage of the truth."""
    failed = sum(not r["converged"] for r in rows)
    fit_s = float(np.median([r["seconds"] for r in rows]))
    out = [
        f"## {title}",
        "",
        f"{len(rows)} repeats, {failed} did not converge; median time "
        f"per fit {fit_s:.1f} s ({STARTS} local fits from the coarse scan).",
    ]
    if profiled := list(rows[0]["profiles"]):
        prof_s = float(np.median([r["profile_seconds"] for r in rows]))
        names = " and ".join(SYMBOL[k] for k in profiled)
        out[-1] += (
            f"  The profile of {names} took {prof_s:.1f} s more (median), "
            f"{prof_s / fit_s:.1f}× the fit."
        )
        nwarn = sum(bool(r["warnings"]) for r in rows)
        out[-1] += f"  Repeats with warnings: {nwarn}."
    out += ["", *coverage_table.HEADER]
    for name, (factor, unit, accept, limit) in SHOWN.items():
        truth = getattr(scene, name)
        f = factor if factor is not None else 100 / truth
        err = [(r[name][0] - truth) * f for r in rows]
        intervals = [("covariance", [r[name] for r in rows])]
        if name in profiled:
            intervals.append(("profile", [r["profiles"][name] for r in rows]))
        for kind, got in intervals:
            held = sum(lo <= truth <= hi for _, lo, hi in got)
            out.append(coverage_table.row(f"{name} ({unit}), {kind}", accept, err, held, limit))
    return out + [""]


def describe(scene) -> str:
    """The scene's parameters in one sentence."""
    deg = math.degrees
    return (
        f"Scene `{scene.name}` (tests/fitting/rotation_scenes.py): ξL = {scene.xi_L}, "
        f"ξS = {scene.fixed.xi_S}, ΦL = {deg(scene.fixed.phi_L):g}°, γ = "
        f"{scene.fixed.gamma}, λ = {scene.fixed.lam}, μf = {scene.mu_f}, β0 = "
        f"{deg(scene.beta0):g}°, contact at θ0 = {deg(scene.theta0):g}° (given to the "
        f"fit), {scene.theta.size} angles {deg(scene.theta[0]):g}°–"
        f"{deg(scene.theta[-1]):g}°, Gaussian noise {deg(scene.noise):g}° on each "
        f"angle, offsets {scene.offsets} rad; seeds 0–{REPEATS - 1}.  Fixed in the fit: "
        f'ξS, ΦL, γ, λ, closure "{scene.fixed.closure}", θ0.  Nominal level of every '
        f"interval: {ONE_SIGMA:.4f}; coverage with its Clopper–Pearson 95% interval."
    )


def sequence(scene, closure: str | None = None, beta0: float | None = None) -> str:
    """The scene's event sequence (mode changes S, R included) with a closure and β0."""
    fixed = scene.fixed if closure is None else replace(scene.fixed, closure=closure)
    b = scene.beta0 if beta0 is None else beta0
    events = simulate(fixed.params(scene.mu_f, scene.xi_L), scene.theta0, b).events
    return " → ".join(events["label"])
