"""Figure 14's fit on the figure-4 scene: a kinked χ² in β0 -> reports/fitting/rotations_profile.md.

Run by ``make bench``.  In the figure-4 scene (tests/fitting/rotation_scenes.py FIGURE4,
0.5° angle noise) the true β0 = −17° lies next to the β0 where the start changes from a
pivot on the bump to the small bumps, β0 = −√(κλ(ξL − ξS)) (the candidate bump's profile
then no longer reaches above ξS; docs/model.md, "Stages and their exits").  The study shows
what that does: the sensitivity of φ1, φ2 to β0 beyond a constant (which the offsets
c1, c2 absorb) jumps there, so χ² has a kink inside one standard error of the truth and
its curvature at the minimum (the covariance) describes one side only; then 40 seeded
repeats with both the covariance interval and the profile-likelihood interval of β0 and
of ξL (which correlates with β0 at about 0.9 here).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from sedtrack.fits.rotations import model_rotations
from tests.benchmarks import coverage_table, rotation_study
from tests.fitting.rotation_scenes import FIGURE4

OUT = Path(__file__).resolve().parents[2] / "reports" / "fitting" / "rotations_profile.md"
#: Central-difference step of the sensitivity (rad): the model's path is smooth in β0 to
#: far below it away from the kink (checked 1e-9 … 1e-3 give the same derivative to 1e-3).
H = 1e-5


def sensitivity(sc, beta0: float) -> tuple[float, float]:
    """RMS over the measured angles of dφ1/dβ0 and dφ2/dβ0, their mean removed."""
    plus = model_rotations(sc.fixed, beta0 + H, sc.mu_f, sc.xi_L, sc.theta0, sc.theta)
    minus = model_rotations(sc.fixed, beta0 - H, sc.mu_f, sc.xi_L, sc.theta0, sc.theta)
    return tuple(float(np.std((p - m) / (2 * H))) for p, m in zip(plus, minus, strict=True))


def kink_table(sc) -> list[str]:
    kink = -sc.fixed.params(sc.mu_f, sc.xi_L).beta_gap
    deg = math.degrees
    out = [
        f"The start's threshold: β0 = −√(κλ(ξL − ξS)) = {deg(kink):.2f}° (κ = 2, closure "
        f'"paper"); the truth β0 = {deg(sc.beta0):g}° is {deg(sc.beta0 - kink):.2f}° '
        "from it.  Sensitivity of the rotations to β0 beyond a constant (RMS over the 60 "
        "angles of ∂φ/∂β0 with its mean removed; μf, ξL at the truth):",
        "",
        "| β0 (deg) | events | ∂φ1/∂β0 | ∂φ2/∂β0 |",
        "|---|---|---|---|",
    ]
    for d in (-2.0, -1.0, -0.05, 0.05, 0.75, 2.0):
        b = kink + math.radians(d)
        s1, s2 = sensitivity(sc, b)
        out.append(
            f"| {deg(b):.2f} | {rotation_study.sequence(sc, beta0=b)} | {s1:.3f} | {s2:.4f} |"
        )
    return out + [""]


def test_rotation_profile_study(benchmark):
    rows = benchmark.pedantic(
        rotation_study.repeats,
        args=(FIGURE4,),
        kwargs={"profiled": ("beta0", "xi_L")},
        rounds=1,
        iterations=1,
    )
    lines = coverage_table.preamble(
        "Figure 14's fit on the figure-4 scene: a kink of χ² in β0, and profile intervals",
        "tests/benchmarks/test_rotation_profile_study.py",
    ) + [rotation_study.describe(FIGURE4), "", *kink_table(FIGURE4)]
    lines += rotation_study.section("Generated with the fit's closure (paper)", FIGURE4, rows)
    deg = math.degrees
    lines += [
        "| seed | β0 − truth (deg) | covariance interval (deg) | profile interval (deg) |",
        "|---|---|---|---|",
    ]
    for seed, r in enumerate(rows):
        (b, clo, chi), (_, plo, phi) = r["beta0"], r["profiles"]["beta0"]
        t = FIGURE4.beta0
        lines.append(
            f"| {seed} | {deg(b - t):+.2f} | [{deg(clo - t):+.2f}, {deg(chi - t):+.2f}] "
            f"| [{deg(plo - t):+.2f}, {deg(phi - t):+.2f}] |"
        )
    write_text(OUT, "\n".join(lines) + "\n")
