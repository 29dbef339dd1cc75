"""Profile-likelihood intervals of β0 in figure 14's fit -> reports/fitting/rotations_profile.md.

Run by ``make bench``.  The covariance interval of β0 holds the truth far less often
than its nominal level (reports/fitting/rotations.md); this study profiles β0 (the
other parameters refitted at each fixed β0) on seeded repeats of the same scene and
counts how often the profile interval holds the truth.  A profile costs tens of fits,
so the repeats are fewer.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sedtrack.fitting import ONE_SIGMA, profile
from sedtrack.io import write_text
from sedtrack.rotation_fit import RotationResidual, fit_rotations
from tests.benchmarks import coverage_table
from tests.benchmarks.coverage_table import clopper_pearson
from tests.fitting.rotation_scenes import FIGURE4

OUT = Path(__file__).resolve().parents[2] / "reports" / "fitting" / "rotations_profile.md"
REPEATS = 10
HALF_WIDTH = math.radians(4.0)  # the scan: ±4° about the best fit, 9 points


def test_rotation_profile_study(benchmark):
    sc = FIGURE4

    def run():
        rows = []
        for seed in range(REPEATS):
            theta, phi1, phi2 = sc.data(seed)
            t0 = time.perf_counter()
            best = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0,
                                 beta0_starts=2)
            b = best["beta0"].value
            prof = profile(RotationResidual(sc.fixed), best, "beta0",
                           b + np.linspace(-HALF_WIDTH, HALF_WIDTH, 9),
                           (theta, phi1, phi2, sc.noise))
            rows.append((b, best["beta0"].lower, best["beta0"].upper, prof.lower, prof.upper,
                         prof.warnings, time.perf_counter() - t0))
        return rows

    rows = benchmark.pedantic(run, rounds=1, iterations=1)
    truth = sc.beta0
    held_cov = sum(lo <= truth <= hi for _, lo, hi, *_ in rows)
    held_prof = sum(lo <= truth <= hi for _, _, _, lo, hi, *_ in rows)
    open_ = sum(not (np.isfinite(lo) and np.isfinite(hi)) for _, _, _, lo, hi, *_ in rows)
    deg = math.degrees
    lines = coverage_table.preamble(
        "Figure 14's fit: profile-likelihood intervals of β0",
        "tests/benchmarks/test_rotation_profile_study.py") + [
        f"Scene `{sc.name}` as in reports/fitting/rotations.md, seeds 0–{REPEATS - 1}; the "
        f"profile of β0 on 9 points over ±{deg(HALF_WIDTH):g}° about the best fit, each "
        "crossing of the threshold located by root-finding; nominal level "
        f"{ONE_SIGMA:.4f}.", "",
        "| interval | holds the truth | Clopper–Pearson 95% | median half-width (deg) |",
        "|---|---|---|---|",
    ]
    for name, held, lo_i, hi_i in (("covariance", held_cov, 1, 2), ("profile", held_prof, 3, 4)):
        lo, hi = clopper_pearson(held, REPEATS)
        half = np.nanmedian([deg(r[hi_i] - r[lo_i]) / 2 for r in rows])
        lines.append(f"| {name} | {held}/{REPEATS} | [{lo:.2f}, {hi:.2f}] | {half:.2f} |")
    lines += ["", f"Profiles with an open end within the scan: {open_} of {REPEATS}.",
              f"Median time per repeat (fit + profile): {np.median([r[-1] for r in rows]):.0f} s.",
              "", "| seed | β0 − truth (deg) | covariance interval (deg) | "
              "profile interval (deg) |", "|---|---|---|---|"]
    for seed, (b, clo, chi, plo, phi, _, _) in enumerate(rows):
        lines.append(f"| {seed} | {deg(b - truth):+.2f} | [{deg(clo - truth):+.2f}, "
                     f"{deg(chi - truth):+.2f}] | [{deg(plo - truth):+.2f}, "
                     f"{deg(phi - truth):+.2f}] |")
    write_text(OUT, "\n".join(lines) + "\n")
