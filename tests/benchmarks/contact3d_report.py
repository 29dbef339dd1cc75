"""Speed and accuracy of the 3D contact model (``python -m tests.benchmarks.contact3d_report``).

Writes ``reports/accuracy/contact3d.md``:

* one 3D encounter against the axisymmetric reference path (``sedtrack.model.contact.simulate``)
  on the same case, figures 4, 6 and 12 of the paper with both closures, the two timed
  interleaved in one run (target ≤ 3×);
* accuracy against time for the tolerance knob (rtol, atol = rtol·1e-3): event angles,
  the gap and the azimuth at the end against a run at rtol 1e-12, for an axisymmetric
  case and random surfaces, time as a ratio to the default rtol 1e-8 in the same run;
* the knob on an ensemble of eq. (5.1): ⟨ξ⟩ at rtol 1e-5 (the ensemble default) against
  1e-8;
* a 3D ensemble on a local process pool of 2, its workers' CPU time per encounter
  scaled to 10⁴ encounters on 2 cores (target ≤ 10 min).
"""

from __future__ import annotations

import math
import os
import platform
import resource
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sedtrack.files.io import write_text
from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact3d import (
    Constant,
    LogNormal,
    PairParams,
    count_for_spacing,
    ensemble3d,
    hard_core,
    simulate3d,
    simulate_axisymmetric,
)

D = math.radians
FIG4 = dict(xi_L=0.06, xi_S=0.012, phi_L=D(45), gamma=0.02, lam=1.0, mu_f=0.15)
FIG6 = dict(xi_L=0.036, xi_S=0.008, phi_L=D(30), gamma=0.02, lam=1.0, mu_f=0.15)
FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25)
#: (label, parameters, θ0 deg, β0 deg) of the speed comparison.
SPEED_CASES = (
    ("figure 4", FIG4, 10.0, 0.0),
    ("figure 6, μf = 0.15", FIG6, 10.0, 0.0),
    ("figure 12, θ0 = 40°", FIG6, 40.0, 0.0),
)
REPEATS = 5
TOLERANCES = (1e-4, 1e-5, 1e-6, 1e-8, 1e-10)
DEFAULT_RTOL = 1e-8
N_RANDOM = 8
#: The timed ensemble: θ0 nodes × samples (its CPU time is scaled to the issue's 10⁴).
BIG = (50, 40)
THETA = np.radians(np.arange(2.0, 90.1, 2.0))


def _surface(seed: int, sigma: float = 0.3):
    n = int(round(count_for_spacing(D(29))))
    return hard_core(
        n, 0.6 * D(29), LogNormal(0.036, sigma) if sigma else Constant(0.036), 0.0057, seed=seed
    )


def random_cases(closure: str):
    """N_RANDOM random-surface encounters at figure 15's conditions."""
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.25, closure=closure)
    rng = np.random.default_rng(7)
    return [
        (
            pair,
            _surface(k),
            Rotation.random(random_state=k),
            math.asin(math.sqrt(rng.uniform(0.05, 0.95))),
        )
        for k in range(N_RANDOM)
    ]


def speed() -> list[str]:
    lines = [
        "## One encounter: 3D against the axisymmetric reference path",
        "",
        "The same case run by `sedtrack.model.contact.simulate` (the reference path) and by "
        "`sedtrack.model.contact3d.simulate_axisymmetric` (the 3D model on the paper's ring in "
        "the plane of motion), both at their default tolerances (rtol 1e-8, atol 1e-11), "
        f"full paths; median of {REPEATS} repeats, each 3D run timed right after its "
        "reference run.  Target: ratio ≤ 3.",
        "",
        "| case | closure | reference (ms) | 3D (ms) | ratio |",
        "|---|---|---|---|---|",
    ]
    ratios = []
    for label, base, t0, b0 in SPEED_CASES:
        for closure in ("paper", "consistent"):
            params = ContactParams(**base, closure=closure)
            simulate(params, D(t0), D(b0))
            simulate_axisymmetric(params, D(t0), D(b0))  # tables built outside the timing
            ref, mine = [], []
            for _ in range(REPEATS):
                start = time.perf_counter()
                simulate(params, D(t0), D(b0))
                ref.append(time.perf_counter() - start)
                start = time.perf_counter()
                simulate_axisymmetric(params, D(t0), D(b0))
                mine.append(time.perf_counter() - start)
            r, m = statistics.median(ref), statistics.median(mine)
            ratios.append(m / r)
            lines.append(f"| {label} | {closure} | {1e3 * r:.0f} | {1e3 * m:.0f} | {m / r:.2f} |")
    lines += ["", f"Largest ratio {max(ratios):.2f}, median {statistics.median(ratios):.2f}.", ""]
    return lines


def _events(result):
    ev = result.events[~result.events.label.isin(["S", "R", "PT", "AL"])]
    return ev.label.tolist(), ev.theta_rad.to_numpy(), ev.xi.to_numpy()


def tolerance() -> list[str]:
    lines = [
        "## Accuracy against time: the tolerance knob",
        "",
        "Each case at rtol in the first column (atol = rtol·1e-3) against the same case "
        "at rtol 1e-12: the largest error of any event angle and of the gap at any "
        "event, the error of the azimuth at the end, whether the event sequence is the "
        "same; time as a ratio to rtol 1e-8 (the default of one encounter) measured in "
        "the same run, summed over the cases.",
        "",
    ]
    groups = [
        ("figure 4 (axisymmetric case), paper", None),
        ("random surfaces, paper", "paper"),
        ("random surfaces, consistent", "consistent"),
    ]
    for name, closure in groups:
        if closure is None:
            params = ContactParams(**FIG4, closure="paper")
            run = lambda rtol, params=params: [  # noqa: E731
                simulate_axisymmetric(params, D(10), 0.0, rtol=rtol, atol=rtol * 1e-3, record=False)
            ]
        else:
            cases = random_cases(closure)
            run = lambda rtol, cases=cases: [  # noqa: E731
                simulate3d(p, s, t0, orientation=r, rtol=rtol, atol=rtol * 1e-3, record=False)
                for p, s, r, t0 in cases
            ]
        truth = run(1e-12)
        base = []
        for _ in range(3):
            start = time.perf_counter()
            run(DEFAULT_RTOL)
            base.append(time.perf_counter() - start)
        base_t = statistics.median(base)
        lines += [
            f"### {name} ({len(truth)} encounters, {1e3 * base_t / len(truth):.0f} ms "
            "each at rtol 1e-8)",
            "",
            "| rtol | max event Δθ (rad) | max event Δξ | max Δψ at the end (rad) | "
            "same events | time ratio |",
            "|---|---|---|---|---|---|",
        ]
        for rtol in TOLERANCES:
            times = []
            for _ in range(3):
                start = time.perf_counter()
                got = run(rtol)
                times.append(time.perf_counter() - start)
            dth = dxi = dpsi = 0.0
            same = True
            for a, b in zip(got, truth, strict=True):
                la, ta, xa = _events(a)
                lb, tb, xb = _events(b)
                if la != lb:
                    same = False
                    continue
                dth = max(dth, float(np.max(np.abs(ta - tb))))
                dxi = max(dxi, float(np.max(np.abs(xa - xb))))
                dpsi = max(dpsi, abs(a.path.azimuth_rad.iloc[-1] - b.path.azimuth_rad.iloc[-1]))
            lines.append(
                f"| {rtol:.0e} | {dth:.1e} | {dxi:.1e} | {dpsi:.1e} | "
                f"{'yes' if same else 'no'} | {statistics.median(times) / base_t:.2f} |"
            )
        lines.append("")
    return lines


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def ensembles() -> list[str]:
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.25, closure="paper")
    surfaces = [_surface(k, 0.0) for k in range(16)]
    lines = ["## Ensembles", ""]
    with ProcessPoolExecutor(max_workers=2) as pool:
        loose = ensemble3d(
            pair,
            surfaces,
            THETA,
            n_theta0=16,
            n_samples=16,
            seed=3,
            executor=pool,
            rtol=1e-5,
            atol=1e-8,
        )
        tight = ensemble3d(
            pair,
            surfaces,
            THETA,
            n_theta0=16,
            n_samples=16,
            seed=3,
            executor=pool,
            rtol=1e-8,
            atol=1e-11,
        )
        diff = float(np.nanmax(np.abs(loose.mean - tight.mean)))
        per = float(np.nanmax(np.abs(loose.plane.xi - tight.plane.xi)))
        se = float(np.nanmax(tight.standard_error()))
        lines += [
            f"The knob on a 16 × 16 ensemble of eq. (5.1) at figure 15's conditions "
            f"(random surfaces, ΦL = 29°): ⟨ξ⟩ at rtol 1e-5 differs from rtol 1e-8 by "
            f"at most {diff:.1e} over θ (per encounter {per:.1e}), against a sampling "
            f"error of up to {se:.1e} at this size.",
            "",
        ]
    # a pool of its own, so that its workers' CPU time is theirs alone (RUSAGE_CHILDREN
    # counts processes that have ended): on a shared machine the wall time measures the
    # load, the CPU time the model
    cpu0 = _children_cpu()
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as pool:
        big = ensemble3d(
            pair, surfaces, THETA, n_theta0=BIG[0], n_samples=BIG[1], seed=5, executor=pool
        )
    wall = time.perf_counter() - start
    cpu = _children_cpu() - cpu0
    n = BIG[0] * BIG[1]
    per = cpu / n
    dedicated = 1e4 * per / 2  # 10⁴ encounters split over 2 free cores
    lines += [
        f"{BIG[0]} θ0 nodes × {BIG[1]} samples = {n} encounters (random surfaces, "
        f"closure paper, rtol 1e-5) on a local process pool of 2: {wall / 60:.1f} min wall "
        f"on the shared machine, {cpu / 60:.1f} CPU min in the workers "
        f"({1e3 * per:.0f} ms per encounter).  10⁴ encounters on 2 free cores at that "
        f"cost: {dedicated / 60:.1f} min (CPU time scaled to 10⁴, split over 2 workers; "
        f"not a 10⁴ run).  Target ≤ 10 min: {'met' if dedicated <= 600 else 'not met'}"
        f"; at this run's wall time per encounter, 10⁴ would take "
        f"{1e4 * wall / n / 60:.1f} min.  ⟨ξ(22°)⟩ = "
        f"{big.mean[np.argmin(np.abs(np.degrees(THETA) - 22))]:.5f}.",
        "",
    ]
    return lines


def study() -> str:
    head = [
        "## Contact model in three dimensions: speed and accuracy",
        "",
        f"Generated by `python -m tests.benchmarks.contact3d_report` on "
        f"{platform.machine()} with {os.cpu_count()} cores shared, Python "
        f"{platform.python_version()}.  Do not edit.",
        "",
    ]
    return "\n".join(head + speed() + tolerance() + ensembles())


def main(reports: Path) -> Path:
    out = reports / "accuracy" / "contact3d.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    return write_text(out, study() + "\n")


if __name__ == "__main__":
    print(main(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
