"""Ensemble size against error against time for eq. (5.1) at figure 15's parameters.

``python -m tests.benchmarks.ensembles_report [reports]`` writes
``reports/accuracy/ensembles.md``:

* fast path against reference, serial in one process: the reference (one solve_ivp run
  per interaction, rtol 1e-8) and the loose tolerances on an 8 × 8 subsample, the fast
  path (model.encounter.fast_ensemble) on 8 × 8 and on the whole 64 × 64 ensemble
  (tables included); time per interaction, ratios, and the largest difference in ⟨ξ⟩
  against the reference on the subsample;
* convergence: n × n (θ0, β0) ensembles, n = 4 … 64, on the fast path on a local
  process pool; error of ⟨ξ(θ)⟩ against the 64 × 64 ensemble and wall time;
* the figure-15 claims (⟨ξ(90°)⟩ against ξL, rise from 48° to 86°) at 64 × 64.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter.ensemble import FAST, REFERENCE, average_separation

FIG15 = dict(
    xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
)
THETA_DEG = (22.0, 48.0, 70.0, 86.0, 90.0)
SIZES = (4, 8, 16, 32, 64)
SUBSAMPLE = 8


def run(n: int, tol: dict, executor=None, method: str = "reference"):
    """(ensemble, wall seconds)."""
    start = time.perf_counter()
    ens = average_separation(
        ContactParams(**FIG15), np.radians(THETA_DEG), n, n, executor=executor, **tol, method=method
    )
    return ens, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0] if argv else "reports")
    workers = os.cpu_count() or 1
    lines = [
        "# Ensemble averages, eq. (5.1): size, error, time",
        "",
        f"Machine: {platform.machine()}, {workers} cores (shared with other work), "
        f"Python {platform.python_version()}. Figure 15's parameters, closure "
        '"paper". Regenerate with `python -m tests.benchmarks.ensembles_report`.',
        "",
    ]
    # fast path against reference, serial in this process
    run(2, FAST)  # warm the interpolant caches
    ref, t_ref = run(SUBSAMPLE, REFERENCE)
    loose, t_loose = run(SUBSAMPLE, FAST)
    fast, t_fast = run(SUBSAMPLE, REFERENCE, method="fast")
    full, t_full = run(SIZES[-1], REFERENCE, method="fast")
    n_sub, n_full = SUBSAMPLE**2, SIZES[-1] ** 2
    per = {
        "ref": t_ref / n_sub,
        "loose": t_loose / n_sub,
        "fast": t_fast / n_sub,
        "full": t_full / n_full,
    }
    lines += [
        "## Fast path against reference (same process, serial)",
        "",
        "| path | ensemble | ms / interaction | reference / this | max \\|Δ⟨ξ⟩\\| vs "
        "reference (8 × 8) |",
        "|---|---|---|---|---|",
        f"| reference, rtol {REFERENCE['rtol']:g} | {SUBSAMPLE} × {SUBSAMPLE} | "
        f"{1e3 * per['ref']:.2f} | 1 | 0 |",
        f"| reference, rtol {FAST['rtol']:g} | {SUBSAMPLE} × {SUBSAMPLE} | "
        f"{1e3 * per['loose']:.2f} | {per['ref'] / per['loose']:.1f}× | "
        f"{np.nanmax(np.abs(loose.mean - ref.mean)):.2e} |",
        f"| fast path | {SUBSAMPLE} × {SUBSAMPLE} | {1e3 * per['fast']:.2f} | "
        f"{per['ref'] / per['fast']:.1f}× | {np.nanmax(np.abs(fast.mean - ref.mean)):.2e} |",
        f"| fast path | {SIZES[-1]} × {SIZES[-1]} | {1e3 * per['full']:.2f} | "
        f"**{per['ref'] / per['full']:.1f}×** | — |",
        "",
        "The fast path's time includes building its tables (a fixed cost per task), "
        "so its time per interaction falls with the ensemble size; the issue's "
        "ratio is the 64 × 64 row (target ≥ 20×). Its difference from the reference "
        "on the subsample is mostly the reference's own: ξ(θ) read linearly between "
        "its output points (tests/encounter/test_fast_ensemble.py).",
        "",
    ]
    # convergence with the process pool
    results = {}
    with ProcessPoolExecutor(max_workers=workers) as ex:
        for n in SIZES:
            results[n] = run(n, REFERENCE, ex, method="fast")
    best = results[SIZES[-1]][0].mean
    lines += [
        f"## Convergence (fast path, process pool of {workers})",
        "",
        "| n × n | wall (s) | ms / interaction | "
        + " | ".join(f"⟨ξ({t:g}°)⟩" for t in THETA_DEG)
        + " | max err vs 64² |",
        "|---" * (4 + len(THETA_DEG)) + "|",
    ]
    for n, (ens, wall) in results.items():
        err = float(np.nanmax(np.abs(ens.mean - best))) if n != SIZES[-1] else 0.0
        lines.append(
            f"| {n} × {n} | {wall:.1f} | {1e3 * wall / n**2:.1f} | "
            + " | ".join(f"{m:.5f}" for m in ens.mean)
            + f" | {err:.1e} |"
        )
    m = dict(zip(THETA_DEG, best, strict=True))
    xi_l = FIG15["xi_L"]
    lines += [
        "",
        "## Figure 15 claims at 64 × 64",
        "",
        f"- ⟨ξ(90°)⟩ = {m[90.0]:.5f} against ξL = {xi_l}: "
        f"{100 * (m[90.0] / xi_l - 1):+.1f}% (required within ±20%).",
        f"- ⟨ξ(48°)⟩ = {m[48.0]:.5f} < ⟨ξ(86°)⟩ = {m[86.0]:.5f}: "
        f"{'rises' if m[86.0] > m[48.0] else 'does NOT rise'}.",
        f"- Target: 64 × 64 in ≤ 10 s on 2 cores; measured "
        f"{results[SIZES[-1]][1]:.1f} s on the fast path ({workers} workers).",
        "",
    ]
    out = root / "accuracy" / "ensembles.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
