"""Fit (b) on rendered touching-pair scenes → reports/fitting/coverage/rendered-b.md.

Issue 15's scene (:data:`SCENE`: λ = 0.8, γ = 0.05, μf = 0.22, β0 = −24°, ξL = 0.045,
θ0 = 18°, closure "consistent", ξS = 0.009, ΦL = 30°; 200 × 160 px at 5 frames/s,
shading, blur 0.8 px, vignetting, noise σ 3), rendered with ``sedtrack simulate`` for
each noise seed, tracked with ``sedtrack track`` (whatever tracker this checkout has)
and fitted as ``sedtrack run`` fits (b) (:func:`sedtrack.fits.contact_fits.rotation_fit`:
θ0 measured, AR(1) errors, β0's profile, the tracked angles' scale error and θ0's
uncertainty in the intervals).  ``make coverage`` runs it after the table-level
studies (``python -m tests.benchmarks.rendered_rotation_study reports [-n N]``); about
a minute a seed on one core.

The acceptance (issue 15): every seed fits; β0 within 0.1°, μf within 0.01, ξL within
1 %; the 68.3 % intervals hold the truth in 56–80 % of the 3 × 20 cases.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text

TRUTH = {"beta0_deg": -24.0, "mu_f": 0.22, "xi_L": 0.045}
#: The acceptance: |error| below these (ξL relative).
LIMITS = {"beta0_deg": 0.1, "mu_f": 0.01, "xi_L": 0.01}
CONTACT = {"xi_S": 0.009, "phi_L_deg": 30.0, "closure": "consistent"}
#: Fit (b)'s settings on these scenes: first contact at ξ ≤ 0.05 (the pair touches at
#: ξ = 0.031 with this β0), 2 starts (reports/fitting/rotations.md).
ROTATIONS = {"contact_xi": 0.05, "sigma_deg": 0.1, "beta0_starts": 2}

A1, A2 = 3.18e-3, 2.544e-3
SCENE = {
    "schema_version": 1,
    "kind": "pair",
    "seed": 0,
    "duration_s": 56.0,
    "video": "ffv1",
    "fluid": {
        "density_kg_m3": 1112.0,
        "temperature_C": 22.0,
        "viscosity_table": {"temperature_C": [22.0, 25.0], "viscosity_Pa_s": [40.37, 34.22]},
    },
    "heavy": {
        "radius_m": A1,
        "density_kg_m3": 2154.0,
        "grey": 230,
        "friction": TRUTH["mu_f"],
        # ξ = 2δ/(a1 + a2)
        "roughness": {
            "small_m": CONTACT["xi_S"] * (A1 + A2) / 2,
            "large_m": TRUTH["xi_L"] * (A1 + A2) / 2,
            "spacing_deg": CONTACT["phi_L_deg"],
        },
        "markers": [{"kind": "stripe", "angle_deg": 0.0, "width_deg": 14.0, "level": 0.35}],
    },
    "light": {
        "radius_m": A2,  # λ = 0.8
        "density_kg_m3": 1164.1,  # γ = (ρ2 − ρ)/(ρ1 − ρ) = 0.05
        "grey": 200,
        "markers": [{"kind": "stripe", "angle_deg": 0.0, "width_deg": 14.0, "level": 0.35}],
    },
    "motion": {
        "model": "contact",
        "theta0_deg": 18.0,
        "beta0_deg": TRUTH["beta0_deg"],
        "contact_s": 1.0,
        "closure": CONTACT["closure"],
    },
    "background": {"grey": 25},
    "cameras": {
        name: {
            "resolution": [200, 160],
            "frame_rate_hz": 5.0,
            "scale_px_per_m": 5000.0,
            "centre_m": [-2.8e-3, 0.0, 2.8e-3 if name == "side" else 0.0],
            "effects": [
                {"kind": "shading"},
                {"kind": "blur", "sigma_px": 0.8},
                {"kind": "vignetting", "strength": 0.3},
                {"kind": "noise", "sigma": 3.0},
            ],
        }
        for name in ("side", "top")
    },
}


def one_seed(seed: int) -> dict:
    """Render, track and fit one seed: the fit's values, intervals and status."""
    import tomli_w

    from sedtrack.cli import main
    from sedtrack.files.quality import usable
    from sedtrack.files.schema import load_pair
    from sedtrack.fits.contact_fits import rotation_fit
    from sedtrack.fits.settings import ContactSettings, RotationSettings
    from sedtrack.scenes.scene import read_scene

    work = Path(tempfile.mkdtemp(prefix=f"rendered-b-{seed}-"))
    try:
        scene = work / "scene.toml"
        scene.write_text(tomli_w.dumps({**SCENE, "seed": seed}))
        folder = work / "pair"
        assert main(["simulate", str(scene), "-o", str(folder)]) == 0
        assert main(["track", str(folder)]) == 0
        pair = load_pair(folder / "sedtrack" / "pair.csv")
        known = read_scene(scene).pair_scales
        out = {"seed": seed, "usable rows": int(np.asarray(usable(pair, "phi1")).sum())}
        try:
            res, theta0, rows = rotation_fit(
                pair,
                ContactSettings(**CONTACT),
                RotationSettings(**ROTATIONS),
                known.lam,
                known.gamma,
            )
        except (ValueError, ArithmeticError, RuntimeError) as err:
            return {**out, "status": f"failed: {err}"}
        out.update(status="converged" if res.converged else "not converged", rows=len(rows))
        out["theta0_deg"] = math.degrees(theta0)
        for name in TRUTH:
            key = name.removesuffix("_deg")
            e = res[key]
            f = math.degrees(1.0) if name.endswith("_deg") else 1.0
            out[name] = {
                "value": e.value * f,
                "lower": e.lower * f,
                "upper": e.upper * f,
                "stat_lower": e.stat_lower * f,
                "stat_upper": e.stat_upper * f,
                "sys_sigma": e.sys_sigma * f,
            }
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def summarise(results: list[dict]) -> dict:
    """Acceptance numbers: fitted seeds, errors within the limits, interval coverage."""
    fitted = [r for r in results if r["status"] == "converged"]
    held = within = cases = 0
    for r in fitted:
        for name, truth in TRUTH.items():
            e = r[name]
            err = e["value"] - truth
            limit = LIMITS[name] * (truth if name == "xi_L" else 1.0)
            within += abs(err) <= limit
            held += e["lower"] <= truth <= e["upper"]
            cases += 1
    return {
        "seeds": len(results),
        "fitted": len(fitted),
        "within": within,
        "held": held,
        "cases": cases,
    }


def per_parameter(results: list[dict]) -> list[str]:
    """One line per parameter: how many of the fitted seeds' 68.3 % intervals hold the
    truth, and the 95 % ones (each side's half-width × 1.96, as the table-level study
    counts them: exact for the covariance and systematic parts, an approximation for a
    profile's)."""
    fitted = [r for r in results if r["status"] == "converged"]
    lines = []
    for name, truth in TRUTH.items():
        k68 = k95 = 0
        for r in fitted:
            e = r[name]
            k68 += e["lower"] <= truth <= e["upper"]
            lo = e["value"] - 1.959963984540054 * (e["value"] - e["lower"])
            hi = e["value"] + 1.959963984540054 * (e["upper"] - e["value"])
            k95 += lo <= truth <= hi
        n = len(fitted)
        lines.append(f"- {name}: 68.3 % intervals {k68}/{n}, 95 % intervals {k95}/{n}.")
    return lines


def report(results: list[dict], seconds: float) -> str:
    s = summarise(results)
    p = s["held"] / s["cases"] if s["cases"] else float("nan")
    lines = [
        "## Fit (b) on rendered scenes (issue 15's touching pair)",
        "",
        " ".join(__doc__.split("\n\n")[1].split()),
        "",
        "| seed | status | usable rows | θ0 (deg) | β0 (deg) [68.3 %] | μf [68.3 %] | "
        "ξL [68.3 %] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        cells = []
        for name in TRUTH:
            e = r.get(name)
            cells.append(f"{e['value']:.4g} [{e['lower']:.4g}, {e['upper']:.4g}]" if e else "—")
        th0 = f"{r['theta0_deg']:.3f}" if "theta0_deg" in r else "—"
        status = r["status"] if len(r["status"]) < 90 else r["status"][:87] + "…"
        lines.append(
            f"| {r['seed']} | {status} | {r['usable rows']} | {th0} | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        f"Truth: β0 = {TRUTH['beta0_deg']}°, μf = {TRUTH['mu_f']}, ξL = {TRUTH['xi_L']}.  "
        f"Fitted: {s['fitted']} of {s['seeds']} seeds; within β0 0.1°, μf 0.01, ξL 1 %: "
        f"{s['within']} of {s['cases']} parameter cases; 68.3 % intervals hold the truth in "
        f"{s['held']} of {s['cases']}"
        + (
            f" = {p:.3f} ± {math.sqrt(p * (1 - p) / s['cases']):.3f} (binomial SD)"
            if s["cases"]
            else ""
        )
        + " (target 56–80 % of 60).",
        "",
        *per_parameter(results),
        "",
        f"{seconds:.0f} s per seed (one core: render, track, fit).",
        "",
    ]
    return "\n".join(lines)


def run(n: int, workers: int = 2) -> tuple[list[dict], float]:
    start = time.perf_counter()
    results = []
    with ProcessPoolExecutor(workers) as pool:
        for r in pool.map(one_seed, range(n)):
            results.append(r)
            print(f"rendered-b: seed {r['seed']}: {r['status'][:60]}", flush=True)
    return results, (time.perf_counter() - start) * workers / n


def main(argv=None) -> int:
    from tests.benchmarks.coverage_study import assemble

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("reports", nargs="?", default="reports")
    p.add_argument("-n", type=int, default=20)
    p.add_argument(
        "--from-json",
        type=float,
        metavar="SECONDS",
        help="rewrite the report from rendered-b.json (SECONDS per seed, as measured)",
    )
    args = p.parse_args(argv)
    reports = Path(args.reports)
    folder = reports / "fitting" / "coverage"
    if args.from_json is not None:
        results, seconds = json.loads((folder / "rendered-b.json").read_text()), args.from_json
    else:
        results, seconds = run(args.n)
        write_text(folder / "rendered-b.json", json.dumps(results, indent=1))
    write_text(folder / "rendered-b.md", report(results, seconds))
    print(assemble(reports))
    return 0


if __name__ == "__main__":
    sys.exit(main())
