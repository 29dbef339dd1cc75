"""Recovery and interval coverage of figure 15's fit -> reports/fitting/separations.md.

Run by ``make bench``.  The named scene FIGURE15 (tests/fitting/separation_scenes.py) is
generated with seeds 0–39 by the fit's own closure ("paper") and fitted (ξL, μf free;
ξS, ΦL, γ, λ fixed; the same 8 × 8 ensemble for data and fit); then a few seeds with
the other closure ("consistent"), the closure's bias, and a few at a larger standard
error, where μf is no longer constrained.  Speed is the time of one fit over the time
of one model evaluation (⟨ξ⟩ at every bin), measured in the same run.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from sedtrack.fits.engine import ONE_SIGMA
from sedtrack.fits.separations import fit_separations
from tests.benchmarks import coverage_table
from tests.fitting.separation_scenes import FIGURE15, START

OUT = Path(__file__).resolve().parents[2] / "reports" / "fitting" / "separations.md"
REPEATS = 40
#: Fewer repeats where only the bias (other closure) or the interval width is read.
FEW = 6
#: A larger standard error of the bin means (assumed: SD ≈ 0.01 over 40 runs); the
#: paper prints the numbers of runs per θ (29, 43, 49) but not the SDs.
LARGE_SE = 1.5e-3
#: Parameter, its truth, the factor it is shown with, the unit, the acceptance, its limit.
SHOWN = (
    ("xi_L", FIGURE15.truth["xi_L"], 100 / FIGURE15.truth["xi_L"], "% of ξL", "within 5%", 5.0),
    ("mu_f", FIGURE15.truth["mu_f"], 1.0, "", "within 0.02", 0.02),
)


def study(scene, repeats: int, generator=None):
    rows, seconds, failed, stderr = [], [], 0, []
    for seed in range(repeats):
        table = scene.table(seed, generator)
        t0 = time.perf_counter()
        res = fit_separations(table, scene.model, {**scene.truth, **START})
        seconds.append(time.perf_counter() - t0)
        failed += not res.converged
        rows.append({k: (res[k].value, res[k].lower, res[k].upper) for k, *_ in SHOWN})
        stderr.append(res["mu_f"].stderr)
    return rows, float(np.median(seconds)), failed, float(np.median(stderr))


def section(title: str, rows, seconds: float, failed: int, mu_se: float) -> list[str]:
    out = [
        f"## {title}",
        "",
        f"{len(rows)} repeats, {failed} did not converge; median time per fit "
        f"{seconds:.1f} s; median standard error of μf {mu_se:.3g}.",
        "",
        *coverage_table.HEADER,
    ]
    for name, truth, factor, unit, accept, limit in SHOWN:
        err = [(r[name][0] - truth) * factor for r in rows]
        held = sum(r[name][1] <= truth <= r[name][2] for r in rows)
        out.append(coverage_table.row(f"{name} ({unit or '-'})", accept, err, held, limit))
    return out + [""]


def evaluation_seconds(scene, n: int = 3) -> float:
    theta = np.radians(scene.theta_mid)
    t0 = time.perf_counter()
    for _ in range(n):
        scene.model.means(scene.truth, theta)
    return (time.perf_counter() - t0) / n


def test_separation_fit_study(benchmark):
    sc = FIGURE15
    base = evaluation_seconds(sc)
    own = benchmark.pedantic(study, args=(sc, REPEATS), rounds=1, iterations=1)
    other = study(sc, FEW, replace(sc.model, closure="consistent"))
    large = study(replace(sc, se=LARGE_SE), FEW)
    t = sc.truth
    lines = coverage_table.preamble(
        "Figure 15's fit: recovery of ξL, μf from binned separations, and coverage",
        "tests/benchmarks/test_separation_fit_study.py",
    ) + [
        f"Scene `{sc.name}`: ξL = {t['xi_L']}, ξS = {t['xi_S']}, ΦL = 29°, γ = "
        f"{sc.model.gamma}, λ = {sc.model.lam}, μf = {t['mu_f']} (figure 15's values), "
        f'closure "{sc.model.closure}", {sc.theta_mid.size} bins of 5° '
        f"({sc.theta_mid[0]:g}°–{sc.theta_mid[-1]:g}° midpoints), {sc.runs} runs per bin, "
        f"Gaussian noise of standard error {sc.se:g} on each bin's mean.  Generator and "
        f"fit use the same {sc.model.n_theta0} × {sc.model.n_beta0} ensemble (fast path), so "
        "the quadrature error of so small an ensemble is not part of the errors below.  "
        f"Free: ξL, μf (started at {START}); fixed: ξS, ΦL, γ, λ, closure.  Nominal level "
        f"of the intervals: {ONE_SIGMA:.4f}.",
        "",
        f"Speed: one fit takes {own[1] / base:.0f} model evaluations' time (one evaluation "
        f"= ⟨ξ⟩ at all bins, {base:.2f} s here).",
        "",
    ]
    lines += section("Generated with the fit's closure (paper)", *own)
    lines += section(
        f"Generated with the other closure (consistent), {FEW} seeds: the closure's bias", *other
    )
    lines += section(
        f"Standard error {LARGE_SE:g} per bin (assumed paper-like), {FEW} seeds", *large
    )
    lines += [
        "Reading: ⟨ξ(θ)⟩ changes by only ~0.005–0.02 per unit μf at these parameters, so "
        "μf's standard error scales as the bins' standard error over ~0.04; the acceptance "
        "μf within 0.02 needs standard errors near 2e-4 (the paper prints no SDs to "
        "compare with; the third table shows the assumed 1.5e-3).  The second table is "
        "the bias of fitting "
        "a `consistent` world with the `paper` closure (⟨ξ⟩ differs by ~3e-3 between the "
        "closures at small θ, fifteen standard errors).",
        "",
    ]
    write_text(OUT, "\n".join(lines))
