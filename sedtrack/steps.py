"""The steps ``sedtrack run`` dispatches to, one per kind of experiment folder.

Each is ``step(folder, outdir, settings) -> dict`` (see :mod:`sedtrack.batch`), writes
only into ``outdir`` and ends with the experiment's report (``report.html``):

- ``pair``: tracking (:func:`sedtrack.tracking.run.track_folder`: ``tracks.csv``,
  ``pair.csv``, ``track.json``), figure 13's fits (:func:`trajectory_fits`: Δŷ0 and
  ξ at 90°, which need only λ and γ), then the pair report (:mod:`sedtrack.pair_report`).
  Figure 14's fit is not run (see :data:`NO_ROTATION_FIT`): the report says so.
- ``plane``: tracking, the fall's pair table (:func:`plane_table_from_tracks`), then
  δ0/a by eq. (3.1) and the whole-track fits (:mod:`sedtrack.estimators`), into
  ``roughness.json``.
- ``inverted-pair``: tracking, then ξ0 by eq. (3.2) and the whole-track fits, into
  ``separation.json``.

An estimator that fails (a track outside its domain) is a warning in the report and
its reason is kept; the step fails only when no estimator succeeds.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.batch import PAIR_TABLE, member_inputs
from sedtrack.estimators import cliutil, falls, workflow
from sedtrack.estimators.formulas import Estimate
from sedtrack.fitting import FitResult
from sedtrack.io import write_csv
from sedtrack.pair_report import usable, write_pair_report
from sedtrack.report import EXPERIMENT_REPORT, Report
from sedtrack.tracking.experiment import read_setup
from sedtrack.tracking.run import track_folder
from sedtrack.trajectory_fit import fit_offset, fit_separation, relative_position

#: The files tracking writes, moved into the step's output folder.
TRACK_FILES = ("tracks.csv", PAIR_TABLE, "track.json")

#: The note every pair report carries while figure 14's fit is not run here.
NO_ROTATION_FIT = ("Figure 14's fit (β0, μf, ξL from the rotations, sedtrack.rotation_fit) is "
                   "not run: it needs ξS, ΦL and the contact angle θ0, which experiment.toml "
                   "does not hold.")


def trajectory_fits(pair: pd.DataFrame, a1: float, a2: float, lam: float, gamma: float):
    """Figure 13's fits on a pair table: [(title, FitResult or the reason it failed)].

    The noise of Δx̂ is not known beforehand: it is estimated from the residuals
    (``scale_covar``), the nominal σ only sets the χ² scale.  Δx̂ and Δẑ come from the
    table's θ and ξ (:func:`~sedtrack.trajectory_fit.relative_position`), already in
    mean radii, so the radii ``a1, a2`` (m) are not used.
    """
    good = pair[usable(pair, "xi")]
    dx, dz = relative_position(good)
    args = (dx, dz, good["xi"].to_numpy(), good["theta"].to_numpy(), lam, gamma, 1e-3)
    out = []
    for title, fn in (("Far-field offset Δŷ0 from the approach (figure 13)", fit_offset),
                      ("ln ξ at θ = 90° from the separation (figure 13)", fit_separation)):
        try:
            out.append((title, fn(*args)))
        except ValueError as err:
            out.append((title, str(err)))
    return out


def track_into(folder: Path, outdir: Path) -> dict:
    """Track ``folder`` with :func:`~sedtrack.tracking.run.track_folder` into ``outdir``.

    Returns tracking's summary; a radius hint that tracking found wrong is a warning
    in the summary's ``warnings`` list.
    """
    scratch = outdir / ".tracking"
    summary = track_folder(folder, scratch, progress=False, force=True)
    made = scratch / folder.name
    for name in TRACK_FILES:
        if (made / name).exists():
            os.replace(made / name, outdir / name)
    shutil.rmtree(scratch)
    summary["warnings"] = [
        f"{cam} view: fitted radius {r['fitted_px']:.2f} px, but radius_m × scale gives "
        f"{r['hint_px']:.2f} px: check experiment.toml"
        for cam, r in summary.get("radius", {}).items() if not r["ok"]
    ]
    return summary


def _pair_of(folder: Path, outdir: Path) -> pd.DataFrame:
    path = outdir / PAIR_TABLE
    if not path.exists():
        raise ValueError(f"{folder}: tracking wrote no pair table ({PAIR_TABLE}); "
                         "it makes one only when it tracks two spheres")
    return cliutil.load_pair(path)


def pair_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """A pair experiment: tracking, the pair table, the report."""
    tracked = track_into(folder, outdir)
    pair = _pair_of(folder, outdir)
    known = cliutil.known_values(folder)
    truth_path = folder / "truth.csv"
    truth = pd.read_csv(truth_path) if truth_path.exists() else None
    fits = trajectory_fits(pair, known.radius1_m, known.radius2_m, known.lam, known.gamma)
    summary = write_pair_report(
        outdir / EXPERIMENT_REPORT, f"Pair experiment {folder.name}", pair, known.radius1_m,
        truth, warnings=tracked["warnings"] + [NO_ROTATION_FIT],
        inputs=member_inputs(folder, outdir),
        parameters={"time offset top (s)": tracked.get("time_offset_s"),
                    "sync rms (m)": tracked.get("sync_rms_m"), **settings}, fits=fits,
    )
    for (_, res), key in zip(fits, ("offset", "ln_xi90"), strict=True):
        summary[f"{key} status"] = fit_status(res)
        if summary[f"{key} status"] == "converged":
            summary[key] = res[key].value
    return summary


def fit_status(res: FitResult | str) -> str:
    """'converged', 'at bound: NAMES', 'not converged', or 'failed: REASON' (a string)."""
    if isinstance(res, str):
        return f"failed: {res}"
    if res.at_bound:
        return f"at bound: {', '.join(res.at_bound)}"
    return "converged" if res.converged else "not converged"


def _estimates_table(estimates: list[Estimate], scale_m: float | None) -> pd.DataFrame:
    rows = []
    for e in estimates:
        row = {"method": e.method, "quantity": e.quantity, "value": e.value, "sigma": e.sigma,
               "sigma noise": e.sigma_noise, "sigma t0": e.sigma_t0}
        if scale_m is not None:
            row.update({"value (µm)": e.value * scale_m * 1e6,
                        "sigma (µm)": e.sigma * scale_m * 1e6})
        rows.append(row)
    return pd.DataFrame(rows)


def _fall_figure(t, y, t0: float, ylabel: str, log: bool) -> Figure:
    fig = Figure(figsize=(5, 3))
    ax = fig.add_subplot()
    ax.plot(t - t0, y, ".", ms=3)
    ax.axvline(0.0, color="grey", lw=0.8)
    ax.set(xlabel="t − t0 (s)", ylabel=ylabel,
           yscale="log" if log and np.size(y) else "linear")  # no usable row: no log axis
    return fig


def _estimator_step(folder: Path, outdir: Path, settings: Mapping[str, Any], *, name: str,
                    title: str, scale_m: float | None, outcome: workflow.Outcome,
                    figure: Figure, inputs: dict, warnings: list[str]) -> dict:
    """Report and ``name``.json of a :mod:`sedtrack.estimators.workflow` outcome; its summary.

    The summary has ``"<quantity> <method>"`` for each estimate (the methods of
    ``sedtrack roughness``/``separation``), the failures and the rows dropped.
    """
    estimates = list(outcome.estimates.values())
    inputs = {**inputs, **outcome.record()}
    rep = Report(f"{title} {folder.name}")
    rep.section("Estimates")
    notes = [f"estimator {m} failed: {why}" for m, why in outcome.failed.items()]
    if outcome.rows_dropped:
        notes.append(f"{outcome.rows_dropped} of {outcome.rows_used + outcome.rows_dropped} "
                     "rows dropped (unusable quality flags or no value)")
    for w in warnings + notes:
        rep.warning(w)
    if estimates:
        rep.table(_estimates_table(estimates, scale_m), "Estimates with their 1σ")
        cliutil.write_results(outdir, name, outcome.estimates, scale_m, inputs)
    rep.figure(figure, "The fall after the inversion instant t0")
    rep.provenance(member_inputs(folder, outdir), {**inputs, **settings})
    rep.write(outdir / EXPERIMENT_REPORT)
    if not estimates:
        raise ValueError("no estimator succeeded: " + "; ".join(
            f"{m}: {why}" for m, why in outcome.failed.items()))
    summary = {f"{e.quantity} {method}": e.value for method, e in outcome.estimates.items()}
    summary["estimators failed"] = len(outcome.failed)
    summary["rows dropped"] = outcome.rows_dropped
    return summary


def plane_table_from_tracks(folder: Path, outdir: Path) -> pd.DataFrame:
    """The pair table of a sphere-plane fall from the side camera's track of sphere 1.

    Tracking writes a pair table only for two spheres; a plane fall has one, so its
    centre is placed in the world here with the side camera's geometry
    (:meth:`sedtrack.tracking.fuse.View.world`; t is container time + the camera's
    offset), in the :data:`sedtrack.schema.PAIR` columns the estimators read, with the
    track's quality flags.
    """
    view = read_setup(folder).cameras["side"].view
    tr = pd.read_csv(outdir / "tracks.csv")
    side = tr[(tr["camera"] == "side") & (tr["sphere"] == 1)].sort_values("t")
    x, z = view.world(side["x_px"].to_numpy(), side["y_px"].to_numpy())
    table = falls.plane_table(side["t"].to_numpy() + view.time_offset_s, z,
                              float(np.nanmedian(x)))
    return table.assign(x1=x, quality=side["quality"].to_numpy().astype(np.int64))


def plane_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """A sphere-plane fall: tracking, then δ0/a by eq. (3.1) and the whole-track fits
    (:func:`sedtrack.estimators.workflow.roughness`, as ``sedtrack roughness`` runs them)."""
    tracked = track_into(folder, outdir)
    table = plane_table_from_tracks(folder, outdir)
    write_csv(outdir / PAIR_TABLE, table)
    known = cliutil.known_values(folder)
    a = cliutil.pick("the sphere radius", None, known.radius1_m, "radius_m")
    t0 = cliutil.pick("the inversion instant t0", None, known.t0_s, "inversion_s")
    s0 = cliutil.pick("the uncertainty of t0", None, known.sigma_t0_s, "a side camera")
    outcome = workflow.roughness(table, a, t0, s0)
    t, z, _ = workflow.usable_track(table, "z1")
    return _estimator_step(
        folder, outdir, settings, name="roughness", title="Sphere–plane fall", scale_m=a,
        outcome=outcome, figure=_fall_figure(t, z, t0, "z1 (m)", log=False),
        inputs={"radius_m": a, "t0_s": t0, "sigma_t0_s": s0, "noise_m": None,
                "u0_m_s": None}, warnings=tracked["warnings"])


def inverted_pair_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """An inverted pair: tracking, then ξ0 by eq. (3.2) and the whole-track fits
    (:func:`sedtrack.estimators.workflow.separation`, as ``sedtrack separation`` runs them)."""
    tracked = track_into(folder, outdir)
    table = _pair_of(folder, outdir)
    known = cliutil.known_values(folder)
    t0 = cliutil.pick("the inversion instant t0", None, known.t0_s, "inversion_s")
    s0 = cliutil.pick("the uncertainty of t0", None, known.sigma_t0_s, "a side camera")
    a1, a2 = known.radius1_m, known.radius2_m
    scale = (a1 + a2) / 2.0 if a1 is not None and a2 is not None else None
    outcome = workflow.separation(table, t0, s0, lam=known.lam, gamma=known.gamma)
    t, xi, _ = workflow.usable_track(table, "xi")
    return _estimator_step(
        folder, outdir, settings, name="separation", title="Inverted pair", scale_m=scale,
        outcome=outcome, figure=_fall_figure(t, np.clip(xi, 1e-6, None), t0, "ξ", log=True),
        inputs={"t0_s": t0, "sigma_t0_s": s0, "xi1": workflow.XI1, "xi2": workflow.XI2,
                "radii_m": [a1, a2], "noise": None}, warnings=tracked["warnings"])


#: The registry of :func:`sedtrack.batch.default_steps`.
STEPS = {"pair": pair_step, "plane": plane_step, "inverted-pair": inverted_pair_step}
