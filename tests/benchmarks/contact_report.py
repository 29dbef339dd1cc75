"""Solver tolerance against event-angle error and time for one contact encounter.

``python -m tests.benchmarks.contact_report [reports]`` writes
``reports/accuracy/contact.md``: figure 4's encounter (θ0 = 10° to 90°, both
closures) integrated at several tolerances and with two Runge-Kutta methods, the
largest error in the event angles against a reference run (DOP853, rtol 1e-13), and
the wall time as a ratio to the default (RK45, rtol 1e-8) measured in the same run;
and the speed-up of ``simulate(..., record=False)`` on an 8×8 ensemble of eq. (5.1)
at figure 15's parameters (full path against T, θ, ξ only, interleaved in one run).
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.encounter.ensemble import (
    FAST,
    REFERENCE,
    beta0_nodes,
    interaction_row,
    theta0_nodes,
)

D = math.radians
FIG4 = dict(xi_L=0.06, xi_S=0.012, phi_L=D(45), gamma=0.02, lam=1.0, mu_f=0.15)
TOLERANCES = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
METHODS = ("RK45", "DOP853")
BASELINE = ("RK45", 1e-8)
REPEATS = 5
#: Figure 15 (§5) and the 8×8 ensemble of the record=False study, ξ read every 2°.
FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25)
ENSEMBLE_NODES = 8
ENSEMBLE_THETA = np.radians(np.arange(2.0, 91.0, 2.0))
ENSEMBLE_REPEATS = 3


def encounter(closure: str, method: str = "RK45", rtol: float = 1e-8):
    """Figure 4's encounter; atol three decades below rtol (angles and ln ξ are O(1))."""
    params = ContactParams(**FIG4, closure=closure)
    return simulate(params, D(10), 0.0, rtol=rtol, atol=rtol * 1e-3, method=method)


def timed(closure: str, method: str, rtol: float) -> tuple[float, float, object]:
    """Median wall times (s) of the configuration and of the baseline, interleaved.

    Each repeat times the baseline right before the configuration, so load from other
    work on the shared cores affects both alike and their ratio stays meaningful.
    """
    mine, base, result = [], [], None
    for _ in range(REPEATS):
        for target, args in ((base, BASELINE), (mine, (method, rtol))):
            start = time.perf_counter()
            result = encounter(closure, *args)
            target.append(time.perf_counter() - start)
    return statistics.median(mine), statistics.median(base), result


def event_error(result, reference) -> tuple[float, float, bool]:
    """Largest |Δθ| over events (deg), relative error of T at the end, same sequence?"""
    a, b = result.events, reference.events
    same = a.label.tolist() == b.label.tolist()
    n = min(len(a), len(b))
    dtheta = max(abs(math.degrees(x - y)) for x, y in zip(a.theta[:n], b.theta[:n], strict=True))
    dT = abs(a["T"].iloc[-1] - b["T"].iloc[-1]) / b["T"].iloc[-1]
    return dtheta, dT, same


def ensemble(record: bool, tolerances: dict) -> np.ndarray:
    """ξ(θ; β0, θ0) of the 8×8 figure-15 ensemble, serially (as sample_separations)."""
    params = ContactParams(**FIG15, closure="paper")
    betas = beta0_nodes(params.phi_L, ENSEMBLE_NODES)
    return np.stack(
        [
            interaction_row(params, float(t0), betas, ENSEMBLE_THETA, record=record, **tolerances)
            for t0 in theta0_nodes(ENSEMBLE_NODES)
        ]
    )


def record_study() -> list[str]:
    """Full path against record=False on the ensemble: time ratio and max |Δξ|."""
    lines = [
        "## `record=False` in the eq. (5.1) ensemble",
        "",
        f"{ENSEMBLE_NODES}×{ENSEMBLE_NODES} (θ0, β0) ensemble at figure 15's "
        f"parameters (closure `paper`), ξ read at {ENSEMBLE_THETA.size} angles, run "
        "serially as `model.encounter.ensemble.sample_separations` does; median of "
        f"{ENSEMBLE_REPEATS} runs each, the two variants interleaved.  ξ must be "
        "bit-identical (same output points, same states).",
        "",
        r"| tolerances | full path (s) | record=False (s) | speed-up | max \|Δξ\| |",
        "|---|---|---|---|---|",
    ]
    ensemble(False, FAST)  # build the hydrodynamics interpolants outside the timing
    for name, tol in (("FAST", FAST), ("REFERENCE", REFERENCE)):
        times: dict[bool, list[float]] = {True: [], False: []}
        out: dict[bool, np.ndarray] = {}
        for _ in range(ENSEMBLE_REPEATS):
            for record in (True, False):
                start = time.perf_counter()
                out[record] = ensemble(record, tol)
                times[record].append(time.perf_counter() - start)
        full, gap = statistics.median(times[True]), statistics.median(times[False])
        diff = float(np.nanmax(np.abs(out[True] - out[False])))
        same = np.array_equal(out[True], out[False], equal_nan=True)
        lines.append(
            f"| {name} (rtol {tol['rtol']:g}) | {full:.2f} | {gap:.2f} | "
            f"{full / gap:.2f}× | {diff:.1e}{' (bit-identical)' if same else ''} |"
        )
    return lines + [""]


def study() -> str:
    lines = [
        "## Contact model: solver tolerance against event accuracy and time",
        "",
        f"Generated by `python -m tests.benchmarks.contact_report` on "
        f"{platform.machine()} with {os.cpu_count()} cores shared, Python "
        f"{platform.python_version()}.  Do not edit.",
        "",
        "Figure 4's encounter (θ0 = 10°, β0 = 0 to θ = 90°).  Error: the largest "
        "difference of any event angle from a reference run (DOP853, rtol 1e-13); "
        "ΔT/T: relative error of the time to reach 90°.  Time: median of "
        f"{REPEATS} runs as a ratio to the median of {BASELINE[0]} at rtol "
        f"{BASELINE[1]:g} (the default), each baseline run timed right before the "
        "run it is compared with.",
        "",
    ]
    for closure in ("paper", "consistent"):
        reference = encounter(closure, "DOP853", 1e-13)
        base_time = timed(closure, *BASELINE)[1]
        lines += [
            f"### closure `{closure}` (baseline {base_time * 1e3:.0f} ms, "
            f"{len(reference.events)} events)",
            "",
            "| method | rtol | max event Δθ (deg) | ΔT/T | same events | time ratio |",
            "|---|---|---|---|---|---|",
        ]
        for method in METHODS:
            for rtol in TOLERANCES:
                seconds, base, result = timed(closure, method, rtol)
                dtheta, dT, same = event_error(result, reference)
                lines.append(
                    f"| {method} | {rtol:.0e} | {dtheta:.2e} | {dT:.1e} | "
                    f"{'yes' if same else 'no'} | {seconds / base:.2f} |"
                )
        lines.append("")
    return "\n".join(lines + record_study())


def main(reports: Path) -> Path:
    out = reports / "accuracy" / "contact.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    return write_text(out, study() + "\n")


if __name__ == "__main__":
    print(main(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
