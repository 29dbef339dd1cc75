"""Coverage of figure 14's intervals under frame-to-frame correlated angle errors
-> reports/fitting/rotations_ar1.md.

Run by ``make bench``.  The named scene FIGURE14_AR1 (figure 14's conditions with AR(1)
angle errors, ρ = 0.7, marginal 0.12°; tests/fitting/rotation_scenes.py) is generated
40 times with seeds 0–39 and fitted with θ0 known.  Each repeat gives, from one white
fit: its independent-error covariance intervals and β0's profile interval ("before",
what ``fit_rotations(errors="white")`` reports), then the AR(1) refit
(sedtrack.fits.rotations.ar1_rotations, what ``fit_rotations`` does by default) with its
covariance intervals and β0's profile interval on the prewhitened residual ("after",
the intervals ``fit_rotations`` reports).  Then the same with independent errors
(FIGURE14, covariance intervals only, to keep ``make bench`` short) ->
reports/fitting/rotations_ar1_white.md: the AR(1) refit must leave them as they were.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from sedtrack.fits.engine import WHITE_Z
from sedtrack.fits.rotations import RotationResidual, ar1_rotations, fit_rotations, profile_interval
from tests.benchmarks import coverage_table, rotation_study
from tests.benchmarks.rotation_study import REPEATS, SHOWN, STARTS
from tests.fitting.rotation_scenes import FIGURE14, FIGURE14_AR1

REPORTS = Path(__file__).resolve().parents[2] / "reports" / "fitting"


def repeats(scene, n: int = REPEATS, profiles: bool = True) -> list[dict]:
    """One row per seed: (value, lower, upper) per parameter before and after (and β0's
    profile intervals with ``profiles``), ρ per sphere, the seconds of each stage."""
    rows = []
    for seed in range(n):
        theta, phi1, phi2 = scene.data(seed)
        args = (theta, phi1, phi2, scene.noise)
        residual = RotationResidual(scene.fixed)
        t0 = time.perf_counter()
        white = fit_rotations(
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
        t1 = time.perf_counter()
        after, whitened = ar1_rotations(residual, white, args)
        t2 = time.perf_counter()
        row = {
            "before": {k: (white[k].value, white[k].lower, white[k].upper) for k in SHOWN},
            "after": {k: (after[k].value, after[k].lower, after[k].upper) for k in SHOWN},
            "rho": after.serial.rho,
            "tau": after.serial.tau_int,
            "whitened": after.serial.whitened_rho,
            "converged": white.converged and after.converged,
            "warned": False,
            "seconds": [t1 - t0, t2 - t1],
        }
        if profiles:
            for key, res, fitted in (
                ("white profile", white, residual),
                ("profile", after, whitened),
            ):
                t0 = time.perf_counter()
                prof = profile_interval(fitted, res, "beta0", args, scene.fixed.phi_L)
                row["seconds"].append(time.perf_counter() - t0)
                e = prof["beta0"]
                row[key] = (e.value, e.lower, e.upper)
                row["warned"] |= len(prof.warnings) > len(res.warnings)
        rows.append(row)
    return rows


def table(scene, rows: list[dict]) -> list[str]:
    """Errors and coverage, before and after, one row per parameter and interval."""
    out = [*coverage_table.HEADER]
    profiles = "profile" in rows[0]
    for name, (factor, unit, accept, limit) in SHOWN.items():
        truth = getattr(scene, name)
        f = factor if factor is not None else 100 / truth
        kinds = [("white, covariance", "before")]
        kinds += [("white, profile", "white profile")] if profiles and name == "beta0" else []
        kinds += [("AR(1), covariance", "after")]
        kinds += [("AR(1), profile", "profile")] if profiles and name == "beta0" else []
        for kind, key in kinds:
            got = [r[key] if "profile" in key else r[key][name] for r in rows]
            err = [(v - truth) * f for v, _, _ in got]
            held = sum(lo <= truth <= hi for _, lo, hi in got)
            out.append(coverage_table.row(f"{name} ({unit}), {kind}", accept, err, held, limit))
    return out


def write_study(scene, rows: list[dict], title: str, path: Path) -> None:
    """The study's page: the scene, the method, times, ρ and τ_int, the coverage table."""
    sec = np.median([r["seconds"] for r in rows], axis=0)
    rho = np.array([r["rho"] for r in rows])
    tau = np.array([r["tau"] for r in rows])
    left = np.array([r["whitened"] for r in rows])
    true_tau = (1 + scene.rho) / (1 - scene.rho)
    failed = sum(not r["converged"] for r in rows)
    noise = (
        (f"AR(1) noise (ρ = {scene.rho}, τ_int = {true_tau:.2f}) of marginal standard deviation")
        if scene.rho
        else "independent Gaussian noise"
    )
    times = f"white fit {sec[0]:.1f}, AR(1) refit {sec[1]:.1f} ({sec[1] / sec[0]:.2f}×)"
    if sec.size == 4:
        times += (
            f"; β0 profiles: white {sec[2]:.1f} ({sec[2] / sec[0]:.2f}×), AR(1) "
            f"{sec[3]:.1f} ({sec[3] / sec[0]:.2f}×)"
        )
    lines = coverage_table.preamble(title, "tests/benchmarks/test_rotation_ar1_study.py") + [
        rotation_study.describe(scene).replace("Gaussian noise", noise),
        "",
        "Before: the independent-error fit (coarse scan, 2 local fits), its covariance "
        "intervals" + (" and β0's profile interval" if sec.size == 4 else "") + ".  After: "
        "the same fit refitted with AR(1) errors along each sphere's angles, prewhitened "
        "(sedtrack.fits.rotations.ar1_rotations, ρ per sphere from the first fit's "
        "residuals), its covariance intervals"
        + (" and β0's profile interval (the one `fit_rotations` reports)" if sec.size == 4 else "")
        + ".",
        "",
        f"{len(rows)} repeats, {failed} did not converge, {sum(r['warned'] for r in rows)} "
        f"with new profile warnings.  Median seconds (2 cores, shared): {times}.",
        "",
        f"Estimated ρ (truth {scene.rho}): mean {rho.mean():.3f}, sd {rho.std(ddof=1):.3f} "
        f"over both spheres (φ1 {rho[:, 0].mean():.3f}, φ2 {rho[:, 1].mean():.3f}); "
        f"τ_int (truth {true_tau:.2f}): median {np.median(tau):.2f}, 10–90% "
        f"{np.percentile(tau, 10):.2f}–{np.percentile(tau, 90):.2f}.  Lag-1 "
        f"autocorrelation left in the whitened residuals: mean {left.mean():+.3f}, sd "
        f"{left.std(ddof=1):.3f} (the fit warns beyond {WHITE_Z:g}/√n = "
        f"{WHITE_Z / math.sqrt(scene.theta.size):.3f}).",
        "",
        *table(scene, rows),
        "",
    ]
    write_text(path, "\n".join(lines))


def test_rotation_ar1_study(benchmark):
    rows = benchmark.pedantic(repeats, args=(FIGURE14_AR1,), rounds=1, iterations=1)
    write_study(
        FIGURE14_AR1,
        rows,
        "Figure 14's intervals under frame-to-frame correlated angle errors (AR(1))",
        REPORTS / "rotations_ar1.md",
    )


def test_rotation_ar1_on_independent_errors(benchmark):
    rows = benchmark.pedantic(
        repeats, args=(FIGURE14,), kwargs={"profiles": False}, rounds=1, iterations=1
    )
    write_study(
        FIGURE14,
        rows,
        "Figure 14's AR(1) refit on independent angle errors: the intervals unchanged",
        REPORTS / "rotations_ar1_white.md",
    )
