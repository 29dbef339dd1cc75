"""Accuracy-versus-time study and validation report of the two-sphere hydrodynamics.

``python -m tests.benchmarks.hydrodynamics_report [reports]`` writes

* ``reports/accuracy/hydrodynamics.md``: series terms K against error against time (the
  X functions against the exact equal-sphere solutions and a 900-term run, the Y functions
  against direct exact transverse solutions); the exact transverse solution's terms,
  convergence, reciprocity, far-field identities and cost, its per-λ table and the
  near-contact form below it; the fast path timed as ratios to a numpy baseline measured
  in the same run;
* ``reports/hydrodynamics.md`` with ``reports/hydrodynamics/*.png``: every function
  against ξ on log axes for λ = 0.1, 1, 10, the validation table, the near-contact
  constants with the error of (2.16)–(2.17), and the hand-over bands.

Takes about two minutes on two shared cores (the 900-term runs and the exact transverse
solves at λ = 0.01, 100 dominate).
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import subprocess
import sys
import time
import timeit
from functools import cache
from pathlib import Path

import numpy as np

from sedtrack.model import approaching_spheres, sphere_plane, stimson_jeffery
from sedtrack.model.bispherical_transverse import (
    TERMS_FACTOR,
    TERMS_MIN,
    TRANSVERSE_NAMES,
    TransverseGeometry,
    far_field,
    transverse_exact,
    transverse_resistance_matrix,
)
from sedtrack.model.hydrodynamics import (
    MOBILITY_NAMES,
    mobility_functions,
    near_contact_constants,
    relative_mobility,
)
from sedtrack.model.hydrodynamics.fast import build_fast_mobility
from sedtrack.model.hydrodynamics.mobility import invert_resistance, pair_mobility_blocks
from sedtrack.model.hydrodynamics.resistance import (
    FORM_ORDER,
    FORM_WINDOW,
    XI_LUBRICATION,
    clear_caches,
    near_contact_forms,
    resistance_functions,
)
from sedtrack.model.hydrodynamics.series import MATCH_WINDOW
from sedtrack.model.hydrodynamics.transverse import (
    FLOOR_SCALE,
    MAX_TERMS,
    NODES,
    XI_TOP,
    transverse_table,
)
from sedtrack.model.hydrodynamics.twin_multipole import DEFAULT_TERMS, twin_multipole_coefficients

HARD_BAND = 2.0 + np.array([1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1])
TERMS = (150, 300, 450, 600)
REFERENCE_TERMS = 900
STUDY_LAMS = (0.01, 0.1, 1.0, 10.0, 100.0)
PLOT_LAMS = (0.1, 1.0, 10.0)
#: Rows of the mobility functions that depend on the Y resistance functions only.
Y_ROWS = np.array([name.startswith("y") for name in MOBILITY_NAMES])
#: Gaps of the exact-transverse study; 1e-5 at λ = 1 only (elsewhere N1 + N2 ≳ 3e4, and
#: the convergence check solves 1.5× that: seconds).
EXACT_GAPS = (1e-1, 1e-2, 1e-3, 1e-4)
EXACT_GAP_EQUAL = 1e-5
#: Off-node points per λ for the table's interpolation error.
OFF_NODES = 8
#: The near-contact form is checked at ξ_lo/100 only where that solve is predicted
#: (from the time of the ξ_lo/10 solve, cost ∝ N1 + N2) to take less than this many
#: seconds.
FORM_CHECK_BUDGET = 3.0
#: Relative step of the one-sided stencils at a switch: the quadratic's truncation is
#: ~(3·1e-5)³ ≈ 3e-14 of f and the slope's round-off ~1e-16/1e-5 = 1e-11 of f/ξ.
SWITCH_STEP = 1e-5


def machine() -> str:
    return (
        f"{platform.machine()}, {os.cpu_count()} cores shared with other jobs, "
        f"Python {platform.python_version()}"
    )


def _rows(values: dict[str, np.ndarray]) -> np.ndarray:
    """The 17 mobility functions as rows (order of MOBILITY_NAMES)."""
    return np.array([np.atleast_1d(values[k]) for k in MOBILITY_NAMES])


def _matrix(
    lam: float,
    s: np.ndarray,
    terms: int = DEFAULT_TERMS,
    matched: bool = True,
    exact_transverse: bool = True,
) -> np.ndarray:
    """The 17 mobility functions (rows) at ``s``: the reference path by default, the plain
    K-term sums with ``matched=False``, series-only Y with ``exact_transverse=False``."""
    return _rows(
        invert_resistance(lam, resistance_functions(lam, s, terms, matched, exact_transverse))
    )


@cache
def _direct(lam: float, xi: float) -> dict[str, float]:
    """The ten exact transverse resistance functions at one gap, solved directly (cached:
    several sections compare against the same solves)."""
    return {name: float(v[0]) for name, v in transverse_exact(lam, xi).items()}


def _direct_resistance(lam: float, s: np.ndarray):
    """Resistance functions with every Y replaced by its direct exact solve."""
    solves = [_direct(lam, float(x)) for x in s - 2.0]
    return dataclasses.replace(
        resistance_functions(lam, s),
        **{name: np.array([d[name] for d in solves]) for name in TRANSVERSE_NAMES},
    )


def _equal_sphere_xa(s: np.ndarray) -> dict[str, np.ndarray]:
    """x11a = x22a, x12a at λ = 1 from Stimson & Jeffery (sum) and Brenner/Maude (difference)."""
    total = 1.0 / stimson_jeffery.drag_factor(s)
    diff = approaching_spheres.relative_mobility(s - 2.0)
    return {"x11a": (total + diff) / 2, "x12a": (total - diff) / 2, "x22a": (total + diff) / 2}


@cache
def _reference(lam: float) -> np.ndarray:
    """Best available mobility functions on the hard band: Y rows from direct exact solves;
    X rows from the matched 900-term run, at λ = 1 the X^A ones from the exact oracles."""
    ref = np.where(
        Y_ROWS[:, None],
        _rows(invert_resistance(lam, _direct_resistance(lam, HARD_BAND))),
        _matrix(lam, HARD_BAND, REFERENCE_TERMS),
    )
    if lam == 1.0:
        for name, v in _equal_sphere_xa(HARD_BAND).items():
            ref[MOBILITY_NAMES.index(name)] = v
    return ref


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


def _variants(lam: float, terms: int) -> dict[str, np.ndarray]:
    """Per-function error on the hard band of the plain sums, the matched series and the
    reference path (exact transverse Y), against :func:`_reference`."""
    ref = _reference(lam)
    return {
        "plain": _relative_error(_matrix(lam, HARD_BAND, terms, False, False), ref),
        "matched": _relative_error(_matrix(lam, HARD_BAND, terms, True, False), ref),
        "exact": _relative_error(_matrix(lam, HARD_BAND, terms), ref),
    }


def terms_study() -> list[str]:
    lines = [
        "### Reference path: series terms K against error and time",
        "",
        "Error of the mobility functions over the hard band s − 2 = 1e-4 … 0.1 "
        "(7 points), largest |f_K − f_ref| / max|f_ref| over the 17 functions, for three "
        'paths: the plain K-term sums ("plain"); the series with the remainder below '
        "ξ = 22.5/K from the matched near-contact expansion, for every function "
        '("matched", `model/hydrodynamics/series.py`; the Y functions as before the '
        "exact transverse solution, `exact_transverse=False`); and the reference path "
        '("exact": X as "matched", Y from the exact transverse solution, its table and '
        "its near-contact form, independent of K).  References f_ref: the Y functions "
        "against direct exact transverse solves at every point "
        "(`model/bispherical_transverse.py`, converged to ≲ 1e-11 there, see the next "
        "section); the X functions against the matched "
        f"{REFERENCE_TERMS}-term run (an estimate: that run has its own error; against "
        "a 1800-term run, measured once, 3e-7 at λ = 0.1, 10), at λ = 1 the X^A ones "
        "against the exact solutions.  The λ = 1 columns SJ and approach: relative "
        "error of x11a + x12a against Stimson & Jeffery (1926) and of x11a − x12a "
        "against the Brenner/Maude approach solution.  Time: the recurrences for one λ "
        "(all families), best of 2.",
        "",
    ]
    head = "| K | time (s) | λ=1 SJ plain / matched | λ=1 approach plain / matched | "
    head += " | ".join(f"λ={lam:g} plain / matched / exact" for lam in STUDY_LAMS)
    lines += [head + " |", "|---|---|---|---|" + "---|" * len(STUDY_LAMS)]
    for k in TERMS:
        t = _coefficient_time(1.0, k)
        (sj_p, ap_p), (sj_m, ap_m) = _equal_sphere_errors(k, False), _equal_sphere_errors(k, True)
        cells = []
        for lam in STUDY_LAMS:
            v = _variants(lam, k)
            cells.append(" / ".join(f"{v[key].max():.1e}" for key in ("plain", "matched", "exact")))
        lines.append(
            f"| {k} | {t:.2f} | {sj_p:.1e} / {sj_m:.1e} | {ap_p:.1e} / {ap_m:.1e} | "
            + " | ".join(cells)
            + " |"
        )
    per_function = {lam: _variants(lam, DEFAULT_TERMS) for lam in STUDY_LAMS}
    lines += [
        "",
        f"Per function at the default K = {DEFAULT_TERMS} (same measure and "
        "references, hard band).  X functions: plain / matched (the reference path is "
        '"matched"; at λ = 0.01 and 100 the matched expansion has weight 0, see '
        "`match_weight`).  Y functions: reference path (exact transverse) / the "
        "series-only matched path it replaced.",
        "",
        "| function | " + " | ".join(f"λ={lam:g}" for lam in STUDY_LAMS) + " |",
        "|---|" + "---|" * len(STUDY_LAMS),
    ]
    for i, name in enumerate(MOBILITY_NAMES):
        keys = ("exact", "matched") if Y_ROWS[i] else ("plain", "matched")
        lines.append(
            f"| {name} | "
            + " | ".join(
                " / ".join(f"{per_function[lam][key][i]:.1e}" for key in keys) for lam in STUDY_LAMS
            )
            + " |"
        )
    worst_x = max(
        float(v["matched"][~Y_ROWS].max()) for lam, v in per_function.items() if 0.1 <= lam <= 10
    )
    worst_y_old = max(
        float(v["matched"][Y_ROWS].max()) for lam, v in per_function.items() if 0.1 <= lam <= 10
    )
    split = {lam: _split_y_error(lam) for lam in STUDY_LAMS}
    lines += [
        "",
        "Independent check of the matched expansion: the X^C series (derived here, "
        "not used by the reference path near contact) run through the same expansion, "
        "against the exact bispherical X^C (Jeffery 1915), hard band, K = "
        f"{DEFAULT_TERMS}; largest relative error of X11C, X12C, X22C:",
        "",
        "| λ | plain | matched |",
        "|---|---|---|",
    ]
    for lam in STUDY_LAMS:
        plain, matched = _axial_series_errors(lam)
        lines.append(f"| {lam:g} | {plain:.1e} | {matched:.1e} |")
    lines += [
        "",
        "Reading.  Far from the hard band the series converge geometrically (for "
        "s ≥ 2.1 the λ = 1 errors against the exact solutions are at round-off, "
        "≤ 3e-13).  In the hard band the plain sums converge like K⁻² at a cost ~K³.  "
        "The remainder coefficients carry, besides the rational-in-m image of the "
        "ξ^k ln ξ terms, a slowly oscillating part ∝ exp(κ m^(1/3)) (the image of an "
        "exponentially small exp(−C/√ξ) term), so a tail extrapolated in 1/m does not "
        "work; the matched expansion instead fits the lubrication structure "
        "Σ a_k ξ^k + ln ξ Σ d_k ξ^k to the converged sum on 22.5/K ≤ ξ ≤ 45/K and "
        "converges roughly like K⁻⁵ (λ = 0.1, 300 → 600) and K⁻⁴…K⁻⁵ (λ = 1, exact "
        f"oracle).  At K = {DEFAULT_TERMS} the X functions (the reference path still "
        f"uses the matched series for X^A) are within {worst_x:.1e} for 0.1 ≤ λ ≤ 10; "
        "the series-only Y functions were the weak part (up to "
        f"{worst_y_old:.1e} there).  The reference path now takes Y from the exact "
        "transverse solution; its largest Y error on the hard band (same measure), "
        "at the points with ξ ≥ ξ_lo (table) / ξ < ξ_lo (fitted near-contact form): "
        + ", ".join(f"{a:.1e} / {b:.1e} (λ = {lam:g})" for lam, (a, b) in split.items())
        + ".  "
        + _small_function_note(per_function)
        + "  The X^C functions are exact "
        "(bispherical) at every λ.  At λ = 0.01 and 100 the matched window is no "
        "longer thin compared with the small sphere and the plain X sums are kept.",
        "",
    ]
    return lines


def _axial_series_errors(lam: float) -> tuple[float, float]:
    """X^C from its series (plain and matched) against the exact bispherical sum."""
    from sedtrack.model.hydrodynamics.resistance import AXIAL_NAMES, _table, axial_rotation_exact
    from sedtrack.model.hydrodynamics.series import match_weight, remainder_expansion, series_value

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


def _small_function_note(per_function: dict[float, dict[str, np.ndarray]]) -> str:
    """Size and absolute error of the worst Y function of the reference path at λ = 0.01,
    100 (the per-function measure is relative to the function's own largest value)."""
    parts = []
    for lam in (0.01, 100.0):
        err = np.where(Y_ROWS, per_function[lam]["exact"], -1.0)
        i = int(np.argmax(err))
        size = float(np.abs(_reference(lam)[i]).max())
        parts.append(
            f"{MOBILITY_NAMES[i]} at λ = {lam:g} (error {err[i]:.1e}) is at most "
            f"{size:.1e} in size, an absolute error of {err[i] * size:.1e}"
        )
    return (
        "The largest Y errors at the extreme ratios, with the functions' sizes: "
        + "; ".join(parts)
        + "."
    )


def _split_y_error(lam: float) -> tuple[float, float]:
    """Largest error |f − f_ref| / max|f_ref| of the reference path's Y mobility functions
    against direct exact solves on the hard band, split by where the points lie (ξ ≥ ξ_lo:
    table or series, ξ < ξ_lo: near-contact form); NaN where the band has no such point."""
    ref = _reference(lam)[Y_ROWS]
    err = (
        np.abs(_matrix(lam, HARD_BAND)[Y_ROWS] - ref) / np.abs(ref).max(axis=1, keepdims=True)
    ).max(axis=0)
    below = HARD_BAND - 2.0 < transverse_table(lam).xi_lo
    return tuple(float(err[m].max()) if m.any() else math.nan for m in (~below, below))


# ---------------------------------------------------------------- exact transverse solution
@dataclasses.dataclass(frozen=True)
class ExactRun:
    """One direct solve of the transverse problems and its checks (all relative to max|M|
    or to the largest singularity strength)."""

    lam: float
    xi: float
    terms: tuple[int, int]  # Legendre orders on sphere 1, sphere 2
    seconds: float
    convergence: float  # |M(N) − M(1.5N)|
    asymmetry: float  # |M − Mᵀ|
    stokeslet: float  # pressure vs velocity Stokeslet
    rotlet: float  # u_x vs u_z rotlet


def _identity_residual(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(a).max())


@cache
def exact_runs() -> tuple[ExactRun, ...]:
    """The exact transverse solution at every (λ, ξ) of the study (computed once)."""
    runs = []
    for lam in STUDY_LAMS:
        for xi in EXACT_GAPS + ((EXACT_GAP_EQUAL,) if lam == 1.0 else ()):
            n = TransverseGeometry.of(lam, xi).terms()
            best = math.inf
            for _ in range(2):
                start = time.perf_counter()
                m = transverse_resistance_matrix(lam, xi)
                best = min(best, time.perf_counter() - start)
            scale = np.abs(m).max()
            finer = transverse_resistance_matrix(lam, xi, tuple(int(1.5 * k) for k in n))
            ff = far_field(lam, xi)
            runs.append(
                ExactRun(
                    lam,
                    xi,
                    n,
                    best,
                    float(np.abs(m - finer).max() / scale),
                    float(np.abs(m - m.T).max() / scale),
                    _identity_residual(ff.stokeslet_p, ff.stokeslet_u),
                    _identity_residual(ff.rotlet_u0, ff.rotlet_w),
                )
            )
    return tuple(runs)


def _off_node_gaps(xi_lo: float) -> np.ndarray:
    """OFF_NODES gaps midway (in the Chebyshev angle) between the table's nodes."""
    j = np.unique(np.round(np.linspace(1, NODES - 1, OFF_NODES)))
    lo, hi = math.log(xi_lo), math.log(XI_TOP)
    return np.exp(lo + (hi - lo) * (np.cos(np.pi * j / NODES) + 1.0) / 2.0)


def _y_error(values: dict[str, np.ndarray], exact: list[dict[str, float]]) -> tuple[float, str]:
    """Largest pointwise relative error over the ten Y functions, and which one."""
    worst = {
        name: max(
            abs(v - e[name]) / abs(e[name])
            for v, e in zip(np.atleast_1d(values[name]), exact, strict=True)
        )
        for name in TRANSVERSE_NAMES
    }
    name = max(worst, key=worst.get)
    return float(worst[name]), name


def _resistance_y(
    lam: float, xi: np.ndarray, exact_transverse: bool = True
) -> dict[str, np.ndarray]:
    r = resistance_functions(lam, 2.0 + xi, exact_transverse=exact_transverse)
    return {name: getattr(r, name) for name in TRANSVERSE_NAMES}


def _exact_reading(runs: tuple[ExactRun, ...]) -> str:
    """One paragraph summarising :func:`exact_runs` (worst check per group, cost per order)."""

    def worst(select) -> float:
        return max(
            max(r.convergence, r.asymmetry, r.stokeslet, r.rotlet) for r in runs if select(r)
        )

    middle = worst(lambda r: r.xi == 1e-4 and 0.1 <= r.lam <= 10)
    extreme = worst(lambda r: r.xi == 1e-4 and not 0.1 <= r.lam <= 10)
    per_order = np.median([r.seconds / sum(r.terms) for r in runs if sum(r.terms) >= 1000])
    return (
        f"Reading.  Worst of the four checks: {worst(lambda r: r.xi >= 1e-3):.1e} for "
        f"ξ ≥ 1e-3 (all λ); at ξ = 1e-4 {middle:.1e} for 0.1 ≤ λ ≤ 10 and {extreme:.1e} "
        f"at λ = 0.01, 100; at ξ = 1e-5 (λ = 1) "
        f"{worst(lambda r: r.xi == EXACT_GAP_EQUAL):.1e}.  The cost: "
        f"median {per_order * 1e6:.0f} µs per order of N1 + N2 (≥ 1000; roughly "
        "linear), and N_b grows like 1/τ_b, τ1 ≈ √(ξλ), τ2 ≈ √(ξ/λ) near contact."
    )


def exact_transverse_study() -> list[str]:
    base = baseline()
    lines = [
        "### Exact transverse solution: terms, accuracy, time",
        "",
        "The Y^A, Y^B, Y^C problems solved in bispherical coordinates "
        f"(`model/bispherical_transverse.py`) with N_b = {TERMS_FACTOR:g}/τ_b + "
        f"{TERMS_MIN} Legendre orders per family on sphere b (τ_b its bispherical "
        "coordinate; the table gives N1, N2).  Per (λ, ξ): the time of one solve (best "
        "of 2; ratio to the polyval baseline of the speed table); convergence "
        "|M(N) − M(1.5N)| / max|M| (both N_b × 1.5) of the 4×4 force/torque matrix; "
        "its asymmetry |M − Mᵀ| / max|M| (reciprocity, "
        "not imposed); and the two far-field identities, the Stokeslet read from the "
        "pressure against the one read from the velocity, and the rotlet read from u_x "
        "against the one read from u_z (each relative to its largest entry).",
        "",
        "| λ | ξ | N1, N2 | time (s) | ratio | convergence | asymmetry | "
        "Stokeslet p ↔ u | rotlet u_x ↔ u_z |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in exact_runs():
        lines.append(
            f"| {r.lam:g} | {r.xi:g} | {r.terms[0]}, {r.terms[1]} | {r.seconds:.3f} | "
            f"{r.seconds / base:.3g} | {r.convergence:.1e} | {r.asymmetry:.1e} | "
            f"{r.stokeslet:.1e} | {r.rotlet:.1e} |"
        )
    lines += ["", _exact_reading(exact_runs())]
    lines += [
        "",
        f"Per-λ table (`model/hydrodynamics/transverse.py`): the exact solution at "
        f"{NODES} Chebyshev nodes in ln ξ on [ξ_lo, {XI_TOP:g}]; build time (one cold "
        "build, no cache), and the interpolation error at "
        f"{OFF_NODES} points midway between nodes against direct solves (largest "
        "relative error over the ten Y functions).",
        "",
        "| λ | ξ_lo | build (s) | ratio | interpolation error (worst function) |",
        "|---|---|---|---|---|",
    ]
    for lam in PLOT_LAMS:
        start = time.perf_counter()
        table = transverse_table.__wrapped__(lam)
        build = time.perf_counter() - start
        cell = "—"
        if lam <= 1.0:  # λ = 10 mirrors λ = 0.1
            gaps = _off_node_gaps(table.xi_lo)
            err, name = _y_error(table.values(gaps), [_direct(lam, float(x)) for x in gaps])
            cell = f"{err:.1e} ({name})"
        lines.append(f"| {lam:g} | {table.xi_lo:.3g} | {build:.2f} | {build / base:.3g} | {cell} |")
    lines += [
        "",
        "Near-contact form below ξ_lo (`near_contact_forms`: the lubrication "
        f"amplitudes with the constant, linear and ξ^k ln ξ⁻¹, ξ^k terms to k = "
        f"{FORM_ORDER} fitted to the table on [ξ_lo, {FORM_WINDOW:g}ξ_lo]) against "
        "direct exact solves at ξ_lo/10 and, where that solve is predicted to take < "
        f"{FORM_CHECK_BUDGET:g} s, ξ_lo/100; largest relative error over the ten Y "
        "resistance functions.  The last column is the series-only path "
        "(`exact_transverse=False`) at the same gaps, for comparison.",
        "",
        "| λ | ξ_lo | ξ | N1 + N2 | solve (s) | form error (worst) | series-only error |",
        "|---|---|---|---|---|---|---|",
    ]
    for lam in STUDY_LAMS:
        xi_lo = transverse_table(lam).xi_lo
        per_term = 0.0  # seconds per Legendre order (N1 + N2), from the ξ_lo/10 solve
        for xi in (xi_lo / 10, xi_lo / 100):
            n = sum(TransverseGeometry.of(lam, xi).terms())
            if per_term * n > FORM_CHECK_BUDGET:
                lines.append(
                    f"| {lam:g} | {xi_lo:.3g} | {xi:.3g} | {n} | skipped (predicted "
                    f"{per_term * n:.1f} s) | — | — |"
                )
                continue
            start = time.perf_counter()
            exact = [_direct.__wrapped__(lam, xi)]  # uncached: timed
            seconds = time.perf_counter() - start
            per_term = seconds / n
            err, name = _y_error(_resistance_y(lam, np.array([xi])), exact)
            old, old_name = _y_error(_resistance_y(lam, np.array([xi]), False), exact)
            lines.append(
                f"| {lam:g} | {xi_lo:.3g} | {xi:.3g} | {n} | {seconds:.2f} | "
                f"{err:.1e} ({name}) | {old:.1e} ({old_name}) |"
            )
    lines += [""]
    return lines


def _best(stmt, number: int) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=5)) / number


S_MANY = np.linspace(2.0001, 6.0, 10_000)
POLY = np.linspace(-1.0, 1.0, 19)


@cache
def baseline() -> float:
    """numpy polyval of degree 18 at 10⁴ points: the unit of every time ratio here."""
    return _best(lambda: np.polyval(POLY, S_MANY), 200)


_SINGLE_THREAD_PROBE = """
import timeit, numpy as np
from sedtrack.model.hydrodynamics.fast import build_fast_mobility
s = np.linspace(2.0001, 6.0, 10_000)
poly = np.linspace(-1.0, 1.0, 19)
fm = build_fast_mobility(1.0)
best = lambda f, n: min(timeit.repeat(f, number=n, repeat=5)) / n
print(best(lambda: np.polyval(poly, s), 200), best(lambda: fm.values(s), 20))
"""


def _single_thread_many() -> tuple[float, float]:
    """(baseline, 10⁴-point fast evaluation) in a fresh process with one BLAS thread."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", _SINGLE_THREAD_PROBE],
        env=env,
        check=True,
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    base, many = (float(v) for v in out.stdout.split())
    return base, many


def _cold_build(lam: float):
    """Best of 3 cold builds of the fast interpolants, and of their two expensive parts
    (the recurrences, the transverse table), each from empty caches."""
    build = recurrences = table = math.inf
    fm = None
    for _ in range(3):  # best of 3: single wall times on a shared machine are noisy
        clear_caches()
        transverse_table.cache_clear()
        start = time.perf_counter()
        fm = build_fast_mobility(lam)
        build = min(build, time.perf_counter() - start)
        clear_caches()
        start = time.perf_counter()
        twin_multipole_coefficients(lam)
        recurrences = min(recurrences, time.perf_counter() - start)
        start = time.perf_counter()
        transverse_table.__wrapped__(lam)
        table = min(table, time.perf_counter() - start)
    return fm, build, recurrences, table


def speed_study() -> list[str]:
    """Fast and reference path timings; run last, since the cold builds empty the caches."""
    base = baseline()
    fm, build1, rec1, table1 = _cold_build(1.0)
    _, build01, rec01, table01 = _cold_build(0.1)
    one_s, many = 10e-6, 5e-3
    rows = [
        ("baseline: numpy polyval, degree 18, 10⁴ points", base, None),
        (
            "fast: all 17 at one s, `FastMobility.scalar` (array out)",
            _best(lambda: fm.scalar(2.05), 2000),
            one_s,
        ),
        (
            "fast: all 17 at one s, `FastMobility(s)` (dataclass out)",
            _best(lambda: fm(2.05), 2000),
            one_s,
        ),
        ("fast: all 17 at 10⁴ values of s", _best(lambda: fm.values(S_MANY), 20), many),
        (
            "fast: build the interpolants for λ = 1 (incl. recurrences, transverse table)",
            build1,
            1.0,
        ),
        ("  of which the twin-multipole recurrences", rec1, None),
        (f"  of which the transverse table ({table1 / build1:.0%} of the build)", table1, None),
        (
            "fast: build the interpolants for λ = 0.1 (incl. recurrences, transverse table)",
            build01,
            1.0,
        ),
        ("  of which the twin-multipole recurrences", rec01, None),
        (f"  of which the transverse table ({table01 / build01:.0%} of the build)", table01, None),
        (
            "reference: all 17 at one s (caches warm)",
            _best(lambda: mobility_functions(1.0, 2.05), 20),
            None,
        ),
        (
            "reference: all 17 at 10⁴ values of s",
            _best(lambda: mobility_functions(1.0, S_MANY), 2),
            None,
        ),
    ]
    lines = [
        "### Fast path and reference path: time",
        "",
        "Best of 5 repeats (builds: best of 3, each from empty caches); ratios to the "
        "baseline measured in the same run.  Issue targets: one s ≤ 10 µs, 10⁴ values "
        "≤ 5 ms, one λ ≤ 1 s.",
        "",
        "| operation | time | ratio to baseline | issue target |",
        "|---|---|---|---|",
    ]
    for label, t, target in rows:
        verdict = (
            "—"
            if target is None
            else (f"≤ {target * 1e6:,.0f} µs: {'met' if t <= target else 'not met'}")
        )
        lines.append(f"| {label} | {t * 1e6:,.1f} µs | {t / base:.3g} | {verdict} |")
    st_base, st_many = _single_thread_many()
    lines += [
        f"| cross-check: fast, 10⁴ values, one BLAS thread (own process; its baseline "
        f"{st_base * 1e6:,.1f} µs) | {st_many * 1e6:,.1f} µs | {st_many / st_base:.3g} | "
        "— |",
        "",
        "The fast evaluation uses no BLAS threads (blocked power tables), so the "
        "one-thread row only cross-checks the ratio in a fresh process.  The build "
        f"for one λ now includes the exact transverse table ({NODES} direct solves), whose "
        "cost grows as ξ_lo falls (λ away from 1).",
        "",
    ]
    return lines


def accuracy_section() -> str:
    lines = [
        "## Two-sphere hydrodynamics: series terms, accuracy and time",
        "",
        f"Generated by `python -m tests.benchmarks.hydrodynamics_report` on {machine()}.  "
        "Do not edit.",
        "",
        "Reference path, per function and gap ξ = s − 2.  X^A: Jeffrey & Onishi (1984) "
        "twin-multipole resistance series to power K of 2/s, with the near-contact "
        "singularities (ξ⁻¹, ln ξ⁻¹, ξ ln ξ⁻¹) subtracted term by term and, below "
        "ξ = 22.5/K, the remainder from its near-contact expansion matched to the "
        "converged sum; lubrication forms below ξ = 1e-6.  X^C: the exact bispherical "
        "solution (Jeffery 1915) for s < 4, lubrication forms below ξ = 1e-6.  Y^A, "
        f"Y^B, Y^C: the series for ξ ≥ {XI_TOP:g}; on [ξ_lo, {XI_TOP:g}) a per-λ "
        f"Chebyshev table ({NODES} nodes in ln ξ) of the exact bispherical transverse "
        "solution (`model/bispherical_transverse.py`, `model/hydrodynamics/"
        f"transverse.py`), ξ_lo = {FLOOR_SCALE:g} ε (ε the smaller radius in units of "
        f"(a1 + a2)/2), raised by the {MAX_TERMS}-order cap at λ = 0.01, 100; below "
        "ξ_lo a "
        f"near-contact form fitted to the table (to ξ^{FORM_ORDER} terms).  All inverted "
        "to mobilities.  Fast path: per-λ Chebyshev interpolants in ln ξ and 2/s of the "
        "reference path.",
        "",
    ]
    lines += terms_study()
    lines += exact_transverse_study()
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
        xi_lo = transverse_table(lam).xi_lo
        fig, axes = plt.subplots(4, 5, figsize=(16, 12), sharex=True)
        for ax, (name, v) in zip(axes.ravel(), series, strict=False):
            pos = np.where(v > 0, v, np.nan)
            neg = np.where(v < 0, -v, np.nan)
            ax.loglog(xi, pos, "C0-", label="> 0")
            ax.loglog(xi, neg, "C3--", label="< 0 (|f|)")
            ax.axvline(XI_LUBRICATION, color="0.7", lw=0.8)
            for edge in (xi_lo, XI_TOP):
                ax.axvline(edge, color="0.7", lw=0.8, ls=":")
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
#: Pairs of the exchange relations (J&O 1.9), as in tests/hydrodynamics/test_mobility.py.
EXCHANGE_PAIRS = (
    ("x22a", "x11a", 1),
    ("y22a", "y11a", 1),
    ("x22c", "x11c", 1),
    ("y22c", "y11c", 1),
    ("y22b", "y11b", -1),
    ("y21b", "y12b", -1),
    ("x12a", "x12a", 1),
    ("y12a", "y12a", 1),
    ("x12c", "x12c", 1),
    ("y12c", "y12c", 1),
)


def _exchange_rows() -> list[tuple[str, str, str, str]]:
    """Worst |f(λ) − ±f(1/λ)| per family (X, Y) and region, as the test splits them."""
    s = 2.0 + np.geomspace(1e-5, 10.0, 12)
    worst = {}
    for lam in (0.01, 0.1, 0.5, 10.0, 100.0):
        a, b = mobility_functions(lam, s), mobility_functions(1.0 / lam, s)
        near = {
            "x": s - 2.0 < MATCH_WINDOW[0] / DEFAULT_TERMS,
            "y": s - 2.0 < transverse_table(lam).xi_lo,
        }
        for mine, theirs, sign in EXCHANGE_PAIRS:
            fam = mine[0]
            d = np.abs(getattr(a, mine) - sign * getattr(b, theirs))
            extreme = fam == "y" and not 0.1 <= lam <= 10
            for region, mask in (("away", ~near[fam]), ("near", near[fam])):
                key = (fam, region, extreme if region == "near" else False)
                if mask.any():
                    worst[key] = max(worst.get(key, 0.0), float(d[mask].max()))
    labels = {
        ("x", "away", False): ("X, ξ ≥ 22.5/K", "rtol 1e-9, atol 1e-12"),
        ("x", "near", False): ("X, ξ < 22.5/K (matched expansion)", "rtol 1e-9, atol 1e-9"),
        ("y", "away", False): ("Y, ξ ≥ ξ_lo (table, series)", "rtol 1e-9, atol 1e-10"),
        ("y", "near", False): ("Y, ξ < ξ_lo, 0.1 ≤ λ ≤ 10 (fitted form)", "rtol 1e-9, atol 5e-9"),
        ("y", "near", True): ("Y, ξ < ξ_lo, λ = 0.01, 100 (fitted form)", "rtol 1e-9, atol 1e-7"),
    }
    return [
        (
            f"exchange relations λ ↔ 1/λ, λ ∈ {{0.01, 0.1, 0.5, 10, 100}}, {label}",
            "identity (separate runs)",
            f"{worst[key]:.1e} (abs)",
            tol,
        )
        for key, (label, tol) in labels.items()
        if key in worst
    ]


def _transverse_rows() -> list[tuple[str, str, str, str]]:
    """The exact transverse solution against the converged series, its reciprocity (at
    the test's points, from :func:`exact_runs`), its table and its near-contact form."""
    worst = 0.0
    for lam in PLOT_LAMS:
        xi = np.array([0.5, 1.0, 2.0])
        series = _resistance_y(lam, xi, exact_transverse=False)
        exact = transverse_exact(lam, xi)
        worst = max(
            worst, max(float(np.max(np.abs(exact[k] / series[k] - 1))) for k in TRANSVERSE_NAMES)
        )
    runs = {(r.lam, r.xi): r.asymmetry for r in exact_runs()}
    rows = [
        (
            "transverse exact vs series, s ∈ {2.5, 3, 4}, λ = 0.1, 1, 10 (ten Y functions)",
            "twin-multipole series (converged to round-off there)",
            f"{worst:.1e}",
            "1e-12",
        )
    ]
    for label, points, tol in (
        (
            "ξ = 1e-3 (λ = 0.1, 1, 10), 1e-2 (λ = 0.01)",
            ((0.1, 1e-3), (1.0, 1e-3), (10.0, 1e-3), (0.01, 1e-2)),
            "1e-12 (λ = 1), 1e-11",
        ),
        ("ξ = 1e-4 (λ = 0.1, 1)", ((0.1, 1e-4), (1.0, 1e-4)), "2e-9 (λ = 0.1), 2e-11"),
    ):
        rows.append(
            (
                f"reciprocity of the exact transverse matrix, {label}",
                "|M − Mᵀ| / max|M| (not imposed)",
                ", ".join(f"{runs[p]:.1e}" for p in points),
                tol,
            )
        )
    table_err = 0.0
    for lam in (0.1, 1.0):
        table = transverse_table(lam)
        gaps = _off_node_gaps(table.xi_lo)
        table_err = max(
            table_err, _y_error(table.values(gaps), [_direct(lam, float(x)) for x in gaps])[0]
        )
    rows.append(
        (
            f"transverse table vs direct solves, {OFF_NODES} off-node gaps, λ = 0.1, 1",
            "exact transverse solution",
            f"{table_err:.1e}",
            "1e-10",
        )
    )
    for lams, divisor, tol in (
        ((1.0,), 10, "1e-10"),
        ((1.0,), 100, "1e-10"),
        ((0.1, 10.0), 10, "5e-9"),
    ):
        err = 0.0
        for lam in lams:
            xi = transverse_table(lam).xi_lo / divisor
            err = max(err, _y_error(_resistance_y(lam, np.array([xi])), [_direct(lam, xi)])[0])
        rows.append(
            (
                f"Y near-contact form at ξ_lo/{divisor}, λ = "
                + ", ".join(f"{lam:g}" for lam in lams),
                "exact transverse solution",
                f"{err:.1e}",
                tol,
            )
        )
    return rows


def validation_rows() -> list[tuple[str, str, str, str]]:
    from scipy.special import zeta

    rows = []
    s_far = np.linspace(2.01, 10.0, 40)
    s_near = 2.0 + np.geomspace(1e-4, 1e-2, 20)
    for label, s, tol in (("[2.01, 10]", s_far, "1e-5"), ("[2.0001, 2.01]", s_near, "1e-4")):
        m = mobility_functions(1.0, s)
        err = np.max(np.abs((m.x11a + m.x12a) * stimson_jeffery.drag_factor(s) - 1))
        rows.append(
            (
                f"x11a + x12a, λ = 1, s ∈ {label}",
                "Stimson & Jeffery 1926 (exact)",
                f"{err:.1e}",
                tol,
            )
        )
    xi = np.geomspace(1e-4, 8.0, 30)
    m = mobility_functions(1.0, 2.0 + xi)
    err = np.max(np.abs((m.x11a - m.x12a) / approaching_spheres.relative_mobility(xi) - 1))
    rows.append(
        (
            "L = x11a − x12a, λ = 1, ξ ∈ [1e-4, 8]",
            "Brenner/Maude 1961 approach (exact)",
            f"{err:.1e}",
            "3e-11",
        )
    )
    rows += _transverse_rows()
    for lam in (0.1, 1.0, 10.0):
        forms = near_contact_forms(lam)
        x11 = lam**3 / (1 + lam) ** 3 * zeta(3, lam / (1 + lam))
        rows.append(
            (
                f"X11C at contact, λ = {lam:g}",
                "λ³ζ(3, λ/(1+λ))/(1+λ)³ (J&O 1984)",
                f"{abs(forms['X11C'].constant - x11):.1e} (abs)",
                "1e-6" if lam == 1 else "5e-4",
            )
        )
    gap = np.array([1e-4, 1e-3, 1e-2, 0.1, 1.0, 3.0])
    lams = (12.5, 25.0, 50.0)
    v = [resistance_functions(lam, 2.0 + 2.0 * gap / (1.0 + lam)) for lam in lams]
    lim = (8 * v[2].X11A - 6 * v[1].X11A + v[0].X11A) / 3
    err = np.max(np.abs(lim / sphere_plane.normal_drag_factor(gap) - 1))
    rows.append(
        (
            "X11A, λ → ∞ (Richardson from λ = 12.5, 25, 50), δ/a ∈ [1e-4, 3]",
            "Brenner 1961 sphere–plane (exact)",
            f"{err:.1e}",
            "5e-4",
        )
    )

    def tr(r):
        return 48 * r.Y11C / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)

    def rot(r):
        return 48 * r.Y11A / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)

    near = np.array([1e-4, 1e-3])
    v = [resistance_functions(lam, 2.0 + 2.0 * near / (1.0 + lam)) for lam in lams]
    wall = sphere_plane.near_wall_mobility(near)
    for label, fn, ref, tol in (
        ("translation (Y^A, Y^B, Y^C)", tr, wall.translation, "1e-3"),
        ("rotation (Y^A, Y^B, Y^C)", rot, wall.rotation, "1e-2"),
    ):
        lim = (8 * fn(v[2]) - 6 * fn(v[1]) + fn(v[0])) / 3
        rows.append(
            (
                f"sphere 1 near a wall, {label}, δ/a = 1e-4, 1e-3",
                "Goldman–Cox–Brenner 1967",
                f"{np.max(np.abs(lim / ref - 1)):.1e}",
                tol,
            )
        )
    rows += _exchange_rows()
    worst_touch, min_eig = 0.0, math.inf
    for lam in (0.01, 0.1, 1.0, 10.0, 100.0):
        m = mobility_functions(lam, 2.0 + 1e-9)
        worst_touch = max(
            worst_touch,
            abs(m.x11a - 2 * m.x12a / (1 + lam)) / m.x11a,
            abs(m.x11a - m.x22a / lam) / m.x11a,
        )
    rows.append(
        (
            "touching identity x11a = 2x12a/(1+λ) = x22a/λ at ξ = 1e-9",
            "rigid-body limit",
            f"{worst_touch:.1e}",
            "1e-5",
        )
    )
    s = 2.0 + np.concatenate([np.geomspace(1e-8, 1e-1, 15), [0.5, 2.0, 10.0, 100.0]])
    for lam in (0.01, 0.1, 1.0, 10.0, 100.0):
        f = mobility_functions(lam, s)
        for i in range(s.size):
            fi = type(f)(**{k: np.asarray(getattr(f, k))[i] for k in MOBILITY_NAMES})
            for block in pair_mobility_blocks(lam, fi):
                min_eig = min(min_eig, float(np.linalg.eigvalsh(block).min() / np.abs(block).max()))
    rows.append(
        (
            "pair mobility positive definite, λ ∈ [0.01, 100], ξ ≥ 1e-8",
            "smallest eigenvalue / largest entry",
            f"{min_eig:.1e}",
            "> 0",
        )
    )
    l1 = max(abs(near_contact_constants(1.0, g).L1 - 2) for g in (-0.5, 0.0, 0.5, 0.99))
    rows.append(("L1 = 2 at λ = 1, γ ∈ {−0.5, 0, 0.5, 0.99}", "eq. (2.16)", f"{l1:.1e}", "1e-12"))
    rows.append(
        (
            "M0 at λ = 1 (M at contact)",
            "Batchelor 1976: H(0) ≈ 0.401",
            f"{near_contact_constants(1.0, 0.0).M0:.4f}",
            "—",
        )
    )
    return rows


def near_contact_table() -> list[str]:
    lines = [
        "| λ | γ | L1 | M0 | M1 | M2 | e1 | e2 | L/(L1ξ) − 1 at ξ = 1e-4, 1e-3, 1e-2, "
        "5e-2 | M/M₍₂.₁₇₎ − 1 at the same ξ |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    xi = np.array([1e-4, 1e-3, 1e-2, 5e-2])
    for lam, gamma in ((1.0, 0.0), (1.0, 0.5), (0.5, 1.0), (2.0, 0.2), (0.1, 1.0), (10.0, 0.005)):
        c = near_contact_constants(lam, gamma)
        big_l, big_m = relative_mobility(lam, gamma, 2.0 + xi)
        el = ", ".join(f"{v:+.2e}" for v in big_l / c.L(xi) - 1)
        em = ", ".join(f"{v:+.2e}" for v in big_m / c.M(xi) - 1)
        lines.append(
            f"| {lam:g} | {gamma:g} | {c.L1:.6g} | {c.M0:.6g} | {c.M1:.6g} | "
            f"{c.M2:.6g} | {c.e1:.6g} | {c.e2:.6g} | {el} | {em} |"
        )
    return lines


# ---------------------------------------------------------------- hand-over bands
def _mobility_rows(rows: np.ndarray):
    """s → the mobility functions ``rows`` of the reference path (functions × points)."""
    return lambda lam, s: _matrix(lam, s)[rows]


def _transverse_resistance(lam: float, s: np.ndarray) -> np.ndarray:
    """s → the ten Y resistance functions of the reference path (functions × points)."""
    r = resistance_functions(lam, s)
    return np.array([getattr(r, name) for name in TRANSVERSE_NAMES])


def _switch_jump(lam: float, xi0: float, values) -> tuple[float, float]:
    """Value and slope jump of the reference path where it switches at ξ0.

    Each side is the quadratic through three points at ξ0 ± (1, 2, 3)·h, h = SWITCH_STEP·ξ0
    (the actual gaps s − 2 are used, so rounding of s does not bias the stencil), taken to
    ξ0.  Returns the largest |Δf| / |f| and ξ0 |Δ df/dξ| / |f| over the functions that
    ``values(lam, s)`` returns (functions × points).
    """
    offsets = SWITCH_STEP * xi0 * np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
    xi = (2.0 + xi0 + offsets) - 2.0
    v = values(lam, 2.0 + xi).T
    scale = SWITCH_STEP * xi0
    sides = []
    for part in (slice(0, 3), slice(3, 6)):
        c = np.polyfit((xi[part] - xi0) / scale, v[part], 2)
        sides.append((c[2], c[1] / scale))
    (below, slope_below), (above, slope_above) = sides
    size = np.abs(above)
    return (
        float(np.max(np.abs(above - below) / size)),
        float(np.max(xi0 * np.abs(slope_above - slope_below) / size)),
    )


def _jump_cells(lam: float, xi0: float, values) -> tuple[str, str]:
    """ "jump (floor)" for the agreement and the slope: at ξ0 and at 3ξ0 (no switch)."""
    at, floor = _switch_jump(lam, xi0, values), _switch_jump(lam, 3.0 * xi0, values)
    return tuple(f"{a:.1e} ({b:.0e})" for a, b in zip(at, floor, strict=True))


def _fast_error(lam: float, fm, s: np.ndarray) -> float:
    """Largest relative error of the fast path against the reference at ``s`` (entries
    ≥ 1e-6 in size: the far-field tails of y11b, y22b have absolute accuracy only)."""
    ref = _matrix(lam, s)
    big = np.abs(ref) >= 1e-6
    return float(np.max(np.abs(fm.values(s) - ref)[big] / np.abs(ref)[big]))


def hand_over_rows() -> list[str]:
    lines = [
        "Each switch measured by one-sided quadratics through three points at "
        f"ξ0 ± (1, 2, 3)·{SWITCH_STEP:g} ξ0 taken to ξ0: agreement max |Δf| / |f|, slope "
        "jump max ξ0 |Δ df/dξ| / |f| (the jump of d f/d ln ξ relative to f), over the "
        "mobility functions the switch affects and, for the Y switches, also over the "
        "ten Y resistance functions (what `test_transverse_exact.py` bounds: 1e-10 and "
        "1e-7 with its own stencil).  In brackets: the same measure at 3ξ0, where "
        "nothing switches (the stencil's floor: round-off of the values over h).",
        "",
        "| hand-over | where | agreement (floor) | slope jump (floor) |",
        "|---|---|---|---|",
    ]
    for lam in PLOT_LAMS:
        cells = _jump_cells(lam, XI_LUBRICATION, _mobility_rows(~Y_ROWS))
        lines.append(
            f"| X lubrication forms ↔ series / exact X^C, λ = {lam:g} | ξ = "
            f"{XI_LUBRICATION:g} | {cells[0]} | {cells[1]} |"
        )
    for label, where in (
        ("Y exact transverse table ↔ series", lambda lam: XI_TOP),
        ("Y near-contact form ↔ exact transverse table", lambda lam: transverse_table(lam).xi_lo),
    ):
        for lam in PLOT_LAMS:
            xi0 = where(lam)
            mob = _jump_cells(lam, xi0, _mobility_rows(Y_ROWS))
            res = _jump_cells(lam, xi0, _transverse_resistance)
            lines.append(
                f"| {label}, λ = {lam:g} | ξ = {xi0:.3g} | mobility {mob[0]}, "
                f"resistance {res[0]} | mobility {mob[1]}, resistance {res[1]} |"
            )
    lines.append(
        "| plain ↔ singular-subtracted series sum | s = 4 | ≤ 1e-12 (test) | both exact: smooth |"
    )
    for lam in PLOT_LAMS:
        value, slope = _matched_hand_over(lam)
        lines.append(
            f"| X^A matched near-contact expansion ↔ truncated remainder sum, "
            f"λ = {lam:g} | ξ = 22.5/K = {MATCH_WINDOW[0] / DEFAULT_TERMS:g} (fit on "
            f"[ξ, 2ξ]) | {value:.1e} of the remainder | {slope:.1e} · remainder/ξ |"
        )
    for lam in PLOT_LAMS:
        fm = build_fast_mobility(lam)
        edges = np.concatenate([2.0 + np.exp(fm.t_edges[1:-1]), 2.0 / fm.x_edges[1:]])
        s = np.concatenate([edges * (1 - 1e-12), edges * (1 + 1e-12)])
        lines.append(
            f"| fast interpolant panels ↔ each other, λ = {lam:g} | "
            f"{edges.size} panel edges | {_fast_error(lam, fm, s):.1e} vs reference | "
            "continuous to the same order |"
        )
        xi_lo = transverse_table(lam).xi_lo
        around = 2.0 + np.concatenate(
            [np.geomspace(xi_lo / 2, 2 * xi_lo, 41), np.geomspace(XI_TOP / 2, 2 * XI_TOP, 41)]
        )
        lines.append(
            f"| fast path across the Y switches, λ = {lam:g} | ξ ∈ [ξ_lo/2, 2ξ_lo] ∪ "
            f"[{XI_TOP / 2:g}, {2 * XI_TOP:g}], 82 points | "
            f"{_fast_error(lam, fm, around):.1e} vs reference | — |"
        )
    lines += [
        "",
        "The matched expansion is now used by the X^A functions only (the Y "
        "functions take the exact transverse solution below ξ = 0.1), so its rows "
        "run over the X^A series.",
    ]
    return lines


def _matched_hand_over(lam: float) -> tuple[float, float]:
    """Largest misfit of the matched expansion on its window, and its slope jump at ξ_m,
    over the X^A series (relative to the remainder's size on the window)."""
    from sedtrack.model.hydrodynamics.resistance import _table
    from sedtrack.model.hydrodynamics.series import (
        power_sum,
        remainder_coefficients,
        remainder_expansion,
    )

    coeffs = twin_multipole_coefficients(lam)
    xi_m = MATCH_WINDOW[0] / coeffs.terms
    window = np.geomspace(xi_m, 2.0 * xi_m, 57)
    around = xi_m * (1.0 + 1e-6 * np.array([-1.0, 1.0]))
    worst_value = worst_slope = 0.0
    for name, (_, family, at_inv, parity, amps) in _table(lam).items():
        if not (name.startswith("X") and name.endswith("A")):
            continue
        c = getattr(coeffs, family).inv if at_inv else getattr(coeffs, family).lam
        expansion = remainder_expansion(c, parity, amps)
        r = remainder_coefficients(c, parity, amps)
        summed = power_sum(r, 2.0 / (2.0 + window))
        scale = np.max(np.abs(summed))
        worst_value = max(
            worst_value, float(np.max(np.abs(expansion.value(window) - summed)) / scale)
        )
        jump = np.diff(expansion.value(around) - power_sum(r, 2.0 / (2.0 + around)))[0]
        worst_slope = max(worst_slope, abs(jump) / (2e-6 * xi_m) * xi_m / scale)
    return worst_value, worst_slope


def validation_report(reports: Path) -> str:
    pngs = plot_functions(reports / "hydrodynamics")
    lines = [
        "# Two-sphere hydrodynamics (issue 2)",
        "",
        f"Generated by `python -m tests.benchmarks.hydrodynamics_report` on {machine()}.  "
        "Do not edit.  Costs and convergence: `reports/accuracy/hydrodynamics.md`.",
        "",
        "## Functions",
        "",
        "The seventeen mobility functions of eqs. (2.2)–(2.5) (Jeffrey & Onishi "
        "normalisation) and L, M of (2.13)–(2.14) at γ = 0, against ξ = s − 2 on log "
        "axes.  Grey lines: solid at ξ = 1e-6, below which the X functions use their "
        "lubrication forms; dotted at ξ_lo and 0.1, between which the Y functions come "
        "from the exact transverse solution (series above, fitted near-contact form "
        "below).",
        "",
    ]
    lines += [f"![functions]({'hydrodynamics/' + p})" for p in pngs]
    lines += [
        "",
        "## Validation",
        "",
        "Measured now; the tolerance is the one asserted in `tests/hydrodynamics/` "
        '("—": not asserted by a test).',
        "",
        "| check | oracle | measured | tolerance |",
        "|---|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in validation_rows()]
    lines += [
        "",
        "## Near-contact constants of (2.16)–(2.17)",
        "",
        "Computed from the near-contact resistance forms (rank-one inverse for L1, an "
        "exact fit of the ℓ-rational form for M), and the error of the forms against "
        "the direct L, M.  For λ = 1 at ξ = 0.05, L/ξ is 21% below L1 (the issue's "
        '"about 13%" is the ln ξ term alone).',
        "",
    ]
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
    validation = validation_report(reports)  # first: the speed study empties the caches
    _write(reports / "accuracy" / "hydrodynamics.md", accuracy_section() + "\n")
    _write(reports / "hydrodynamics.md", validation)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
