"""Recovery and coverage of figure 13's fits -> reports/fitting/trajectory.md.

Run by ``make bench``.  The named scene FIGURE13 (tests/fitting/trajectory_scenes.py)
is generated 40 times (seeds 0–39) with the fit's closure ("paper") and 40 times with
the other ("consistent"); Δŷ0 is fitted from the approach and ξ90 from the
separation, and each is compared with the truth of its own encounter.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from sedtrack.fits.engine import ONE_SIGMA
from sedtrack.fits.trajectory import fit_offset, fit_separation
from tests.benchmarks import coverage_table
from tests.fitting.trajectory_scenes import FIGURE13

OUT = Path(__file__).resolve().parents[2] / "reports" / "fitting" / "trajectory.md"
REPEATS = 40


def study(closure: str | None):
    sc = FIGURE13
    _, xi90 = sc.truth(closure)
    lam, gamma = sc.params.lam, sc.params.gamma
    rows, seconds = [], []
    for seed in range(REPEATS):
        dx, dz, xi, theta = sc.data(seed, closure)
        t0 = time.perf_counter()
        off = fit_offset(dx, dz, xi, theta, lam, gamma, sc.noise)
        sep = fit_separation(dx, dz, xi, theta, lam, gamma, sc.noise)
        seconds.append(time.perf_counter() - t0)
        e_off, e_sep = off["offset"], sep["ln_xi90"]
        rows.append(
            {
                "converged": off.converged and sep.converged,
                "offset": (e_off.value - sc.offset, e_off.lower <= sc.offset <= e_off.upper),
                "xi90": (
                    math.exp(e_sep.value) / xi90 - 1,
                    e_sep.lower <= math.log(xi90) <= e_sep.upper,
                ),
            }
        )
    return rows, xi90, float(np.median(seconds))


def section(title, rows, xi90, seconds):
    failed = sum(not r["converged"] for r in rows)
    out = [
        f"## {title}",
        "",
        f"{REPEATS} repeats, {failed} did not converge; ξ90 of the "
        f"truth {xi90:.5f}; median time for both fits {seconds:.2f} s.",
        "",
        *coverage_table.HEADER,
    ]
    for key, label, limit, accept in (
        ("offset", "Δŷ0", 0.01, "within 0.01"),
        ("xi90", "ξ90 (relative)", None, "none stated"),
    ):
        out.append(
            coverage_table.row(
                label, accept, [r[key][0] for r in rows], sum(r[key][1] for r in rows), limit
            )
        )
    return out + [""]


def test_trajectory_fit_study(benchmark):
    own = benchmark.pedantic(study, args=(None,), rounds=1, iterations=1)
    other = study("consistent")
    sc = FIGURE13
    lines = coverage_table.preamble(
        "Figure 13's fits: Δŷ0 from the approach, ξ at θ = 90° from the separation",
        "tests/benchmarks/test_trajectory_fit_study.py",
    ) + [
        f"Scene `{sc.name}`: ξL = {sc.params.xi_L}, ξS = {sc.params.xi_S}, ΦL = "
        f"{math.degrees(sc.params.phi_L):g}°, γ = {sc.params.gamma}, λ = {sc.params.lam}, "
        f"μf = {sc.params.mu_f}, β0 = {math.degrees(sc.beta0):g}°, Δŷ0 = {sc.offset}; "
        f"{sc.frames} instants evenly spaced in time over the encounter, noise {sc.noise} "
        "on Δx̂ (units (a1 + a2)/2).  Points with ξ > 0.1 only.  The fits use free motion "
        "only (no closure); the closure changes the truth's contact and so ξ90.  ξ90 of "
        "the truth: the encounter's free separation traced back to θ = π/2 (contact may "
        "last past π/2; see sedtrack.fits.trajectory).  Nominal level "
        f"{ONE_SIGMA:.4f}.",
        "",
    ]
    lines += section("Encounter made with the paper closure", *own)
    lines += section("Encounter made with the consistent closure", *other)
    write_text(OUT, "\n".join(lines))
