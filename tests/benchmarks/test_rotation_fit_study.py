"""Recovery and interval coverage of figure 14's fit -> reports/fitting/rotations.md.

Run by ``make bench``.  The named scene FIGURE4 (tests/fitting/rotation_scenes.py) is
generated 40 times with seeds 0–39 by the fit's own closure ("paper"), and 40 times by
the other ("consistent"), and fitted with θ0 known; the table gives each parameter's
error against the truth and how often its covariance interval (one sigma) holds the
truth, with the Clopper–Pearson 95% interval of that fraction.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sedtrack.fitting import ONE_SIGMA
from sedtrack.io import write_text
from sedtrack.rotation_fit import fit_rotations
from tests.benchmarks import coverage_table
from tests.fitting.rotation_scenes import FIGURE4

OUT = Path(__file__).resolve().parents[2] / "reports" / "fitting" / "rotations.md"
REPEATS = 40
#: Parameter, its truth, the factor it is shown with, the unit, the acceptance of issue 8.
SHOWN = (("beta0", FIGURE4.beta0, math.degrees(1), "deg", "within 1°"),
         ("mu_f", FIGURE4.mu_f, 1.0, "", "within 0.02"),
         ("xi_L", FIGURE4.xi_L, 100 / FIGURE4.xi_L, "% of ξL", "within 5%"))


def study(closure: str | None):
    sc, rows, seconds, failed = FIGURE4, [], [], 0
    for seed in range(REPEATS):
        theta, phi1, phi2 = sc.data(seed, closure)
        t0 = time.perf_counter()
        res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0,
                            beta0_starts=2)
        seconds.append(time.perf_counter() - t0)
        failed += not res.converged
        rows.append({k: (res[k].value, res[k].lower, res[k].upper) for k, *_ in SHOWN})
    return rows, float(np.median(seconds)), failed


def section(title: str, rows, seconds: float, failed: int) -> list[str]:
    out = [f"## {title}", "",
           f"{REPEATS} repeats, {failed} did not converge; median time per fit {seconds:.1f} s "
           "(two β0 starts).", "", *coverage_table.HEADER]
    limits = {"beta0": 1.0, "mu_f": 0.02, "xi_L": 5.0}
    for name, truth, factor, unit, accept in SHOWN:
        err = [(r[name][0] - truth) * factor for r in rows]
        held = sum(r[name][1] <= truth <= r[name][2] for r in rows)
        out.append(coverage_table.row(f"{name} ({unit or '-'})", accept, err, held,
                                      limits[name]))
    return out + [""]


def test_rotation_fit_study(benchmark):
    own = benchmark.pedantic(study, args=(None,), rounds=1, iterations=1)
    other = study("consistent")
    sc = FIGURE4
    lines = coverage_table.preamble(
        "Figure 14's fit: recovery of β0, μf, ξL and coverage of its intervals",
        "tests/benchmarks/test_rotation_fit_study.py") + [
        f"Scene `{sc.name}`: ξL = {sc.xi_L}, ξS = {sc.fixed.xi_S}, ΦL = "
        f"{math.degrees(sc.fixed.phi_L):g}°, γ = {sc.fixed.gamma}, λ = {sc.fixed.lam}, μf = "
        f"{sc.mu_f}, β0 = {math.degrees(sc.beta0):g}°, contact at θ0 = "
        f"{math.degrees(sc.theta0):g}° (given to the fit), {sc.theta.size} angles "
        f"{math.degrees(sc.theta[0]):g}°–{math.degrees(sc.theta[-1]):g}°, noise "
        f"{math.degrees(sc.noise):g}° on each angle, offsets {sc.offsets} rad.  Fixed in "
        "the fit: ξS, ΦL, γ, λ, closure \"paper\", θ0.  Nominal level of the intervals: "
        f"{ONE_SIGMA:.4f}.", "",
    ]
    lines += section("Generated with the fit's closure (paper)", *own)
    lines += section("Generated with the other closure (consistent): the closure's bias", *other)
    lines += [
        "Reading: the errors in the second table are the bias of fitting a `consistent` "
        "world with the `paper` closure.  Noise-free data are recovered exactly "
        "(tests/fitting/test_rotation_fit.py), so the spread of β0 in the first table is "
        "what 0.5° of angle noise leaves, not an optimiser failure.  Coverage below the "
        "nominal level means the covariance interval is too narrow; a likely cause is "
        "that χ² is not quadratic in β0 (stage and mode changes move with it), so its "
        "curvature at the minimum understates the spread.  Profile intervals: "
        "reports/fitting/rotations_profile.md.", ""]
    write_text(OUT, "\n".join(lines))
