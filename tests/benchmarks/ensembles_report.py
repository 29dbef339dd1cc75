"""Ensemble size against error against time for eq. (5.1) at figure 15's parameters.

``python -m tests.benchmarks.ensembles_report [reports]`` writes
``reports/accuracy/ensembles.md``:

* convergence: n × n (θ0, β0) ensembles, n = 4 … 64, with the loose ("fast")
  tolerances on a local process pool; error of ⟨ξ(θ)⟩ against the 64 × 64 ensemble and
  wall time;
* fast against reference: the same 8 × 8 subsample at both tolerances, timed
  interleaved in one process (time per interaction and their ratio) and the largest
  difference in ⟨ξ⟩;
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

from model.contact import ContactParams
from model.encounter.ensemble import FAST, REFERENCE, average_separation

FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0,
             mu_f=0.25, closure="paper")
THETA_DEG = (22.0, 48.0, 70.0, 86.0, 90.0)
SIZES = (4, 8, 16, 32, 64)
SUBSAMPLE = 8


def run(n: int, tol: dict, executor=None):
    """(ensemble, wall seconds)."""
    start = time.perf_counter()
    ens = average_separation(ContactParams(**FIG15), np.radians(THETA_DEG), n, n,
                             executor=executor, **tol)
    return ens, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0] if argv else "reports")
    workers = os.cpu_count() or 1
    lines = ["# Ensemble averages, eq. (5.1): size, error, time", "",
             f"Machine: {platform.machine()}, {workers} cores (shared with other work), "
             f"Python {platform.python_version()}. Figure 15's parameters, closure "
             "\"paper\". Regenerate with `python -m tests.benchmarks.ensembles_report`.", ""]
    # fast against reference on one subsample, interleaved in this process
    run(2, FAST)  # warm the interpolant caches
    fast, t_fast = run(SUBSAMPLE, FAST)
    ref, t_ref = run(SUBSAMPLE, REFERENCE)
    n_int = SUBSAMPLE**2
    diff = float(np.nanmax(np.abs(fast.mean - ref.mean)))
    lines += ["## Fast against reference (same process, serial)", "",
              f"{SUBSAMPLE} × {SUBSAMPLE} subsample: reference (rtol {REFERENCE['rtol']:g}) "
              f"{1e3 * t_ref / n_int:.1f} ms per interaction, fast (rtol {FAST['rtol']:g}) "
              f"{1e3 * t_fast / n_int:.1f} ms per interaction: ratio "
              f"**{t_ref / t_fast:.2f}×**; max |Δ⟨ξ⟩| = {diff:.2e}.", "",
              "The \"fast\" setting is only looser tolerances on the same single-interaction "
              "path; a batched/vectorised path is not built (see the issue report).", ""]
    # convergence with the process pool
    results = {}
    with ProcessPoolExecutor(max_workers=workers) as ex:
        for n in SIZES:
            results[n] = run(n, FAST, ex)
    best = results[SIZES[-1]][0].mean
    lines += ["## Convergence (fast tolerances, process pool of "
              f"{workers})", "",
              "| n × n | wall (s) | ms / interaction | " + " | ".join(
                  f"⟨ξ({t:g}°)⟩" for t in THETA_DEG) + " | max err vs 64² |",
              "|---" * (4 + len(THETA_DEG)) + "|"]
    for n, (ens, wall) in results.items():
        err = float(np.nanmax(np.abs(ens.mean - best))) if n != SIZES[-1] else 0.0
        lines.append(f"| {n} × {n} | {wall:.1f} | {1e3 * wall / n**2:.1f} | " + " | ".join(
            f"{m:.5f}" for m in ens.mean) + f" | {err:.1e} |")
    m = dict(zip(THETA_DEG, best, strict=True))
    xi_l = FIG15["xi_L"]
    lines += ["", "## Figure 15 claims at 64 × 64", "",
              f"- ⟨ξ(90°)⟩ = {m[90.0]:.5f} against ξL = {xi_l}: "
              f"{100 * (m[90.0] / xi_l - 1):+.1f}% (required within ±20%).",
              f"- ⟨ξ(48°)⟩ = {m[48.0]:.5f} < ⟨ξ(86°)⟩ = {m[86.0]:.5f}: "
              f"{'rises' if m[86.0] > m[48.0] else 'does NOT rise'}.",
              f"- Target: 64 × 64 in ≤ 10 s on 2 cores; measured "
              f"{results[SIZES[-1]][1]:.1f} s ({workers} workers).", ""]
    out = root / "accuracy" / "ensembles.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
