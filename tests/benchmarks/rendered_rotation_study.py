"""Fit (b) on rendered touching-pair scenes → reports/fitting/coverage/rendered-b.md.

Issue 15's scene (:data:`SCENE`: λ = 0.8, γ = 0.05, μf = 0.22, β0 = −24°, ξL = 0.045,
θ0 = 18°, closure "consistent", ξS = 0.009, ΦL = 30°; 200 × 160 px at 5 frames/s,
shading, blur 0.8 px, vignetting, noise σ 3), rendered with ``sedtrack simulate`` for
each noise seed, tracked with ``sedtrack track`` (whatever tracker this checkout has)
and fitted as ``sedtrack run`` fits (b) (:func:`sedtrack.fits.contact_fits.rotation_fit`:
θ0 measured, AR(1) errors, β0's profile, the tracked angles' scale error and θ0's
uncertainty in the intervals).  ``make coverage`` runs it after the table-level
studies (``python -m tests.benchmarks.rendered_rotation_study reports [-n N]``; with
``--keep DIR`` each seed's tables are kept, and a seed kept there before is fitted again
without rendering or tracking it); the time a seed takes is at the end of the section.
Each seed's tracking is checked against its truth (:func:`tracking_check`).

The acceptance (issue 15): every seed fits; β0 within 0.1°, μf within 0.01, ξL within
1 %; the 68.3 % intervals hold the truth in 56–80 % of the 3 × 20 cases.
"""

from __future__ import annotations

import argparse
import json
import math
import re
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


#: The files of a tracked seed kept for a refit (``--keep``): the scene, its truth, the
#: tracked pair table and the views' tracks.
KEPT = ("scene.toml", "truth.csv", "pair.csv", "tracks.csv")


def track_seed(seed: int, work: Path) -> Path:
    """Render and track one seed in ``work``; the folder of its kept files (:data:`KEPT`)."""
    import tomli_w

    from sedtrack.cli import main

    scene = work / "scene.toml"
    scene.write_text(tomli_w.dumps({**SCENE, "seed": seed}))
    folder = work / "pair"
    assert main(["simulate", str(scene), "-o", str(folder)]) == 0
    assert main(["track", str(folder)]) == 0
    for name in ("truth.csv",):
        shutil.copy(folder / name, work / name)
    for name in ("pair.csv", "tracks.csv"):
        shutil.copy(folder / "sedtrack" / name, work / name)
    return work


def angle_scales(pair, truth) -> tuple[float, float]:
    """(scale − 1 of φ1, of φ2) over the contact: the slope of the tracked angle against
    the true one, less 1, on the usable rows after ``contact_s`` and short of θ = 90°
    (pair tables as :func:`sedtrack.files.schema.load_pair` reads them); NaN with fewer
    than 20 such rows."""
    import pandas as pd

    from sedtrack.files.quality import usable

    m = pd.merge_asof(
        pair.sort_values("t"),
        truth.drop_duplicates("t").sort_values("t"),
        on="t",
        suffixes=("", "_t"),
        direction="nearest",
    )
    ok = np.asarray(usable(m, "phi1")) & np.isfinite(m.phi1) & np.isfinite(m.phi2)
    ok &= (m.t > SCENE["motion"]["contact_s"]) & (m.theta_t < math.pi / 2 - 1e-3)
    if ok.sum() < 20:
        return (np.nan, np.nan)
    g = m[ok]
    return tuple(float(np.polyfit(g[c + "_t"], g[c], 1)[0] - 1) for c in ("phi1", "phi2"))


def tracking_check(kept: Path) -> dict:
    """How one seed tracked, against its truth: the RMS error of the line of centres
    (µm, every row with both centres), the rows whose tracked line of centres lies
    nearer the true one reversed (identities swapped), the smallest radius a view
    fitted (px), and the angles' scale errors (:func:`angle_scales`)."""
    import pandas as pd

    from sedtrack.files.schema import load_pair

    tracked, truth = load_pair(kept / "pair.csv"), load_pair(kept / "truth.csv")
    both = tracked.merge(truth, on="t", suffixes=("", "_t"))
    d = both[["x1", "y1", "z1"]].to_numpy() - both[["x2", "y2", "z2"]].to_numpy()
    d_true = both[["x1_t", "y1_t", "z1_t"]].to_numpy() - both[["x2_t", "y2_t", "z2_t"]].to_numpy()
    ok = np.isfinite(d).all(axis=1)
    err = np.linalg.norm(d[ok] - d_true[ok], axis=1)
    swapped = int((np.linalg.norm(d[ok] + d_true[ok], axis=1) < err).sum())
    tracks = kept / "tracks.csv"  # absent from a seed kept before the check existed
    r = pd.read_csv(tracks)["r_px"].to_numpy(float) if tracks.is_file() else np.array([np.nan])
    s1, s2 = angle_scales(tracked, truth)
    return {
        "rows": int(ok.sum()),
        "centres_rms_um": float(np.sqrt(np.mean(err**2)) * 1e6) if ok.any() else float("nan"),
        "swapped": swapped,
        "min_radius_px": float(np.nanmin(r)) if np.isfinite(r).any() else float("nan"),
        "phi1_scale": s1,
        "phi2_scale": s2,
    }


def one_seed(seed: int, keep: Path | None = None) -> dict:
    """Render, track and fit one seed: the tracking check, the fit's values, intervals
    and status.  With ``keep``, the kept files (:data:`KEPT`) are copied to
    ``keep/seed-N/``, and a seed already kept there is fitted again without rendering
    or tracking it."""
    if keep is not None and _is_kept(keep / f"seed-{seed}"):
        kept = keep / f"seed-{seed}"
        return {**fit_seed(seed, kept), "tracking": tracking_check(kept)}
    work = Path(tempfile.mkdtemp(prefix=f"rendered-b-{seed}-"))
    try:
        kept = track_seed(seed, work)
        if keep is not None:
            dest = keep / f"seed-{seed}"
            dest.mkdir(parents=True, exist_ok=True)
            for name in KEPT:
                shutil.copy(kept / name, dest / name)
        return {**fit_seed(seed, kept), "tracking": tracking_check(kept)}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _is_kept(folder: Path) -> bool:
    """True when ``folder`` holds a tracked seed (tracks.csv may be missing: kept before
    the tracking check)."""
    return all((folder / k).is_file() for k in KEPT if k != "tracks.csv")


def fit_seed(seed: int, kept: Path) -> dict:
    """Fit (b) on one seed's tracked pair table (in ``kept``, :data:`KEPT`), as
    ``sedtrack run`` fits it."""
    from sedtrack.files.quality import usable
    from sedtrack.files.schema import load_pair
    from sedtrack.fits.contact_fits import rotation_fit
    from sedtrack.fits.settings import ContactSettings, RotationSettings
    from sedtrack.scenes.scene import read_scene

    pair = load_pair(kept / "pair.csv")
    known = read_scene(kept / "scene.toml").pair_scales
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
    out["systematics"] = [n for n in res.notes if n.startswith("systematic")]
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


#: A systematic note of fit (b) (sedtrack.fits.rotations): its source, 1σ and effects.
SYSTEMATIC = re.compile(
    r"systematic, (?P<source>.+?) \(±(?P<size>[0-9.e+-]+) ?[%°]\): β0 (?P<beta0_deg>[0-9.e+-]+)°, "
    r"μf (?P<mu_f>[0-9.e+-]+), ξL (?P<xi_L>[0-9.e+-]+)"
)


def at_angle_scales(r: dict, sigmas: tuple[float, float]) -> dict:
    """Seed ``r``'s 68.3 % intervals had the fit been told the angle-scale errors
    ``sigmas`` (φ1, φ2; fractions): each angle-scale source's recorded shifts scaled by
    the ratio of the sizes (first-order propagation, as :func:`sedtrack.fits.rotations.
    systematic_shifts` makes them, is linear in the size), the other sources as recorded,
    in quadrature with the statistical interval (:func:`sedtrack.fits.engine.
    with_systematics`).  The notes round each shift to 2 figures."""
    shifts = {name: [] for name in TRUTH}
    for note in r["systematics"]:
        m = SYSTEMATIC.match(note)
        if m is None:
            raise ValueError(f"seed {r['seed']}: unreadable systematic note {note!r}")
        factor = 1.0
        for k, new in enumerate(sigmas):
            if m["source"] == f"angle scale of phi{k + 1}":
                factor = new / (float(m["size"]) / 100)
        for name in TRUTH:
            shifts[name].append(factor * float(m[name]))
    out = {}
    for name in TRUTH:
        e, sys = r[name], math.hypot(*shifts[name]) if shifts[name] else 0.0
        out[name] = {
            "value": e["value"],
            "lower": e["value"] - math.hypot(e["value"] - e["stat_lower"], sys),
            "upper": e["value"] + math.hypot(e["stat_upper"] - e["value"], sys),
        }
    return out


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


def angle_scale_lines(results: list[dict]) -> list[str]:
    """The tracked angles' scale errors over the seeds (the measurement behind fit (b)'s
    default, :data:`sedtrack.fits.settings.ANGLE_SCALE_SIGMA`), and the coverage of the
    intervals at that default (:func:`at_angle_scales`)."""
    from sedtrack.fits.settings import ANGLE_SCALE_SIGMA

    checked = [r["tracking"] for r in results if "tracking" in r]
    lines = []
    for k in (1, 2):
        v = np.array([t[f"phi{k}_scale"] for t in checked], dtype=float)
        v = v[np.isfinite(v)]
        if v.size > 1:
            lines.append(
                f"- φ{k}'s tracked scale − 1 over the contact ({v.size} seeds): mean "
                f"{v.mean():+.2e}, SD {v.std(ddof=1):.2e}, RMS {np.sqrt(np.mean(v**2)):.2e}; "
                f"fit (b)'s default 1σ {ANGLE_SCALE_SIGMA[k - 1]:g}."
            )
    fitted = [r for r in results if r["status"] == "converged" and "systematics" in r]
    if fitted:
        held = {name: 0 for name in TRUTH}
        for r in fitted:
            for name, e in at_angle_scales(r, ANGLE_SCALE_SIGMA).items():
                held[name] += e["lower"] <= TRUTH[name] <= e["upper"]
        total, n = sum(held.values()), len(fitted) * len(TRUTH)
        told = sorted(
            {
                f"{m['source'].removeprefix('angle scale of ')} ±{m['size']} %"
                for r in fitted
                for m in map(SYSTEMATIC.match, r["systematics"])
                if m and m["source"].startswith("angle scale")
            }
        )
        lines.append(
            f"- The fits above were told {', '.join(told) or 'no angle scale'}.  "
            f"At that default (φ1 {ANGLE_SCALE_SIGMA[0]:g}, φ2 {ANGLE_SCALE_SIGMA[1]:g}; "
            "the recorded angle-scale shifts scaled to it, :func:`at_angle_scales`) the "
            f"68.3 % intervals hold the truth in {total} of {n} = {total / n:.3f} ± "
            f"{math.sqrt(total / n * (1 - total / n) / n):.3f} ("
            + ", ".join(f"{name} {k}/{len(fitted)}" for name, k in held.items())
            + ")."
        )
    return lines


def report(results: list[dict], seconds: float) -> str:
    s = summarise(results)
    p = s["held"] / s["cases"] if s["cases"] else float("nan")
    lines = [
        "## Fit (b) on rendered scenes (issue 15's touching pair)",
        "",
        " ".join(__doc__.split("\n\n")[1].split()),
        "",
        "| seed | line of centres RMS (µm) | swapped rows | smallest radius (px) | status | "
        "usable rows | θ0 (deg) | β0 (deg) [68.3 %] | μf [68.3 %] | ξL [68.3 %] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        cells = []
        for name in TRUTH:
            e = r.get(name)
            cells.append(f"{e['value']:.4g} [{e['lower']:.4g}, {e['upper']:.4g}]" if e else "—")
        th0 = f"{r['theta0_deg']:.3f}" if "theta0_deg" in r else "—"
        status = r["status"] if len(r["status"]) < 90 else r["status"][:87] + "…"
        t = r.get("tracking")
        tracked = (
            f"{t['centres_rms_um']:.3g} | {t['swapped']} | {t['min_radius_px']:.3g}"
            if t
            else "— | — | —"
        )
        lines.append(
            f"| {r['seed']} | {tracked} | {status} | {r['usable rows']} | {th0} | "
            + " | ".join(cells)
            + " |"
        )
    checked = [r["tracking"] for r in results if "tracking" in r]
    clean = sum(t["swapped"] == 0 and not t["min_radius_px"] <= 0 for t in checked)
    unkept = sum(not np.isfinite(t["min_radius_px"]) for t in checked)
    lines += [
        "",
        f"Tracking: {clean} of {len(checked)} seeds with no row whose identities are swapped "
        "and no radius ≤ 0 (the line of centres against the truth; "
        ":func:`tracking_check`)"
        + (f"; the radii of {unkept} seeds were not kept (nan)" if unkept else "")
        + "."
        if checked
        else "Tracking: not checked against the truth in this run.",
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
        *angle_scale_lines(results),
        "",
        f"{seconds:.0f} s per seed (one core: render, track, fit).",
        "",
    ]
    return "\n".join(lines)


def run(
    n: int, workers: int = 2, keep: Path | None = None, partial: Path | None = None
) -> tuple[list[dict], float]:
    """Seeds 0 … n − 1 (:func:`one_seed`); each result is also written to ``partial``
    (a JSON list) as it arrives, so an interrupted run keeps the seeds it finished."""
    start = time.perf_counter()
    results = []
    with ProcessPoolExecutor(workers) as pool:
        for r in pool.map(one_seed, range(n), [keep] * n):
            results.append(r)
            print(f"rendered-b: seed {r['seed']}: {r['status'][:60]}", flush=True)
            if partial is not None:
                write_text(partial, json.dumps(results, indent=1))
    return results, (time.perf_counter() - start) * workers / n


def refit(kept: Path, n: int, workers: int = 2) -> list[dict]:
    """:func:`fit_seed` and :func:`tracking_check` on seeds 0 … n − 1 kept in
    ``kept/seed-N/``."""
    folders = [kept / f"seed-{seed}" for seed in range(n)]
    missing = [str(f) for f in folders if not _is_kept(f)]
    if missing:
        raise SystemExit(f"--refit: {', '.join(missing)} lack one of {', '.join(KEPT[:3])}")
    with ProcessPoolExecutor(workers) as pool:
        fits = list(pool.map(fit_seed, range(n), folders))
    return [{**f, "tracking": tracking_check(k)} for f, k in zip(fits, folders, strict=True)]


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
    p.add_argument(
        "--keep",
        type=Path,
        metavar="DIR",
        help="keep each seed's scene, truth and tracked tables in DIR/seed-N/",
    )
    p.add_argument(
        "--refit",
        type=Path,
        metavar="DIR",
        help="fit again the seeds kept in DIR/seed-N/ by --keep (no rendering or tracking; "
        "give --seconds)",
    )
    p.add_argument(
        "--seconds", type=float, help="with --refit: the seconds per seed measured when kept"
    )
    args = p.parse_args(argv)
    reports = Path(args.reports)
    folder = reports / "fitting" / "coverage"
    if args.refit is not None:
        if args.seconds is None:
            p.error("--refit needs --seconds (per seed, as measured when the seeds were kept)")
        results, seconds = refit(args.refit, args.n), args.seconds
        write_text(folder / "rendered-b.json", json.dumps(results, indent=1))
    elif args.from_json is not None:
        results, seconds = json.loads((folder / "rendered-b.json").read_text()), args.from_json
    else:
        results, seconds = run(args.n, keep=args.keep, partial=folder / "rendered-b.partial.json")
        write_text(folder / "rendered-b.json", json.dumps(results, indent=1))
    write_text(folder / "rendered-b.md", report(results, seconds))
    print(assemble(reports))
    return 0


if __name__ == "__main__":
    sys.exit(main())
