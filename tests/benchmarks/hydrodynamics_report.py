"""Accuracy-versus-time study and validation report of the two-sphere hydrodynamics.

``python -m tests.benchmarks.hydrodynamics_report [reports]`` writes

* ``reports/accuracy/hydrodynamics.md``: series terms K against error against time for
  the reference path (errors against the exact equal-sphere solutions and against a
  900-term run, per function and λ), and the fast path timed as ratios to a numpy
  baseline measured in the same run;
* ``reports/hydrodynamics.md`` with ``reports/hydrodynamics/*.png``: every function
  against ξ on log axes for λ = 0.1, 1, 10, the validation table, the near-contact
  constants with the error of (2.16)–(2.17), and the hand-over bands.

Takes a few minutes on two shared cores (the 900-term runs dominate).
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
import timeit
from pathlib import Path

import numpy as np

from model import approaching_spheres, sphere_plane, stimson_jeffery
from model.hydrodynamics import (
    MOBILITY_NAMES,
    mobility_functions,
    near_contact_constants,
    relative_mobility,
)
from model.hydrodynamics.fast import build_fast_mobility
from model.hydrodynamics.mobility import pair_mobility_blocks
from model.hydrodynamics.resistance import XI_LUBRICATION, near_contact_forms, resistance_functions
from model.hydrodynamics.twin_multipole import DEFAULT_TERMS, twin_multipole_coefficients

HARD_BAND = 2.0 + np.array([1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1])
TERMS = (100, 150, 200, 300, 450, 600)
REFERENCE_TERMS = 900
STUDY_LAMS = (0.01, 0.1, 1.0, 10.0, 100.0)
PLOT_LAMS = (0.1, 1.0, 10.0)


def machine() -> str:
    return (f"{platform.machine()}, {os.cpu_count()} cores shared with other jobs, "
            f"Python {platform.python_version()}")


def _matrix(lam: float, s: np.ndarray, terms: int) -> np.ndarray:
    m = mobility_functions(lam, s, terms)
    return np.array([np.atleast_1d(getattr(m, k)) for k in MOBILITY_NAMES])


def _coefficient_time(lam: float, terms: int) -> float:
    best = math.inf
    for _ in range(2):
        twin_multipole_coefficients.cache_clear()
        start = time.perf_counter()
        twin_multipole_coefficients(lam, terms)
        best = min(best, time.perf_counter() - start)
    return best


def terms_study() -> list[str]:
    lines = ["### Reference path: series terms K against error and time", "",
             "Error of the mobility functions over the hard band s − 2 = 1e-4 … 0.1 "
             "(7 points).  λ = 1: relative error of x11a + x12a against Stimson & Jeffery "
             "(1926) and of x11a − x12a against the Brenner/Maude approach solution, both "
             "exact.  Other λ: largest |f_K − f_900| / max|f| over the 17 functions "
             "(an estimate: the 900-term run has its own, smaller, error).  Time: the "
             "recurrences for one λ (all families), best of 2; evaluating 10⁴ separations "
             "then takes a further ~0.1 s.", "",
             "| K | time (s) | λ=1 SJ | λ=1 approach | " +
             " | ".join(f"λ={lam:g} vs 900" for lam in STUDY_LAMS if lam != 1.0) + " |",
             "|---|---|---|---|" + "---|" * (len(STUDY_LAMS) - 1)]
    sj = stimson_jeffery.drag_factor(HARD_BAND)
    ap = approaching_spheres.relative_mobility(HARD_BAND - 2.0)
    refs = {lam: _matrix(lam, HARD_BAND, REFERENCE_TERMS) for lam in STUDY_LAMS if lam != 1.0}
    per_function = {}
    for k in TERMS:
        t = _coefficient_time(1.0, k)
        m = mobility_functions(1.0, HARD_BAND, k)
        e_sj = np.max(np.abs((m.x11a + m.x12a) * sj - 1))
        e_ap = np.max(np.abs((m.x11a - m.x12a) / ap - 1))
        cells = []
        for lam, ref in refs.items():
            err = np.abs(_matrix(lam, HARD_BAND, k) - ref).max(axis=1) / np.abs(ref).max(axis=1)
            if k == DEFAULT_TERMS:
                per_function[lam] = err
            cells.append(f"{err.max():.1e}")
        lines.append(f"| {k} | {t:.2f} | {e_sj:.1e} | {e_ap:.1e} | " + " | ".join(cells) + " |")
    lines += ["", f"Per function at the default K = {DEFAULT_TERMS} (same measure, hard band):",
              "", "| function | " + " | ".join(f"λ={lam:g}" for lam in per_function) + " |",
              "|---|" + "---|" * len(per_function)]
    for i, name in enumerate(MOBILITY_NAMES):
        lines.append(f"| {name} | " + " | ".join(f"{per_function[lam][i]:.1e}"
                                                  for lam in per_function) + " |")
    lines += ["", "Far from the hard band the series converge geometrically: for s ≥ 2.1 "
              "the λ = 1 errors against the exact solutions are at round-off (≤ 3e-13).  "
              "In the hard band the error is that of the truncated remainder series "
              "(coefficients falling like m⁻³, with a slow cos(c√m) oscillation), largest "
              "at contact and growing with |ln λ| (the coefficients reach their asymptotic "
              "form only for m ≫ max(λ, 1/λ)).  With the default K the issue's full "
              "accuracy (≈1e-8) holds for the X^A functions at 0.1 ≤ λ ≤ 10, for the X^C "
              "functions (x11c, x12c, x22c) at every λ (exact bispherical sum, so their "
              "K-difference above is zero; checked against the series for s ≥ 2.2 and the "
              "closed-form contact values in tests/hydrodynamics/test_near_contact_accuracy.py) "
              "and for all functions at λ = 1 to ~1e-7; the Y^A functions at λ = 0.1, 10 are "
              "good to ~1e-6, Y^B and Y^C to ~5e-5, and the "
              "Y-functions at λ = 0.01, 100 to ~1e-2 near contact.  More terms help slowly "
              "(error ~K⁻²) at a cost ~K³.", ""]
    return lines


def _best(stmt, number: int) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=5)) / number


def speed_study() -> list[str]:
    s_many = np.linspace(2.0001, 6.0, 10_000)
    poly = np.linspace(-1.0, 1.0, 19)
    base = _best(lambda: np.polyval(poly, s_many), 200)
    build = recurrences = math.inf
    for _ in range(3):  # best of 3: single wall times on a shared machine are noisy
        twin_multipole_coefficients.cache_clear()
        start = time.perf_counter()
        fm = build_fast_mobility(0.7)
        build = min(build, time.perf_counter() - start)
        twin_multipole_coefficients.cache_clear()
        start = time.perf_counter()
        twin_multipole_coefficients(0.7)
        recurrences = min(recurrences, time.perf_counter() - start)
    rows = [
        ("baseline: numpy polyval, degree 18, 10⁴ points", base),
        ("fast: all 17 at one s, `FastMobility.scalar` (array out)", _best(
            lambda: fm.scalar(2.05), 2000)),
        ("fast: all 17 at one s, `FastMobility(s)` (dataclass out)", _best(lambda: fm(2.05), 2000)),
        ("fast: all 17 at 10⁴ values of s", _best(lambda: fm.values(s_many), 20)),
        ("fast: build the interpolants for one λ (incl. recurrences)", build),
        ("  of which the twin-multipole recurrences", recurrences),
        ("reference: all 17 at one s (coefficients cached)", _best(
            lambda: mobility_functions(0.7, 2.05), 20)),
        ("reference: all 17 at 10⁴ values of s", _best(
            lambda: mobility_functions(0.7, s_many), 2)),
    ]
    lines = ["### Fast path and reference path: time", "",
             "Best of 5 repeats (builds: best of 3); ratios to the baseline measured in "
             "the same run.  Issue targets: one s ≤ 10 µs, 10⁴ values ≤ 5 ms, one λ ≤ 1 s.", "",
             "| operation | time | ratio to baseline |", "|---|---|---|"]
    for label, t in rows:
        lines.append(f"| {label} | {t * 1e6:,.1f} µs | {t / base:.3g} |")
    return lines + [""]


def accuracy_section() -> str:
    lines = ["## Two-sphere hydrodynamics: series terms, accuracy and time", "",
             f"Generated by `python -m tests.benchmarks.hydrodynamics_report` on {machine()}.  "
             "Do not edit.", "",
             "Reference path: Jeffrey & Onishi (1984) twin-multipole resistance series to "
             "power K of 2/s, with the near-contact singularities (ξ⁻¹, ln ξ⁻¹, ξ ln ξ⁻¹) "
             "subtracted term by term, inverted to mobilities; X^C for "
             "s < 4 from the exact bispherical solution (Jeffery 1915); lubrication forms "
             "below ξ = 1e-6.  Fast path: per-λ Chebyshev interpolants in ln ξ and 2/s.", ""]
    lines += terms_study()
    lines += speed_study()
    return "\n".join(lines)


# ---------------------------------------------------------------- figures
def plot_functions(out_dir: Path) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    xi = np.geomspace(1e-6, 1e2, 300)
    names = []
    for lam in PLOT_LAMS:
        f = mobility_functions(lam, 2.0 + xi)
        big_l, big_m = relative_mobility(lam, 0.0, 2.0 + xi)
        series = [(k, np.asarray(getattr(f, k))) for k in MOBILITY_NAMES]
        series += [("L (γ=0)", big_l), ("M (γ=0)", big_m)]
        fig, axes = plt.subplots(4, 5, figsize=(16, 12), sharex=True)
        for ax, (name, v) in zip(axes.ravel(), series, strict=False):
            pos = np.where(v > 0, v, np.nan)
            neg = np.where(v < 0, -v, np.nan)
            ax.loglog(xi, pos, "C0-", label="> 0")
            ax.loglog(xi, neg, "C3--", label="< 0 (|f|)")
            ax.axvline(XI_LUBRICATION, color="0.7", lw=0.8)
            ax.set_title(name)
            ax.grid(True, which="both", alpha=0.3)
        axes.ravel()[-1].axis("off")
        for ax in axes[-1]:
            ax.set_xlabel("ξ = s − 2")
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"Two-sphere mobility functions, λ = {lam:g} (|f|; dashed where f < 0)")
        fig.tight_layout()
        name = f"functions_lam{lam:g}.png"
        fig.savefig(out_dir / name, dpi=80)
        plt.close(fig)
        names.append(name)
    return names


# ---------------------------------------------------------------- validation
def validation_rows() -> list[tuple[str, str, str, str]]:
    from scipy.special import zeta

    rows = []
    s_far = np.linspace(2.01, 10.0, 40)
    s_near = 2.0 + np.geomspace(1e-4, 1e-2, 20)
    for label, s, tol in (("[2.01, 10]", s_far, "1e-5"), ("[2.0001, 2.01]", s_near, "1e-4")):
        m = mobility_functions(1.0, s)
        err = np.max(np.abs((m.x11a + m.x12a) * stimson_jeffery.drag_factor(s) - 1))
        rows.append((f"x11a + x12a, λ = 1, s ∈ {label}", "Stimson & Jeffery 1926 (exact)",
                     f"{err:.1e}", tol))
    xi = np.geomspace(1e-4, 8.0, 30)
    m = mobility_functions(1.0, 2.0 + xi)
    err = np.max(np.abs((m.x11a - m.x12a) / approaching_spheres.relative_mobility(xi) - 1))
    rows.append(("L = x11a − x12a, λ = 1, ξ ∈ [1e-4, 8]", "Brenner/Maude 1961 approach (exact)",
                 f"{err:.1e}", "3e-7"))
    for lam in (0.1, 1.0, 10.0):
        forms = near_contact_forms(lam)
        x11 = lam**3 / (1 + lam) ** 3 * zeta(3, lam / (1 + lam))
        rows.append((f"X11C at contact, λ = {lam:g}", "λ³ζ(3, λ/(1+λ))/(1+λ)³ (J&O 1984)",
                     f"{abs(forms['X11C'].constant - x11):.1e} (abs)",
                     "1e-6" if lam == 1 else "5e-4"))
    gap = np.array([1e-4, 1e-3, 1e-2, 0.1, 1.0, 3.0])
    lams = (12.5, 25.0, 50.0)
    v = [resistance_functions(lam, 2.0 + 2.0 * gap / (1.0 + lam)) for lam in lams]
    lim = (8 * v[2].X11A - 6 * v[1].X11A + v[0].X11A) / 3
    err = np.max(np.abs(lim / sphere_plane.normal_drag_factor(gap) - 1))
    rows.append(("X11A, λ → ∞ (Richardson from λ = 12.5, 25, 50), δ/a ∈ [1e-4, 3]",
                 "Brenner 1961 sphere–plane (exact)", f"{err:.1e}", "5e-4"))

    def tr(r):
        return 48 * r.Y11C / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)

    def rot(r):
        return 48 * r.Y11A / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)

    near = np.array([1e-4, 1e-3])
    v = [resistance_functions(lam, 2.0 + 2.0 * near / (1.0 + lam)) for lam in lams]
    wall = sphere_plane.near_wall_mobility(near)
    for label, fn, ref, tol in (("translation (Y^A, Y^B, Y^C)", tr, wall.translation, "1e-3"),
                                ("rotation (Y^A, Y^B, Y^C)", rot, wall.rotation, "1e-2")):
        lim = (8 * fn(v[2]) - 6 * fn(v[1]) + fn(v[0])) / 3
        rows.append((f"sphere 1 near a wall, {label}, δ/a = 1e-4, 1e-3",
                     "Goldman–Cox–Brenner 1967", f"{np.max(np.abs(lim / ref - 1)):.1e}", tol))
    worst_exchange = 0.0
    s = 2.0 + np.geomspace(1e-5, 10.0, 12)
    for lam in (0.01, 0.1, 0.5, 10.0, 100.0):
        a, b = mobility_functions(lam, s), mobility_functions(1.0 / lam, s)
        for mine, theirs, sign in (("x22a", "x11a", 1), ("y22b", "y11b", -1),
                                   ("y21b", "y12b", -1), ("y22c", "y11c", 1)):
            d = np.abs(getattr(a, mine) - sign * getattr(b, theirs))
            worst_exchange = max(worst_exchange, float(np.max(d)))
    rows.append(("exchange relations λ ↔ 1/λ, λ ∈ [0.01, 100]", "identity (separate runs)",
                 f"{worst_exchange:.1e} (abs)", "1e-9 rel"))
    worst_touch, min_eig = 0.0, math.inf
    for lam in (0.01, 0.1, 1.0, 10.0, 100.0):
        m = mobility_functions(lam, 2.0 + 1e-9)
        worst_touch = max(worst_touch, abs(m.x11a - 2 * m.x12a / (1 + lam)) / m.x11a,
                          abs(m.x11a - m.x22a / lam) / m.x11a)
    rows.append(("touching identity x11a = 2x12a/(1+λ) = x22a/λ at ξ = 1e-9",
                 "rigid-body limit", f"{worst_touch:.1e}", "1e-5"))
    s = 2.0 + np.concatenate([np.geomspace(1e-8, 1e-1, 15), [0.5, 2.0, 10.0, 100.0]])
    for lam in (0.01, 0.1, 1.0, 10.0, 100.0):
        f = mobility_functions(lam, s)
        for i in range(s.size):
            fi = type(f)(**{k: np.asarray(getattr(f, k))[i] for k in MOBILITY_NAMES})
            for block in pair_mobility_blocks(lam, fi):
                min_eig = min(min_eig, float(np.linalg.eigvalsh(block).min()
                                             / np.abs(block).max()))
    rows.append(("pair mobility positive definite, λ ∈ [0.01, 100], ξ ≥ 1e-8",
                 "smallest eigenvalue / largest entry", f"{min_eig:.1e}", "> 0"))
    l1 = max(abs(near_contact_constants(1.0, g).L1 - 2) for g in (-0.5, 0.0, 0.5, 0.99))
    rows.append(("L1 = 2 at λ = 1, γ ∈ {−0.5, 0, 0.5, 0.99}", "eq. (2.16)", f"{l1:.1e}", "1e-12"))
    rows.append(("M0 at λ = 1 (M at contact)", "Batchelor 1976: H(0) ≈ 0.401",
                 f"{near_contact_constants(1.0, 0.0).M0:.4f}", "—"))
    return rows


def near_contact_table() -> list[str]:
    lines = ["| λ | γ | L1 | M0 | M1 | M2 | e1 | e2 | L/(L1ξ) − 1 at ξ = 1e-4, 1e-3, 1e-2, "
             "5e-2 | M/M₍₂.₁₇₎ − 1 at the same ξ |", "|---|---|---|---|---|---|---|---|---|---|"]
    xi = np.array([1e-4, 1e-3, 1e-2, 5e-2])
    for lam, gamma in ((1.0, 0.0), (1.0, 0.5), (0.5, 1.0), (2.0, 0.2), (0.1, 1.0),
                       (10.0, 0.005)):
        c = near_contact_constants(lam, gamma)
        big_l, big_m = relative_mobility(lam, gamma, 2.0 + xi)
        el = ", ".join(f"{v:+.2e}" for v in big_l / c.L(xi) - 1)
        em = ", ".join(f"{v:+.2e}" for v in big_m / c.M(xi) - 1)
        lines.append(f"| {lam:g} | {gamma:g} | {c.L1:.6g} | {c.M0:.6g} | {c.M1:.6g} | "
                     f"{c.M2:.6g} | {c.e1:.6g} | {c.e2:.6g} | {el} | {em} |")
    return lines


def hand_over_rows() -> list[str]:
    lines = ["| hand-over | where | agreement | d/ds jump |", "|---|---|---|---|"]
    for lam in (0.1, 1.0, 10.0):
        xi0, h = XI_LUBRICATION, 1e-9
        s = 2.0 + xi0 + h * np.array([-3.0, -2.0, -1.0, 0.0, 1.0, 2.0])
        f = mobility_functions(lam, s)
        jump, dslope = 0.0, 0.0
        for name in MOBILITY_NAMES:
            v = np.asarray(getattr(f, name))
            scale = np.abs(v).max()
            below = 3 * v[2] - 3 * v[1] + v[0]
            sb = (2.5 * v[2] - 4 * v[1] + 1.5 * v[0]) / ((s[2] - s[0]) / 2)
            sa = (-3 * v[3] + 4 * v[4] - v[5]) / (s[5] - s[3])
            jump = max(jump, abs(v[3] - below) / scale)
            dslope = max(dslope, abs(sa - sb) / scale)
        lines.append(f"| lubrication forms ↔ series, λ = {lam:g} | ξ = 1e-6 | {jump:.1e} "
                     f"(rel) | {dslope:.2g} · max|f| per unit s |")
    lines.append("| plain ↔ singular-subtracted series sum | s = 4 | ≤ 1e-12 (test) | "
                 "both exact: smooth |")
    for lam in (0.1, 1.0, 10.0):
        fm = build_fast_mobility(lam)
        edges = np.concatenate([2.0 + np.exp(fm.t_edges[1:-1]), 2.0 / fm.x_edges[1:]])
        s = np.concatenate([edges * (1 - 1e-12), edges * (1 + 1e-12)])
        ref = _matrix(lam, s, DEFAULT_TERMS)
        fast = fm.values(s)
        big = np.abs(ref) >= 1e-6
        err = np.max(np.abs(fast - ref)[big] / np.abs(ref)[big])
        lines.append(f"| fast interpolant panels ↔ each other, λ = {lam:g} | "
                     f"{edges.size} panel edges | {err:.1e} vs reference | continuous to "
                     "the same order |")
    return lines


def validation_report(reports: Path) -> str:
    pngs = plot_functions(reports / "hydrodynamics")
    lines = ["# Two-sphere hydrodynamics (issue 2)", "",
             f"Generated by `python -m tests.benchmarks.hydrodynamics_report` on {machine()}.  "
             "Do not edit.  Costs and convergence: `reports/accuracy/hydrodynamics.md`.", "",
             "## Functions", "",
             "The seventeen mobility functions of eqs. (2.2)–(2.5) (Jeffrey & Onishi "
             "normalisation) and L, M of (2.13)–(2.14) at γ = 0, against ξ = s − 2 on log "
             "axes; the grey line marks ξ = 1e-6, below which the lubrication forms are "
             "used.", ""]
    lines += [f"![functions]({'hydrodynamics/' + p})" for p in pngs]
    lines += ["", "## Validation", "",
              "Measured now; the tolerance is the one asserted in `tests/hydrodynamics/`.",
              "", "| check | oracle | measured | tolerance |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in validation_rows()]
    lines += ["", "## Near-contact constants of (2.16)–(2.17)", "",
              "Computed from the near-contact resistance forms (rank-one inverse for L1, an "
              "exact fit of the ℓ-rational form for M), and the error of the forms against "
              "the direct L, M.  For λ = 1 at ξ = 0.05, L/ξ is 21% below L1 (the issue's "
              "\"about 13%\" is the ln ξ term alone).", ""]
    lines += near_contact_table()
    lines += ["", "## Hand-over bands", ""]
    lines += hand_over_rows()
    return "\n".join(lines) + "\n"


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    reports = Path(args[0] if args else "reports")
    _write(reports / "accuracy" / "hydrodynamics.md", accuracy_section() + "\n")
    _write(reports / "hydrodynamics.md", validation_report(reports))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
