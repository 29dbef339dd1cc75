"""Generate tests/hydrodynamics/data/transverse_oracle.csv: the collocation oracle's table.

    python -m tests.benchmarks.transverse_oracle_table [--lam ...] [--xi ...] [--merge]

For each λ ∈ {0.1, 1, 10} and gap ξ, the ten transverse functions (and Y21C, computed
from the other torque) from :mod:`sedtrack.model.transverse_collocation` at ``scale`` times its
default terms (1, or ``SCALE_BELOW`` below ξ = 1e-3, lowered further where the dense
matrix would exceed ``MAX_UNKNOWNS``), and the achieved accuracy from a convergence
study at that point:

    accuracy = max over the eleven values of the relative change
               (a) from 0.8·scale to scale times the default terms, and
               (b) from 1.5 to 2.1 traction-quadrature nodes per term (same solution);

(a) over-estimates the truncation error of the default run when the coefficients decay
geometrically; (b) checks the traction quadrature.  ``reciprocity`` is the
largest reciprocity defect (Y12C − Y21C, Y12A − Y21A, forces due to rotation against
torques due to translation) relative to the largest matrix entry; ``reference_rel_diff`` the
largest relative difference from the project's reference path as it stands when the table
is generated (:func:`sedtrack.model.hydrodynamics.resistance.resistance_functions`), for
information only: the table's values do not depend on it.  A markdown
summary with timings (as ratios to a 2000 × 2000 LU measured in the same run) goes to
stdout.
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from sedtrack.model.hydrodynamics.resistance import resistance_functions
from sedtrack.model.transverse_collocation import (
    NAMES,
    TwoSphereGeometry,
    default_terms,
    solve_transverse,
)

OUT = Path(__file__).resolve().parents[1] / "hydrodynamics" / "data" / "transverse_oracle.csv"
LAMBDAS = (0.1, 1.0, 10.0)
XIS = (0.1, 0.01, 0.001, 0.0001)
#: Terms (times the default) below ξ = 1e-3; measured at ξ = 1e-3, λ = 1, 0.75 and 0.6 of
#: the default terms are converged to ~1e-11 and ~4e-10 (TERMS_PER_INVERSE_TAU comment).
SCALE_BELOW = 0.75
#: Largest dense system: 20,000² doubles = 3.2 GB.  A 25,048-unknown LU (5 GB, ξ = 1e-4,
#: λ = 0.1 at 0.75) crashed inside scipy's bundled OpenBLAS (segfault in a copy kernel;
#: a matrix above 4 GiB), so the terms are scaled down to fit below this.
MAX_UNKNOWNS = 20_000
COARSE = 0.8
FINE_QUADRATURE = 2.1
COLUMNS = (
    "lam",
    "xi",
    "s",
    "scale",
    "n1",
    "n2",
    *NAMES,
    "Y21C",
    "accuracy",
    "reciprocity",
    "reference_rel_diff",
)


def _values(res) -> np.ndarray:
    return np.array([res.values[n] for n in NAMES] + [res.y21c])


def _baseline_seconds() -> float:
    a = np.random.default_rng(0).standard_normal((2000, 2000))
    best = math.inf
    for _ in range(2):
        t = time.perf_counter()
        scipy.linalg.lu_factor(a, check_finite=False)
        best = min(best, time.perf_counter() - t)
    return best


def table_row(lam: float, xi: float) -> tuple[dict, float]:
    """One row of the table and the seconds of its main solve + integration."""
    s = 2.0 + xi
    geom = TwoSphereGeometry(lam, xi)
    scale = 1.0 if xi >= 1e-3 else SCALE_BELOW
    scale *= min(1.0, 0.999 * MAX_UNKNOWNS / (4 * sum(default_terms(geom, scale))))
    t = time.perf_counter()
    sol = solve_transverse(lam, s, default_terms(geom, scale))
    res = sol.resistance()
    seconds = time.perf_counter() - t
    v = _values(res)
    fine_quad = _values(sol.resistance(tuple(math.ceil(FINE_QUADRATURE * n) for n in sol.n_terms)))
    coarse = _values(solve_transverse(lam, s, default_terms(geom, COARSE * scale)).resistance())
    accuracy = float(np.max(np.maximum(np.abs(coarse - v), np.abs(fine_quad - v)) / np.abs(v)))
    recip = max(abs(d) for d in res.reciprocity.values()) / float(np.max(np.abs(res.matrix)))
    ref = resistance_functions(lam, s)
    versus_reference = max(
        abs(res.values[n] - float(getattr(ref, n)[0])) / abs(res.values[n]) for n in NAMES
    )
    row = {"lam": lam, "xi": xi, "s": s, "scale": scale, "n1": sol.n_terms[0], "n2": sol.n_terms[1]}
    row.update({name: val for name, val in zip((*NAMES, "Y21C"), v, strict=True)})
    row.update(accuracy=accuracy, reciprocity=recip, reference_rel_diff=versus_reference)
    return row, seconds


def _fmt(value) -> str:
    if isinstance(value, int):
        return str(value)
    return f"{value:.16e}" if isinstance(value, float) else str(value)


def _write(path: Path, table: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(COLUMNS)
        for key in sorted(table, key=lambda k: (k[0], -k[1])):
            writer.writerow(table[key])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lam", type=float, nargs="+", default=list(LAMBDAS))
    parser.add_argument("--xi", type=float, nargs="+", default=list(XIS))
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument(
        "--merge",
        action="store_true",
        help="keep the other rows of an existing table (replace same λ, ξ)",
    )
    args = parser.parse_args(argv)
    base = _baseline_seconds()
    table = {}
    if args.merge and args.out.exists():
        with args.out.open() as fh:
            for old in csv.DictReader(fh):
                table[(float(old["lam"]), float(old["xi"]))] = [old[c] for c in COLUMNS]
    print(
        f"Generated by `python -m tests.benchmarks.transverse_oracle_table` on "
        f"{platform.machine()}, 2 cores shared, Python {platform.python_version()}.\n"
    )
    print(f"Baseline: LU of a 2000 × 2000 matrix, {base:.3f} s.\n")
    print(
        "| λ | ξ | terms (N1, N2) | unknowns | accuracy | reciprocity | vs reference "
        "| time / baseline |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for lam in args.lam:
        for xi in args.xi:
            row, seconds = table_row(lam, xi)
            table[(lam, xi)] = [_fmt(row[c]) for c in COLUMNS]
            _write(args.out, table)  # after every row: a long run keeps what it has
            print(
                f"| {lam:g} | {xi:g} | ({row['n1']}, {row['n2']}) | "
                f"{4 * (row['n1'] + row['n2'])} | {row['accuracy']:.1e} | "
                f"{row['reciprocity']:.1e} | {row['reference_rel_diff']:.1e} | "
                f"{seconds / base:.3g} |",
                flush=True,
            )
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
