"""The accuracy knob (``--accuracy fast|default|reference``) per stage: error against time.

``python -m tests.benchmarks.knob_report [reports]`` writes ``reports/accuracy/knob.md``
and beside it one plot per stage, ``knob_tracking.png``, ``knob_mobility.png``,
``knob_ensemble.png`` and ``knob_fit.png`` (error against time on log axes, the three
levels marked), each level run in this process, one after the other, with its time as a
ratio to ``default``'s in the same run (CPU time of this process).  Each
error is against something the knob does not touch:

* tracking: ``data_samples/pair_clean`` (a rendered pair) tracked at each level
  (:func:`sedtrack.pipeline.steps.track_into`); RMS of the four centre coordinates x1, z1,
  x2, z2 against the scene's truth (``truth.csv``, exact), in side-camera pixels;
* mobility path: one encounter of the contact model (figure 4's pair, θ0 = 10°, β0 = 0)
  with the level's provider (:func:`sedtrack.cli.model.mobility_provider`); largest
  |Δξ|/ξ along the path against the reference series solved at tolerances 100 times
  tighter (for ``reference`` itself that tighter solve is its only reference, so its error
  is the integrator's);
* ensemble grid: ⟨ξ(θ)⟩ of eq. (5.1) at figure 15's parameters on the fast path from the
  16 × 16 grid of fit.toml's default, at each level (:func:`sedtrack.files.accuracy.grid`),
  against the converged 96 × 96 grid; largest |Δ⟨ξ⟩|/⟨ξ⟩ over θ;
* fit (b): ``data_samples/pair_contact`` tracked once, then fitted at each level with
  data_samples/fit.toml (:func:`sedtrack.api.fit_rotations`); the largest of |Δμf|/μf,
  |ΔξL|/ξL and |Δβ0|/ΦL against the scene's truth (``truth.json``).
"""

from __future__ import annotations

import math
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.files.accuracy import LEVELS, grid
from sedtrack.files.experiment import read_experiment
from sedtrack.files.schema import load_pair

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "data_samples"
#: The figure-15 parameters of the ensemble stage (reports/accuracy/ensembles.md's).
FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=29.0, gamma=0.02, lam=1.0, mu_f=0.25)
#: θ of the ensemble stage: those where ⟨ξ⟩ has converged by 64² (at 22°, with few θ0
#: nodes below it, it moves by 5 % from 32² to 64², reports/accuracy/ensembles.md).
THETA_DEG = (48.0, 70.0, 86.0, 90.0)
BASE_GRID, CONVERGED_GRID = 16, 96
#: The rendered pairs tracked: a clean one and the camcorder (shaded, blurred, interlaced).
TRACKED = ("pair_clean", "pair_camcorder")


def _timed(fn):
    """(fn(), CPU seconds of this process, wall seconds)."""
    cpu, wall = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - cpu, time.perf_counter() - wall


def centre_rms_px(pair: pd.DataFrame, truth: pd.DataFrame, side) -> tuple[float, int]:
    """RMS of x1, z1, x2, z2 of ``pair`` against ``truth`` (both internal tables) in the
    ``side`` camera's column pixels, and the rows matched (the same frame: pair.csv
    stores t to the millisecond)."""
    both = pd.merge_asof(
        pair.sort_values("t"),
        truth.sort_values("t"),
        on="t",
        suffixes=("", "_true"),
        direction="nearest",
        tolerance=0.5 / side.frame_rate_hz,
    ).dropna(subset=["x1", "x1_true"])
    d = np.concatenate([both[c] - both[f"{c}_true"] for c in ("x1", "z1", "x2", "z2")])
    return float(np.sqrt(np.nanmean(d**2)) * side.scale_px_per_m[0]), len(both)


def tracking_stage(work: Path, sample: str) -> dict:
    """Each level: (centre RMS in side px against truth.csv, CPU s, wall s, rows)."""
    from sedtrack.pipeline.steps import accuracy_settings, track_into

    folder = work / sample
    shutil.copytree(SAMPLES / sample, folder)
    truth = load_pair(folder / "truth.csv")
    side = next(c for c in read_experiment(folder).cameras if c.name == "side")
    out = {}
    for level in LEVELS:
        dest = work / f"{sample}_{level}"
        dest.mkdir()
        _, cpu, wall = _timed(lambda d=dest, lv=level: track_into(folder, d, accuracy_settings(lv)))
        rms, rows = centre_rms_px(load_pair(dest / "pair.csv"), truth, side)
        out[level] = (rms, cpu, wall, rows)
    return out


def mobility_stage() -> dict:
    """Each level: (error of the events' ξ and T, CPU s, wall s).

    ``fast`` and ``default`` against the reference series at the same tolerances (the
    mobility path's own error); ``reference`` against the reference series solved at
    tolerances 100 times tighter (the integrator's error, all it has)."""
    from sedtrack.cli.model import mobility_provider
    from sedtrack.model import hydrodynamics
    from sedtrack.model.contact.params import ContactParams
    from sedtrack.model.contact.simulate import simulate

    params = ContactParams(
        lam=1.0,
        gamma=0.02,
        xi_L=0.06,
        xi_S=0.012,
        phi_L=math.radians(45),
        mu_f=0.15,
        closure="paper",
    )

    def solve(provider, rtol=1e-8, atol=1e-11):
        return simulate(params, math.radians(10), 0.0, provider=provider, rtol=rtol, atol=atol)

    def error(run, ref):
        a, b = run.events, ref.events
        if list(a["label"]) != list(b["label"]):
            return float("inf")  # another sequence of events
        dxi = np.abs(a["xi"].to_numpy() / b["xi"].to_numpy() - 1)
        dt = np.abs(a["T"].to_numpy() - b["T"].to_numpy()) / float(b["T"].iloc[-1])
        return float(max(dxi.max(), dt.max()))

    solve(None)  # the fast path's table built (or read from its cache) outside the timing
    same = solve(hydrodynamics)
    tight = solve(hydrodynamics, 1e-10, 1e-13)
    out = {}
    for level in LEVELS:
        run, cpu, wall = _timed(lambda lv=level: solve(mobility_provider(lv)))
        ref = tight if level == "reference" else same
        out[level] = (error(run, ref), cpu, wall, len(run.events))
    return out


def ensemble_stage() -> dict:
    """Each level: (largest |Δ⟨ξ⟩|/⟨ξ⟩ against the converged grid, CPU s, wall s)."""
    from sedtrack.model.contact.params import ContactParams
    from sedtrack.model.encounter.ensemble import sample_separations

    params = ContactParams(**{**FIG15, "phi_L": math.radians(FIG15["phi_L"])}, closure="paper")
    theta = np.radians(THETA_DEG)

    def mean(n):
        return sample_separations(params, theta, n, n, method="fast").mean

    mean(4)  # tables built outside the timing
    best = mean(CONVERGED_GRID)
    out = {}
    for level in LEVELS:
        n = grid(level, BASE_GRID)
        m, cpu, wall = _timed(lambda n=n: mean(n))
        out[level] = (float(np.nanmax(np.abs(m / best - 1))), cpu, wall, n)
    return out


def fit_stage(work: Path) -> dict:
    """Each level: (largest relative error of μf, ξL, β0 against truth.json, CPU s, wall s)."""
    import json

    import sedtrack
    from sedtrack.pipeline.steps import track_into

    folder = work / "pair_contact"
    shutil.copytree(SAMPLES / "pair_contact", folder)
    dest = work / "tracked_contact"
    dest.mkdir()
    track_into(folder, dest, {})
    pair = load_pair(dest / "pair.csv")
    truth = json.loads((folder / "truth.json").read_text())
    out = {}
    for level in LEVELS:
        res, cpu, wall = _timed(
            lambda lv=level: sedtrack.fit_rotations(
                pair, SAMPLES / "fit.toml", lam=truth["lambda"], gamma=truth["gamma"], accuracy=lv
            )
        )
        phi = truth["phi_L_deg"]  # β0 and β0 ± ΦL are one bump arrangement: the fold
        d = (math.degrees(res["beta0"].value) - truth["beta0_deg"]) % phi
        errors = (
            abs(res["mu_f"].value / truth["mu_f"] - 1),
            abs(res["xi_L"].value / truth["xi_L"] - 1),
            min(d, phi - d) / phi,
        )
        b = res["beta0"]
        width = math.degrees(b.upper - b.lower)
        out[level] = (float(max(errors)), cpu, wall, (*errors, width, b.method))
    return out


def plot(title: str, error_label: str, series: dict, path: Path) -> None:
    """Error against time (ratio to default) on log axes, each level marked and labelled;
    ``series``: name -> {level: (error, CPU s, ...)}, one line each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, NullFormatter

    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    every_r, every_e = [], []
    for k, (name, results) in enumerate(series.items()):
        base = results["default"][1]
        ratios = [results[lv][1] / base for lv in LEVELS]
        errors = [max(results[lv][0], 1e-16) for lv in LEVELS]
        every_r += ratios
        every_e += errors
        ax.plot(ratios, errors, "-", color="0.7", zorder=1, label=None)
        if len(series) > 1:
            ax.annotate(
                name,
                (ratios[-1], errors[-1]),
                textcoords="offset points",
                xytext=(6, -12),
                color="0.4",
                fontsize=8,
            )
        for j, (lv, r, e, c) in enumerate(
            zip(LEVELS, ratios, errors, ("C0", "C1", "C3"), strict=True)
        ):
            ax.scatter([r], [e], color=c, zorder=2, s=40, marker="os"[k % 2])
            ax.annotate(
                lv,
                (r, e),
                textcoords="offset points",
                xytext=(6, 4 + 8 * (j == 1)),
                color=c,
                fontsize=9,
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    lo, hi = min(every_r) / 1.6, max(every_r) * 1.6
    ax.set_xlim(lo, hi)
    ax.set_xticks([x for x in (0.125, 0.25, 0.5, 1, 2, 4, 8, 16, 32) if lo <= x <= hi])
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_ylim(min(every_e) / 3, max(every_e) * 3)
    ax.set_xlabel("CPU time / default's (same run)")
    ax.set_ylabel(error_label)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _row(level: str, res: tuple, base: float, detail: str) -> str:
    err, cpu, wall, _ = res
    return f"| {level} | {err:.2e} | {cpu:.2f} | {wall:.2f} | {cpu / base:.2f} | {detail} |"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0] if argv else "reports")
    folder = root / "accuracy"
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        stages = {
            "tracking": {s: tracking_stage(work, s) for s in TRACKED},
            "mobility": mobility_stage(),
            "ensemble": ensemble_stage(),
            "fit": fit_stage(work),
        }
    load = os.getloadavg()[0]
    lines = [
        "## The accuracy knob: what each setting costs and gains",
        "",
        f"Generated by `python -m tests.benchmarks.knob_report` on {platform.machine()}, "
        f"{os.cpu_count()} cores shared with other work (load average {load:.1f} at the "
        f"end), Python {platform.python_version()}.  Do not edit.",
        "",
        "`--accuracy fast|default|reference` on `sedtrack run`, `track`, `ensemble` and "
        "`model` (and `accuracy=` in the Python face) sets every costly step at once; "
        "`sedtrack/files/accuracy.py` defines what each level sets, `default` changes "
        "nothing.  Each plot puts the three levels of one stage on error against time: "
        "the time is this process's CPU time as a ratio to `default`'s, measured one after "
        "the other in the same run; each error is against something the knob does not "
        "touch (below each plot).  The detailed studies of each stage follow these plots.",
        "",
    ]
    tracks, m, e, f = (stages[k] for k in ("tracking", "mobility", "ensemble", "fit"))
    t, cam = tracks["pair_clean"], tracks["pair_camcorder"]

    def ratio(res, level):
        return res[level][1] / res["default"][1]

    advice = {
        "tracking": (
            "Tracking (`run`, `track`): each camera's background `level` (`fast`: every "
            "frame re-fitted from the predicted circles), or experiment.toml's, `auto` "
            "(`default` and `reference`).",
            "Centre RMS of x1, z1, x2, z2 against the rendered truth (truth.csv) of "
            "data_samples/pair_clean (circles) and pair_camcorder (shaded, blurred, "
            "interlaced; squares), side px.",
            f"On both samples `auto` already chooses one level per sphere, so every level "
            f"tracks alike ({t['fast'][0]:.2g} and {cam['fast'][0]:.2g} px; `fast` in "
            f"{ratio(t, 'fast'):.2f}× and {ratio(cam, 'fast'):.2f}× default's time); "
            "`fast` saves time only on footage where `auto` chose the per-pixel background, "
            "and costs accuracy there if that background has structure.  There is no more "
            "exact tracking than `auto`'s choice: forced on pair_camcorder, the per-pixel "
            "background lost both spheres in every frame of the top view (they stay in one "
            "place), so `reference` keeps `auto`.",
        ),
        "mobility": (
            "Mobility path (`model`): the fast path (per-λ interpolants, `fast` and "
            "`default`) or the reference series at every gap (`reference`).",
            "Largest of |Δξ|/ξ and |ΔT|/T_end at the events of one encounter (figure 4's "
            "pair, θ0 = 10°): `fast` and `default` against the reference series at the same "
            "solver tolerances (the mobility path's own error), `reference` against itself at "
            "tolerances 100 times tighter (the integrator's).",
            f"The fast path's error, {m['default'][0]:.2g}, is below the integrator's own "
            f"({m['reference'][0]:.2g}), and `reference` took {ratio(m, 'reference'):.2f}× "
            "the time.  Keep `default`; `reference` is for checking a result against the "
            "series, not for production.",
        ),
        "ensemble": (
            f"Ensemble grid (`ensemble`, fit (c) in `run`): half ({grid('fast', BASE_GRID)}²),"
            f" as given ({BASE_GRID}², fit.toml's default) or twice "
            f"({grid('reference', BASE_GRID)}²) the θ0 and β0 nodes of eq. (5.1).",
            f"Largest relative error of ⟨ξ(θ)⟩ (θ = {', '.join(f'{x:g}' for x in THETA_DEG)}"
            f"°) against the {CONVERGED_GRID}² grid, fast path, figure 15's parameters.",
            f"`fast` is {e['fast'][0]:.1%} off the converged grid in {ratio(e, 'fast'):.2f}× "
            f"default's time, `default` {e['default'][0]:.1%} and `reference` "
            f"{e['reference'][0]:.1%} in {ratio(e, 'reference'):.2f}×.  "
            + (
                "`reference` is worth its time when a fit must not be limited by the grid; "
                if e["reference"][0] < e["default"][0] / 2
                else "Beyond the default grid the error against the 96² grid no longer falls, "
                "so `reference` buys little here; "
            )
            + "use `fast` to explore, and `default` to fit measured ξ0, whose scatter is "
            "a few per cent.",
        ),
        "fit": (
            "Fit (b) in `run`: one local fit with covariance intervals (`fast`), fit.toml's "
            "`beta0_starts` and `profile` (`default`), twice the starts with profiles of "
            "β0, μf and ξL (`reference`).",
            "Largest of |Δμf|/μf, |ΔξL|/ξL, |Δβ0|/ΦL against the scene's truth "
            "(data_samples/pair_contact, tracked once, fitted with data_samples/fit.toml).",
            f"The fitted values agree at every level (errors {f['fast'][0]:.2g}, "
            f"{f['default'][0]:.2g}, {f['reference'][0]:.2g}: the tracking noise, not the "
            f"knob); `fast` took {ratio(f, 'fast'):.2f}× and `reference` "
            f"{ratio(f, 'reference'):.2f}× default's time.  What changes is the intervals: "
            "use `fast` to look, `default` for the β0 interval (its χ² is kinked), "
            "`reference` when μf's and ξL's intervals must be profile intervals too.",
        ),
    }
    labels = {
        "tracking": "centre RMS vs truth (px)",
        "mobility": "max |Δξ|/ξ, |ΔT|/T at events",
        "ensemble": "max |Δ⟨ξ⟩|/⟨ξ⟩ vs 96² grid",
        "fit": "max rel. error vs truth",
    }
    details = {
        "tracking": lambda lv, name: f"{name}, {tracks[name][lv][3]} pair rows",
        "mobility": lambda lv, _: (
            f"{m[lv][3]} events, against the reference "
            + ("at 100× tighter tolerances" if lv == "reference" else "at the same tolerances")
        ),
        "ensemble": lambda lv, _: f"{e[lv][3]} × {e[lv][3]} grid",
        "fit": lambda lv, _: (
            "μf, ξL, β0: "
            + ", ".join(f"{x:.2g}" for x in f[lv][3][:3])
            + f"; β0 interval {f[lv][3][3]:.3g}° wide ({f[lv][3][4]})"
        ),
    }
    for stage, (what, error, text) in advice.items():
        png = folder / f"knob_{stage}.png"
        series = stages[stage] if stage == "tracking" else {stage: stages[stage]}
        plot(stage, labels[stage], series, png)
        lines += [
            f"### {stage.capitalize()}",
            "",
            f"![{stage}: error against time](accuracy/{png.name})",
            "",
            text,
            "",
            f"{what}  Error: {error}",
            "",
            "| level | error | CPU (s) | wall (s) | CPU / default | |",
            "|---|---|---|---|---|---|",
        ]
        for name, res in series.items():
            lines += [
                _row(lv, res[lv], res["default"][1], details[stage](lv, name)) for lv in LEVELS
            ]
        lines.append("")
    (folder / "knob.md").write_text("\n".join(lines).rstrip() + "\n")
    print(folder / "knob.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
