"""The studies behind the theory's numerical constants, one table per constant.

``python -m tests.benchmarks.numerics_choices_report [reports]`` writes
``reports/numerics/choices.md``: for each constant of ``model/`` whose value was
chosen by a study (series window and order, the exact transverse solution's orders and
refinement steps, the transverse table's nodes and floor, the near-contact form's order,
the hand-over gap to the series, the Stimson & Jeffery term counts) and of the
ray-traced renderer's sub-pixel lattice, the error of the default and of its neighbours
against an independent reference.  Each constant's docstring names its section here.

A run takes a few minutes on two shared cores (direct transverse solves at λ = 0.1, 10
and the collocation oracle's dense solves dominate); nothing here is timed.
"""

from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from sedtrack.model import bispherical_transverse as bt
from sedtrack.model import stimson_jeffery
from sedtrack.model.hydrodynamics import resistance, series
from sedtrack.model.hydrodynamics import transverse as tv
from sedtrack.scenes import traced
from tests.benchmarks.hydrodynamics_report import (
    HARD_BAND,
    _axial_series_errors,
    _direct,
    _equal_sphere_errors,
    _resistance_y,
    _write,
    _y_error,
    machine,
)

OUT = Path("numerics") / "choices.md"
#: The gap and size ratio of the exact transverse solution's studies: the hardest point
#: the reference path's table solves for 0.1 ≤ λ ≤ 10.
HARD_LAM, HARD_XI = 0.1, 1e-4


@contextmanager
def patched(module, **values):
    """Set module constants for a study, clear the caches that hold results built from
    them, and restore both afterwards."""
    old = {k: getattr(module, k) for k in values}
    for k, v in values.items():
        setattr(module, k, v)
    _clear()
    try:
        yield
    finally:
        for k, v in old.items():
            setattr(module, k, v)
        _clear()


def _clear() -> None:
    resistance.clear_caches()
    tv.transverse_table.cache_clear()


def _header(first: str, columns: list[str]) -> list[str]:
    """A markdown table's header and rule."""
    return ["| " + " | ".join([first, *columns]) + " |", "|---|" + "---|" * len(columns)]


def _sci(x: float) -> str:
    return f"{x:.1e}"


def _matrix_error(m: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(m - ref).max() / np.abs(ref).max())


def _orders(factor: float, lam: float, xi: float) -> tuple[int, int]:
    geo = bt.TransverseGeometry.of(lam, xi)
    return (
        int(factor / float(geo.tau1)) + bt.TERMS_MIN,
        int(factor / float(geo.tau2)) + bt.TERMS_MIN,
    )


def transverse_orders() -> list[str]:
    """TERMS_FACTOR: the 4×4 matrix with N_b = F/τ_b + TERMS_MIN against F = 60."""
    ref = bt.transverse_resistance_matrix(HARD_LAM, HARD_XI, _orders(60.0, HARD_LAM, HARD_XI))
    lines = [
        "## Exact transverse solution: Legendre orders (`bispherical_transverse.TERMS_FACTOR`)",
        "",
        f"λ = {HARD_LAM:g}, ξ = {HARD_XI:g}: the 4×4 force/torque matrix with N_b = F/τ_b + "
        f"{bt.TERMS_MIN} orders on sphere b, against F = 60; largest difference relative to "
        f"the largest entry.  Default F = {bt.TERMS_FACTOR:g}.",
        "",
        "| F | N1, N2 | difference from F = 60 |",
        "|---|---|---|",
    ]
    for factor in (20.0, 26.0, 30.0, 32.0, 40.0):
        terms = _orders(factor, HARD_LAM, HARD_XI)
        m = bt.transverse_resistance_matrix(HARD_LAM, HARD_XI, terms)
        lines.append(f"| {factor:g} | {terms[0]}, {terms[1]} | {_sci(_matrix_error(m, ref))} |")
    return lines


def refinement_steps() -> list[str]:
    """REFINEMENT_STEPS: convergence N against 1.5N with 0…4 long-double refinement steps."""
    default = _orders(bt.TERMS_FACTOR, HARD_LAM, HARD_XI)
    finer = tuple(int(1.5 * n) for n in default)
    lines = [
        "## Exact transverse solution: refinement steps "
        "(`bispherical_transverse.REFINEMENT_STEPS`)",
        "",
        f"λ = {HARD_LAM:g}, ξ = {HARD_XI:g}: the matrix at the default orders {default} "
        f"against 1.5 times them, both solved with the same number of refinement steps "
        f"(residuals in long double, corrections from the double-precision factors); 0 "
        f"is the double-precision solve of the long-double system.  Default "
        f"{bt.REFINEMENT_STEPS}.",
        "",
        "| steps | N against 1.5N |",
        "|---|---|",
    ]
    for steps in range(5):
        with patched(bt, REFINEMENT_STEPS=steps):
            a = bt.transverse_resistance_matrix(HARD_LAM, HARD_XI, default)
            b = bt.transverse_resistance_matrix(HARD_LAM, HARD_XI, finer)
        lines.append(f"| {steps} | {_sci(_matrix_error(a, b))} |")
    return lines


def _midpoints(xi_lo: float, nodes: int, count: int = 8) -> np.ndarray:
    """``count`` gaps midway (in the Chebyshev angle) between a ``nodes``-point table's nodes."""
    j = np.unique(np.round(np.linspace(1, nodes - 1, count)))
    lo, hi = math.log(xi_lo), math.log(tv.XI_TOP)
    return np.exp(lo + (hi - lo) * (np.cos(np.pi * j / nodes) + 1.0) / 2.0)


def table_nodes() -> list[str]:
    """NODES: interpolation error of the per-λ table at its worst points, per node count."""
    counts = (16, 20, 24, 28)
    lams = (0.1, 1.0, 10.0)
    lines = [
        "## Transverse table: Chebyshev nodes (`hydrodynamics.transverse.NODES`)",
        "",
        "The per-λ table of the ten exact Y functions on [ξ_lo, 0.1] with n Chebyshev nodes "
        "in ln ξ, at 8 gaps midway between its own nodes (where interpolation errs most), "
        "against direct exact solves; largest relative error over the ten functions.  "
        f"Default {tv.NODES}.",
        "",
        *_header("nodes", [f"λ = {lam:g}" for lam in lams]),
    ]
    for n in counts:
        cells = []
        with patched(tv, NODES=n):
            for lam in lams:
                table = tv.transverse_table(lam)
                xi = _midpoints(table.xi_lo, n)
                err, name = _y_error(table.values(xi), [_direct(lam, float(x)) for x in xi])
                cells.append(f"{_sci(err)} ({name})")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return lines


def series_hand_over() -> list[str]:
    """XI_TOP: the series-only Y functions against direct exact solves around ξ = 0.1."""
    lams = (0.01, 0.1, 1.0, 10.0, 100.0)
    gaps = (0.05, 0.1, 0.2)
    lines = [
        "## Hand-over to the series (`hydrodynamics.transverse.XI_TOP`)",
        "",
        "The ten Y resistance functions from the twin-multipole series alone "
        "(`exact_transverse=False`, K = 450) against direct exact transverse solves; largest "
        f"relative error over the ten.  Above XI_TOP = {tv.XI_TOP:g} the reference path "
        "takes the series.",
        "",
        *_header("ξ", [f"λ = {lam:g}" for lam in lams]),
    ]
    for xi in gaps:
        cells = []
        for lam in lams:
            err, _ = _y_error(_resistance_y(lam, np.array([xi]), False), [_direct(lam, xi)])
            cells.append(_sci(err))
        lines.append(f"| {xi:g} | " + " | ".join(cells) + " |")
    return lines


def _form_error(lam: float, xi: float) -> float:
    forms = resistance.near_contact_forms(lam)
    exact = _direct(lam, xi)
    return max(
        abs(float(forms[n].at(np.array([xi]))[0]) / exact[n] - 1) for n in bt.TRANSVERSE_NAMES
    )


def form_order() -> list[str]:
    """FORM_ORDER: the Y near-contact form's error below ξ_lo per highest power fitted."""
    cases = [(1.0, 10.0), (1.0, 100.0), (0.1, 10.0), (10.0, 10.0)]
    lines = [
        "## Near-contact form of the Y functions: order (`hydrodynamics.resistance.FORM_ORDER`)",
        "",
        "The form h1/ξ + h2 ln ξ⁻¹ + A + h3 ξ ln ξ⁻¹ + Bξ + Σ_(k=2..order) "
        "(c_k ξ^k ln ξ⁻¹ + d_k ξ^k), fitted to the exact table on "
        f"[ξ_lo, {resistance.FORM_WINDOW:g} ξ_lo], "
        "against direct exact solves closer to contact; largest relative error over the ten "
        f"Y functions.  Default order {resistance.FORM_ORDER}.",
        "",
        *_header("order", [f"λ = {lam:g}, ξ_lo/{div:g}" for lam, div in cases]),
    ]
    for order in (1, 2, 3, 4):
        cells = []
        with patched(resistance, FORM_ORDER=order):
            for lam, div in cases:
                cells.append(_sci(_form_error(lam, tv.exact_floor(lam) / div)))
        lines.append(f"| {order} | " + " | ".join(cells) + " |")
    return lines


def floor_scale() -> list[str]:
    """FLOOR_SCALE: where the table stops and the fitted form takes over (λ = 1)."""
    gaps = (5e-4, 5e-5)
    lines = [
        "## Floor of the transverse table (`hydrodynamics.transverse.FLOOR_SCALE`)",
        "",
        "λ = 1: ξ_lo = scale · ε (ε the smaller radius in units of (a1 + a2)/2), the orders "
        "N1 + N2 the exact solution needs there (its cost is about proportional), and the "
        "error of the near-contact form fitted above ξ_lo at two fixed gaps below every "
        f"floor, against direct exact solves.  Default {tv.FLOOR_SCALE:g}.",
        "",
        *_header("scale", ["ξ_lo", "N1 + N2 at ξ_lo", *(f"form error at ξ = {x:g}" for x in gaps)]),
    ]
    for scale in (2e-3, 5e-3, 1e-2, 2e-2):
        with patched(tv, FLOOR_SCALE=scale):
            xi_lo = tv.exact_floor(1.0)
            orders = sum(bt.TransverseGeometry.of(1.0, xi_lo).terms())
            cells = [_sci(_form_error(1.0, x)) for x in gaps]
        lines.append(f"| {scale:g} | {xi_lo:.3g} | {orders} | " + " | ".join(cells) + " |")
    return lines


def _matched_errors() -> tuple[float, float, float, float]:
    """λ = 1 x11a ± x12a against the exact solutions, and X^C at λ = 0.1, 1 against the
    exact bispherical sum, all through the matched expansion, hard band, K = 450."""
    sj, ap = _equal_sphere_errors(450, True)
    xc01 = _axial_series_errors(0.1)[1]
    xc1 = _axial_series_errors(1.0)[1]
    return sj, ap, xc01, xc1


def matched_expansion() -> list[str]:
    """MATCH_WINDOW and EXPANSION_ORDER: the matched expansion against exact solutions."""
    head = [
        "| {} | λ=1 x11a + x12a (Stimson & Jeffery) | λ=1 x11a − x12a (approach) | "
        "X^C, λ = 0.1 (exact bispherical) | X^C, λ = 1 |",
        "|---|---|---|---|---|",
    ]
    lines = [
        "## Matched near-contact expansion "
        "(`hydrodynamics.series.MATCH_WINDOW`, `EXPANSION_ORDER`)",
        "",
        "The series' remainder below the window from the expansion fitted on it (K = 450), "
        "largest relative error over the hard band ξ = 1e-4 … 0.1 "
        f"({len(HARD_BAND)} points) against exact solutions: x11a ± x12a at λ = 1, and the "
        "X^C series run through the same expansion against the exact bispherical X^C "
        "(Jeffery 1915).  First the window ξ ∈ [lo, 2 lo]/K at the default order "
        f"{series.EXPANSION_ORDER}, then the order at the default window "
        f"{series.MATCH_WINDOW}.",
        "",
        head[0].format("window (units of 1/K)"),
        head[1],
    ]
    for lo in (12.0, 16.0, 22.5, 30.0, 40.0):
        with patched(series, MATCH_WINDOW=(lo, 2 * lo)):
            cells = [_sci(e) for e in _matched_errors()]
        lines.append(f"| {lo:g} – {2 * lo:g} | " + " | ".join(cells) + " |")
    lines += ["", head[0].format("order N"), head[1]]
    for order in (3, 4, 5, 6):
        with patched(series, EXPANSION_ORDER=order):
            cells = [_sci(e) for e in _matched_errors()]
        lines.append(f"| {order} | " + " | ".join(cells) + " |")
    return lines


def stimson_jeffery_terms() -> list[str]:
    """The terms the adaptive Stimson & Jeffery sum needs, per gap and tolerance."""
    gaps = (2.0001, 2.001, 2.01, 2.1, 2.5, 3.0, 5.0, 10.0)
    lines = [
        "## Stimson & Jeffery sum: terms (`stimson_jeffery.terms_needed`)",
        "",
        "Terms the adaptive sum of λ_SJ uses at centre separation s for a relative "
        "tolerance (default "
        f"{stimson_jeffery.RTOL:g}).",
        "",
        *_header("tolerance", [f"s = {s:g}" for s in gaps]),
    ]
    for rtol in (1e-10, 1e-14):
        cells = [str(stimson_jeffery.terms_needed(s, rtol)) for s in gaps]
        lines.append(f"| {rtol:g} | " + " | ".join(cells) + " |")
    return lines


def _lattice_errors(offsets: tuple[np.ndarray, np.ndarray], edges: int = 2000):
    """RMS coverage error of straight edges through a unit pixel: random directions, and
    edges along the pixel grid (vertical), against the exact covered area."""
    s, t = offsets
    rng = np.random.default_rng(0)
    out = []
    for angles in (rng.uniform(0, np.pi, edges), np.full(edges, 0.0)):
        n = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        c = rng.uniform(0.05, 0.95, (edges, 2))
        d = (c * n).sum(axis=1)  # the edge: n · p = d, covered where n · p < d
        sampled = ((n[:, :1] * s[None, :] + n[:, 1:] * t[None, :]) < d[:, None]).mean(axis=1)
        exact = np.array([_half_plane_area(ni, di) for ni, di in zip(n, d, strict=True)])
        out.append(float(np.sqrt(np.mean((sampled - exact) ** 2))))
    return out


def _half_plane_area(n: np.ndarray, d: float) -> float:
    """Area of {p ∈ [0, 1]²: n · p < d} (polygon clipping of the unit square)."""
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    poly = []
    for a, b in zip(square, square[1:] + square[:1], strict=True):
        fa, fb = n @ a - d, n @ b - d
        if fa < 0:
            poly.append(a)
        if fa * fb < 0:
            w = fa / (fa - fb)
            poly.append((a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])))
    if len(poly) < 3:
        return 0.0
    x, y = np.array(poly).T
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def traced_lattice() -> list[str]:
    """SAMPLES of sedtrack.scenes.traced: the lattice's coverage error for straight edges."""
    grid = (np.arange(16) + 0.5) / 16
    square = tuple(a.ravel() for a in np.meshgrid(grid, grid))
    lines = [
        "## Ray-traced images: sub-pixel points (`sedtrack.scenes.traced.SAMPLES`)",
        "",
        "The fraction of a pixel a straight edge covers, from the points on the covered "
        "side, against the exact area; RMS over 2000 edges with uniform random position in "
        "the pixel, for random directions and for edges along the pixel grid.",
        "",
        "| points | random directions | along the grid |",
        "|---|---|---|",
    ]
    for label, offsets in (
        (f"Fibonacci lattice, {traced.SAMPLES[0]} points (default)", traced.lattice()),
        ("square grid, 16 × 16 = 256 points", square),
    ):
        rand, grid_err = _lattice_errors(offsets)
        lines.append(f"| {label} | {rand:.4f} | {grid_err:.4f} |")
    return lines


def legendre_weights() -> list[str]:
    """Why the collocation oracle refines scipy's Gauss–Legendre rule near the poles."""
    import scipy.special

    from sedtrack.model.transverse_collocation import gauss_legendre_eta

    lines = [
        "## Gauss–Legendre weights (`transverse_collocation.gauss_legendre_eta`)",
        "",
        "``scipy.special.roots_legendre`` against the rule refined in long double: largest "
        "relative difference of the weights, over all nodes and over the nodes with "
        "μ beyond ±0.99 (where the traction integrands peak); and each rule's Σw − 2 "
        "(exact: 0).",
        "",
        "| nodes | all nodes | μ beyond ±0.99 | scipy Σw − 2 | refined Σw − 2 |",
        "|---|---|---|---|---|",
    ]
    for n in (100, 1000, 3000, 6000):
        mu_lib, w_lib = scipy.special.roots_legendre(n)
        eta, w = gauss_legendre_eta(n)
        order = np.argsort(np.cos(eta))
        mu, w = np.cos(eta)[order], np.asarray(w)[order]
        rel = np.abs(w_lib / w - 1)
        pole = np.abs(mu) > 0.99
        lines.append(
            f"| {n} | {_sci(rel.max())} | {_sci(rel[pole].max())} | "
            f"{_sci(w_lib.sum() - 2)} | {_sci(w.sum() - 2)} |"
        )
    return lines


def collocation_terms() -> list[str]:
    """TERMS_PER_INVERSE_TAU of the collocation oracle: the change of its worst function."""
    from sedtrack.model import transverse_collocation as tc

    lam, xi = 1.0, 1e-3
    s = 2.0 + xi
    geom = tc.TwoSphereGeometry(lam, xi)

    def values(scale: float) -> dict[str, float]:
        return tc.solve_transverse(lam, s, tc.default_terms(geom, scale)).resistance().values

    ref = values(1.0)
    lines = [
        "## Collocation oracle: terms (`transverse_collocation.TERMS_PER_INVERSE_TAU`)",
        "",
        f"λ = {lam:g}, ξ = {xi:g}: the transverse functions with a fraction of the default "
        f"terms ({tc.TERMS_PER_INVERSE_TAU:g}/τ per family) against the default; largest "
        "relative change over the functions.",
        "",
        "| fraction of the default terms | relative change |",
        "|---|---|",
    ]
    for scale in (0.4, 0.5, 0.6, 0.7, 0.8):
        v = values(scale)
        change = max(abs(v[k] / ref[k] - 1) for k in ref)
        lines.append(f"| {scale:g} | {_sci(change)} |")
    return lines


def report() -> str:
    lines = [
        "# The theory's numerical constants: the studies behind their values",
        "",
        f"Generated by `python -m tests.benchmarks.numerics_choices_report` on {machine()}.  "
        "Do not edit.  Each constant's docstring in `model/` names its section here.",
        "",
    ]
    for section in (
        matched_expansion,
        transverse_orders,
        refinement_steps,
        table_nodes,
        series_hand_over,
        form_order,
        floor_scale,
        stimson_jeffery_terms,
        legendre_weights,
        collocation_terms,
        traced_lattice,
    ):
        lines += section() + [""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    reports = Path(args[0] if args else "reports")
    _write(reports / OUT, report() + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
