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
import subprocess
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
from model.hydrodynamics.mobility import invert_resistance, pair_mobility_blocks
from model.hydrodynamics.resistance import (
    XI_LUBRICATION,
    clear_caches,
    near_contact_forms,
    resistance_functions,
)
from model.hydrodynamics.series import MATCH_WINDOW
from model.hydrodynamics.twin_multipole import DEFAULT_TERMS, twin_multipole_coefficients

HARD_BAND = 2.0 + np.array([1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1])
TERMS = (150, 300, 450, 600)
REFERENCE_TERMS = 900
STUDY_LAMS = (0.01, 0.1, 1.0, 10.0, 100.0)
PLOT_LAMS = (0.1, 1.0, 10.0)


def machine() -> str:
    return (f"{platform.machine()}, {os.cpu_count()} cores shared with other jobs, "
            f"Python {platform.python_version()}")


def _matrix(lam: float, s: np.ndarray, terms: int, matched: bool = True) -> np.ndarray:
    """The 17 mobility functions (rows) at ``s``: reference path, or the plain K-term sums."""
    if matched:
        m = mobility_functions(lam, s, terms)
        return np.array([np.atleast_1d(getattr(m, k)) for k in MOBILITY_NAMES])
    values = invert_resistance(lam, resistance_functions(lam, s, terms, matched=False))
    return np.array([values[k] for k in MOBILITY_NAMES])


def _coefficient_time(lam: float, terms: int) -> float:
    best = math.inf
    for _ in range(2):
        clear_caches()
        start = time.perf_counter()
        twin_multipole_coefficients(lam, terms)
        best = min(best, time.perf_counter() - start)
    return best


def _equal_sphere_errors(terms: int, matched: bool) -> tuple[float, float]:
    m = _matrix(1.0, HARD_BAND, terms, matched)
    x11, x12 = m[MOBILITY_NAMES.index("x11a")], m[MOBILITY_NAMES.index("x12a")]
    sj = np.max(np.abs((x11 + x12) * stimson_jeffery.drag_factor(HARD_BAND) - 1))
    ap = np.max(np.abs((x11 - x12) / approaching_spheres.relative_mobility(HARD_BAND - 2.0) - 1))
    return sj, ap


def _relative_error(value: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per function: max over the band of |f − f_ref| / max|f_ref|."""
    return np.abs(value - ref).max(axis=1) / np.abs(ref).max(axis=1)


def terms_study() -> list[str]:
    lines = ["### Reference path: series terms K against error and time", "",
             "Error of the mobility functions over the hard band s − 2 = 1e-4 … 0.1 "
             "(7 points), for the plain K-term sums (\"plain\") and for the reference "
             "path, whose remainder below ξ = 22.5/K is the matched near-contact expansion "
             "(\"matched\"; `model/hydrodynamics/series.py`).  λ = 1: relative error of "
             "x11a + x12a against Stimson & Jeffery (1926) and of x11a − x12a against the "
             "Brenner/Maude approach solution, both exact.  Other λ: largest "
             f"|f_K − f_{REFERENCE_TERMS}| / max|f| over the 17 functions against the "
             f"matched {REFERENCE_TERMS}-term run (an estimate: that run has its own error; "
             "against a 1800-term run, measured once, it is 3e-7 at λ = 0.1, 10).  "
             "Time: the recurrences for one λ (all families), best of 2.", ""]
    head = "| K | time (s) | λ=1 SJ plain / matched | λ=1 approach plain / matched | "
    head += " | ".join(f"λ={lam:g} plain / matched" for lam in STUDY_LAMS if lam != 1.0)
    lines += [head + " |", "|---|---|---|---|" + "---|" * (len(STUDY_LAMS) - 1)]
    lams = [lam for lam in STUDY_LAMS if lam != 1.0]
    refs = {lam: _matrix(lam, HARD_BAND, REFERENCE_TERMS) for lam in STUDY_LAMS}
    per_function = {}
    for k in TERMS:
        t = _coefficient_time(1.0, k)
        (sj_p, ap_p), (sj_m, ap_m) = _equal_sphere_errors(k, False), _equal_sphere_errors(k, True)
        cells = []
        for lam in lams:
            plain = _relative_error(_matrix(lam, HARD_BAND, k, False), refs[lam])
            matched = _relative_error(_matrix(lam, HARD_BAND, k), refs[lam])
            cells.append(f"{plain.max():.1e} / {matched.max():.1e}")
        lines.append(f"| {k} | {t:.2f} | {sj_p:.1e} / {sj_m:.1e} | {ap_p:.1e} / {ap_m:.1e} | "
                     + " | ".join(cells) + " |")
    for lam in STUDY_LAMS:
        per_function[lam] = (_relative_error(_matrix(lam, HARD_BAND, DEFAULT_TERMS, False),
                                             refs[lam]),
                             _relative_error(_matrix(lam, HARD_BAND, DEFAULT_TERMS), refs[lam]))
    lines += ["", f"Per function at the default K = {DEFAULT_TERMS} (same measure, hard band; "
              f"plain / matched, against the matched {REFERENCE_TERMS}-term run; at λ = 0.01 "
              "and 100 the matched expansion has weight 0, see `match_weight`):", "",
              "| function | " + " | ".join(f"λ={lam:g}" for lam in per_function) + " |",
              "|---|" + "---|" * len(per_function)]
    for i, name in enumerate(MOBILITY_NAMES):
        lines.append(f"| {name} | " + " | ".join(
            f"{per_function[lam][0][i]:.1e} / {per_function[lam][1][i]:.1e}"
            for lam in per_function) + " |")
    lines += ["", "Independent check of the matched expansion: the X^C series (derived here, "
              "not used by the reference path near contact) run through the same expansion, "
              "against the exact bispherical X^C (Jeffery 1915), hard band, K = "
              f"{DEFAULT_TERMS}; largest relative error of X11C, X12C, X22C:", "",
              "| λ | plain | matched |", "|---|---|---|"]
    for lam in STUDY_LAMS:
        plain, matched = _axial_series_errors(lam)
        lines.append(f"| {lam:g} | {plain:.1e} | {matched:.1e} |")
    lines += ["", "Reading.  Far from the hard band the series converge geometrically (for "
              "s ≥ 2.1 the λ = 1 errors against the exact solutions are at round-off, "
              "≤ 3e-13).  In the hard band the plain sums converge like K⁻² at a cost ~K³.  "
              "The remainder coefficients carry, besides the rational-in-m image of the "
              "ξ^k ln ξ terms, a slowly oscillating part ∝ exp(κ m^(1/3)) (the image of an "
              "exponentially small exp(−C/√ξ) term), so a tail extrapolated in 1/m does not "
              "work; the matched expansion instead fits the lubrication structure "
              "Σ a_k ξ^k + ln ξ Σ d_k ξ^k to the converged sum on 22.5/K ≤ ξ ≤ 45/K and "
              "converges roughly like K⁻⁵ (λ = 0.1, 300 → 600) and K⁻⁴…K⁻⁵ (λ = 1, exact oracle).  "
              "With K = 450: λ = 1 at ≲ 2e-8 (exact oracle), the X^A functions and most Y "
              "functions at λ = 0.1, 10 to ≲ 1e-7, the worst Y^B/Y^C ones (y12c, y21b at "
              "λ = 0.1; their mirrors at 10) to ~1e-5, ten times better than the plain sums "
              "but short of the 1e-8 goal; the X^C functions are exact (bispherical) at "
              "every λ.  At λ = 0.01 and 100 the window is no longer thin compared with the "
              "small sphere and the plain sums are kept (~5e-3 near contact).", ""]
    return lines


def _axial_series_errors(lam: float) -> tuple[float, float]:
    """X^C from its series (plain and matched) against the exact bispherical sum."""
    from model.hydrodynamics.resistance import AXIAL_NAMES, _table, axial_rotation_exact
    from model.hydrodynamics.series import match_weight, remainder_expansion, series_value

    xi = HARD_BAND - 2.0
    coeffs = twin_multipole_coefficients(lam)
    worst_plain = worst_matched = 0.0
    for name, exact in zip(AXIAL_NAMES, axial_rotation_exact(lam, xi), strict=True):
        pref, family, at_inv, parity, amps = _table(lam)[name]
        c = getattr(coeffs, family).inv if at_inv else getattr(coeffs, family).lam
        expansion = remainder_expansion(c, parity, amps, match_weight(lam, coeffs.terms))
        plain = pref * series_value(c, parity, amps, HARD_BAND)
        matched = pref * series_value(c, parity, amps, HARD_BAND, expansion=expansion)
        worst_plain = max(worst_plain, float(np.max(np.abs(plain / exact - 1))))
        worst_matched = max(worst_matched, float(np.max(np.abs(matched / exact - 1))))
    return worst_plain, worst_matched


def _best(stmt, number: int) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=5)) / number


_SINGLE_THREAD_PROBE = """
import timeit, numpy as np
from model.hydrodynamics.fast import build_fast_mobility
s = np.linspace(2.0001, 6.0, 10_000)
poly = np.linspace(-1.0, 1.0, 19)
fm = build_fast_mobility(0.7)
best = lambda f, n: min(timeit.repeat(f, number=n, repeat=5)) / n
print(best(lambda: np.polyval(poly, s), 200), best(lambda: fm.values(s), 20))
"""


def _single_thread_many() -> tuple[float, float]:
    """(baseline, 10⁴-point fast evaluation) in a fresh process with one BLAS thread."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _SINGLE_THREAD_PROBE], env=env, check=True,
                         capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2])
    base, many = (float(v) for v in out.stdout.split())
    return base, many


def speed_study() -> list[str]:
    s_many = np.linspace(2.0001, 6.0, 10_000)
    poly = np.linspace(-1.0, 1.0, 19)
    base = _best(lambda: np.polyval(poly, s_many), 200)
    build = recurrences = math.inf
    for _ in range(3):  # best of 3: single wall times on a shared machine are noisy
        clear_caches()
        start = time.perf_counter()
        fm = build_fast_mobility(0.7)
        build = min(build, time.perf_counter() - start)
        clear_caches()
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
    st_base, st_many = _single_thread_many()
    lines += [f"| fast: all 17 at 10⁴ values of s, one BLAS thread (own process; its baseline "
              f"{st_base * 1e6:,.1f} µs) | {st_many * 1e6:,.1f} µs | {st_many / st_base:.3g} |",
              "", "The 10⁴-point evaluation is one small matrix product per panel; on a "
              "shared machine a multithreaded BLAS makes those products contend for the "
              "cores (the last row runs the same code with OPENBLAS_NUM_THREADS=1).  Hot "
              "loops fanned out over processes want one BLAS thread per process.", ""]
    return lines


def accuracy_section() -> str:
    lines = ["## Two-sphere hydrodynamics: series terms, accuracy and time", "",
             f"Generated by `python -m tests.benchmarks.hydrodynamics_report` on {machine()}.  "
             "Do not edit.", "",
             "Reference path: Jeffrey & Onishi (1984) twin-multipole resistance series to "
             "power K of 2/s, with the near-contact singularities (ξ⁻¹, ln ξ⁻¹, ξ ln ξ⁻¹) "
             "subtracted term by term and, below ξ = 22.5/K, the remainder from its "
             "near-contact expansion matched to the converged sum; inverted to mobilities; "
             "X^C for s < 4 from the exact bispherical solution (Jeffery 1915); lubrication "
             "forms below ξ = 1e-6.  Fast path: per-λ Chebyshev interpolants in ln ξ and "
             "2/s.", ""]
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
                 f"{err:.1e}", "3e-11"))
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
        value, slope = _matched_hand_over(lam)
        lines.append(f"| matched near-contact expansion ↔ truncated remainder sum, λ = {lam:g} | "
                     f"ξ = 22.5/K = {MATCH_WINDOW[0] / DEFAULT_TERMS:g} (fit on [ξ, 2ξ]) | "
                     f"{value:.1e} of the remainder | {slope:.1e} · remainder/ξ |")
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


def _matched_hand_over(lam: float) -> tuple[float, float]:
    """Largest misfit of the matched expansion on its window, and its slope jump at ξ_m,
    over all series (relative to the remainder's size on the window)."""
    from model.hydrodynamics.resistance import _table
    from model.hydrodynamics.series import power_sum, remainder_coefficients, remainder_expansion

    coeffs = twin_multipole_coefficients(lam)
    xi_m = MATCH_WINDOW[0] / coeffs.terms
    window = np.geomspace(xi_m, 2.0 * xi_m, 57)
    around = xi_m * (1.0 + 1e-6 * np.array([-1.0, 1.0]))
    worst_value = worst_slope = 0.0
    for _, family, at_inv, parity, amps in _table(lam).values():
        c = getattr(coeffs, family).inv if at_inv else getattr(coeffs, family).lam
        expansion = remainder_expansion(c, parity, amps)
        r = remainder_coefficients(c, parity, amps)
        summed = power_sum(r, 2.0 / (2.0 + window))
        scale = np.max(np.abs(summed))
        worst_value = max(worst_value, float(np.max(np.abs(expansion.value(window) - summed))
                                             / scale))
        jump = np.diff(expansion.value(around) - power_sum(r, 2.0 / (2.0 + around)))[0]
        worst_slope = max(worst_slope, abs(jump) / (2e-6 * xi_m) * xi_m / scale)
    return worst_value, worst_slope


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
