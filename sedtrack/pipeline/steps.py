"""The steps ``sedtrack run`` dispatches to, one per kind of experiment folder.

Each is ``step(folder, outdir, settings) -> dict`` (see :mod:`sedtrack.pipeline.batch`), writes
only into ``outdir`` and ends with the experiment's report (``report.html``):

- ``pair``: tracking (:func:`sedtrack.tracking.run.track_folder`: ``tracks.csv``,
  ``pair.csv``, ``track.json``), figure 13's fits (:func:`trajectory_fits`: Δŷ0 and
  ξ at 90°, which need only λ and γ), figure 14's fit (b) on the rotations
  (:func:`sedtrack.fits.contact_fits.rotation_fit`, with the ``[contact]`` and ``[rotations]``
  sections of the fit settings, :mod:`sedtrack.fits.settings`; absent settings skip it,
  saying why), then the pair report (:mod:`sedtrack.reporting.pair`) and ``fits.json``.
- ``plane``: tracking, the fall's pair table (:func:`plane_table_from_tracks`), then
  δ0/a by eq. (3.1) and the whole-track fits (:mod:`sedtrack.estimators`), into
  ``roughness.json``.
- ``inverted-pair``: tracking, then ξ0 by eq. (3.2) and the whole-track fits, into
  ``separation.json``, and θ at inversion (:func:`sedtrack.fits.contact_fits.
  theta_at_inversion`), the abscissa of figure 15's fit (c) in the batch step.

The fit settings reach a step as ``settings["fit"]``, the settings object of
:meth:`sedtrack.fits.settings.ModelFitSettings.for_step` (its ``record()`` is in the
step's stamp; :meth:`~sedtrack.fits.settings.ModelFitSettings.of_step` hands it over).  A rerun pair
step tracks again: tracking has no stamp of its own inside the step.

An estimator that fails (a track outside its domain) is a warning in the report and
its reason is kept; the step fails only when no estimator succeeds.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sedtrack.calibration.positions import FolderCalibration
from sedtrack.estimators import falls, workflow
from sedtrack.estimators.results import require_estimates, write_results
from sedtrack.files import accuracy
from sedtrack.files.columns import read_table, to_disk
from sedtrack.files.experiment import known_values, pick
from sedtrack.files.io import write_csv, write_json
from sedtrack.files.names import (
    COMPARE_REPORT,
    EXPERIMENT_REPORT,
    FAILED_KEY,
    FITS_FILE,
    PAIR_TABLE,
    ROUGHNESS_FILE,
    SEPARATION_FILE,
    TRACKS_TABLE,
    TRUTH_FILE,
    TRUTH_VALUES_FILE,
)
from sedtrack.files.progress import stage
from sedtrack.files.quality import usable
from sedtrack.files.schema import load_pair
from sedtrack.fits import contact_fits
from sedtrack.fits.engine import with_systematics
from sedtrack.fits.records import Skipped, fit_failed, fit_record, fit_status, summary_values
from sedtrack.fits.settings import ROTATION_PARAMS, ModelFitSettings
from sedtrack.fits.trajectory import (
    TooFewPoints,
    fit_offset,
    fit_separation,
    relative_position,
)
from sedtrack.pipeline.folders import member_inputs
from sedtrack.reporting.advice import fall_advice, trajectory_advice
from sedtrack.reporting.estimates import fall_figure, write_estimator_report
from sedtrack.reporting.fit_figures import rotation_figure
from sedtrack.reporting.pair import write_pair_report
from sedtrack.reporting.summary import RECORD, truth_inside
from sedtrack.reporting.truth import fall_truth
from sedtrack.tracking import run as tracking
from sedtrack.tracking.experiment import read_setup

#: The pair step's fits, as named in its summary and fits.json: figure 13's two, figure 14's.
FIT_KEYS = ("offset", "ln_xi90", "rotations")
#: Title of figure 14's fit in the pair report.
ROTATION_TITLE = "β0, μf, ξL from the rotations (figure 14, fit b)"


def trajectory_fits(pair: pd.DataFrame, lam: float, gamma: float, scale_sigma=None):
    """Figure 13's fits on a pair table: [(title, FitResult, Skipped or the reason it
    failed)].

    The noise of Δx̂ is not known beforehand: it is estimated from the residuals
    (``scale_covar``), the nominal σ only sets the χ² scale.  Δx̂ and Δẑ come from the
    table's θ and ξ (:func:`~sedtrack.fits.trajectory.relative_position`), already in
    mean radii, so the radii are not needed.  A camera scale off by ``scale_sigma`` (1σ,
    relative) stretches the centre distance s = 2 + ξ, so both Δx̂ and Δẑ, by as much:
    refitted so, the change is each interval's systematic part (none when the scale's
    uncertainty is not stated, and the notes say so).
    """
    good = pair[usable(pair, "xi")]
    xi, theta = good["xi"].to_numpy(), good["theta"].to_numpy()
    dx, dz = relative_position(good)
    out = []
    for title, fn in (
        ("Far-field offset Δŷ0 from the approach (figure 13)", fit_offset),
        ("ln ξ at θ = 90° from the separation (figure 13)", fit_separation),
    ):
        try:
            res = fn(dx, dz, xi, theta, lam, gamma, 1e-3)
        except TooFewPoints as err:  # not a failure: this record does not reach there
            advice = trajectory_advice(pair, upstream=fn is fit_offset)
            out.append((title, Skipped(f"{err}; {RECORD}{advice}")))
            continue
        except ValueError as err:
            out.append((title, str(err)))
            continue
        if scale_sigma:
            f = 1 + scale_sigma
            moved = fn(dx * f, dz * f, (2 + xi) * f - 2, theta, lam, gamma, 1e-3)
            label = f"camera scale (±{100 * scale_sigma:.3g} %)"
            shifts = {label: {e.name: abs(moved[e.name].value - e.value) for e in res.estimates}}
            res = with_systematics(res, shifts)
            note = f"systematic, {label}: " + ", ".join(
                f"{k} {v:.3g}" for k, v in shifts[label].items()
            )
        else:
            note = (
                "systematic: the camera scale's uncertainty is not stated "
                "(experiment.toml scale_sigma_frac), so it is not in the interval"
            )
        out.append((title, replace(res, notes=res.notes + (note,))))
    return out


#: The key of the steps' settings that lets camera files lie outside their folder
#: (``sedtrack run --allow-outside``; absent: they must lie inside).
ALLOW_OUTSIDE = "allow_outside_inputs"


#: The key of the steps' settings holding the accuracy level (``sedtrack run --accuracy``,
#: :mod:`sedtrack.files.accuracy`); absent: ``default``, so earlier stamps stay current.
ACCURACY = "accuracy"


def accuracy_settings(level: str) -> dict[str, str]:
    """The steps' settings that carry ``level``: none for ``default``."""
    accuracy.preset(level)  # a clear error for an unknown level
    return {} if level == accuracy.DEFAULT else {ACCURACY: level}


def with_accuracy(fit: ModelFitSettings, level: str) -> ModelFitSettings:
    """``fit`` with fit (b)'s starts and profiles and fit (c)'s ensemble grid at ``level``
    (:mod:`sedtrack.files.accuracy`); ``default``: ``fit`` itself."""
    if accuracy.preset(level) is accuracy.PRESETS[accuracy.DEFAULT]:
        return fit
    rot, sep = fit.rotations, fit.separations
    if rot is not None:
        rot = replace(
            rot,
            beta0_starts=accuracy.beta0_starts(level, rot.beta0_starts),
            profile=accuracy.profile(level, rot.profile, ROTATION_PARAMS),
        )
    if sep is not None:
        sep = replace(
            sep,
            n_theta0=accuracy.grid(level, sep.n_theta0),
            n_beta0=accuracy.grid(level, sep.n_beta0),
        )
    return replace(fit, rotations=rot, separations=sep)


def track_into(folder: Path, outdir: Path, settings: Mapping[str, Any] | None = None) -> dict:
    """Track ``folder`` with :func:`sedtrack.tracking.run.track_into` into ``outdir``.

    Returns tracking's summary; a radius hint that tracking found wrong is a warning
    in the summary's ``warnings`` list.  ``settings[ALLOW_OUTSIDE]`` lets the camera
    files lie outside the folder; ``settings[ACCURACY]`` sets the cameras' background
    (:func:`sedtrack.files.accuracy.tracking_background`).
    """
    settings = settings or {}
    calibration = FolderCalibration()
    with stage(f"{folder.name}: tracking"):
        summary = tracking.track_into(
            folder,
            outdir,
            progress=None,
            allow_outside=allows_outside(settings),
            pair_hook=calibration,
            background=accuracy.tracking_background(settings.get(ACCURACY, accuracy.DEFAULT)),
        )
    calibration.write_positions(folder, outdir)  # when experiment.toml names a calibration
    return summary


def allows_outside(settings: Mapping[str, Any]) -> bool:
    """Whether a step's ``settings`` let camera files lie outside their folder."""
    return bool(settings.get(ALLOW_OUTSIDE, False))


def _pair_of(folder: Path, outdir: Path) -> pd.DataFrame:
    path = outdir / PAIR_TABLE
    if not path.exists():
        raise ValueError(
            f"{folder}: tracking wrote no pair table ({PAIR_TABLE}); "
            "it makes one only when it tracks two spheres"
        )
    return load_pair(path)


def pair_rotation_fit(
    pair: pd.DataFrame, fit: ModelFitSettings, lam: float | None, gamma: float | None, folder: str
):
    """Fit (b) on the pair folder named ``folder``, or why not: (result, θ0 in degrees or
    None, figure or None).

    The result is a :class:`~sedtrack.fits.contact_fits.Skipped` without settings, the reason
    (a string) when the track or the model refuses, else the FitResult.
    """
    reason = fit.rotation_reason(folder)
    if reason is not None:
        return Skipped(reason), None, None
    if lam is None or gamma is None:
        return "λ and γ are unknown: experiment.toml needs both spheres", None, None
    try:
        res, theta0, rows = contact_fits.rotation_fit(pair, fit.contact, fit.rotations, lam, gamma)
    except ValueError as err:  # the track: no contact, too few rows
        return str(err), None, None
    except (ArithmeticError, RuntimeError) as err:  # the contact model
        return f"{type(err).__name__}: {err}", None, None
    figure = rotation_figure(rows, res, fit.contact, lam, gamma)
    return res, float(np.degrees(theta0)), figure


def _truth_values(folder: Path) -> dict | None:
    """A synthetic folder's truth.json (the scene's model parameters), else None."""
    path = folder / TRUTH_VALUES_FILE
    return json.loads(path.read_text()) if path.exists() else None


def compare_into(folder: Path, outdir: Path, model: bool):
    """``sedtrack compare`` of a pair folder's outputs, into ``outdir/compare.html``: the
    tracked table against the folder's own truth (a synthetic folder) and, when fit (b)
    converged (``model``), against the contact model with its parameters.

    Returns ``(file name, {reference: residual table})``, ``(None, reason)`` when there
    is nothing to compare with or the comparison failed (a warning in the report, not a
    failed step)."""
    from sedtrack.reporting.compare import load_inputs, write_compare_report

    sim = folder / TRUTH_FILE
    if not sim.exists() and not model:
        return None, "no truth (not synthetic) and no converged fit (b) to compare with"
    try:
        inputs = load_inputs(folder, sim if sim.exists() else None, outdir / PAIR_TABLE, model)
        return COMPARE_REPORT, write_compare_report(outdir / COMPARE_REPORT, inputs, force=True)
    except (ValueError, ArithmeticError, RuntimeError) as err:
        return None, f"sedtrack compare failed: {err}"


def pair_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """A pair experiment: tracking, the pair table, fits (a) and (b), the report."""
    tracked = track_into(folder, outdir, settings)
    summary = pair_analysis(folder, outdir, settings, _pair_of(folder, outdir), tracked)
    return with_warnings(summary, tracked)


def with_warnings(summary: dict, tracked: Mapping[str, Any]) -> dict:
    """``summary`` with tracking's warnings as ``"warnings"`` when there are any (``sedtrack
    run`` prints them; a folder without any keeps its summary as it was)."""
    return {**summary, "warnings": list(tracked["warnings"])} if tracked["warnings"] else summary


def optional_truth(folder: Path) -> tuple[pd.DataFrame | None, list[str]]:
    """The synthetic truth of ``folder`` (its ``truth.csv``, schema PAIR) and the warnings
    about it: none without the file; the file's problem, named, when it cannot be used
    (unreadable, wrong columns, fewer than two rows, times not finite and increasing),
    and then no truth, the tracking kept."""
    path = folder / TRUTH_FILE
    if not path.exists():
        return None, []
    try:
        truth = load_pair(path)
        t = truth["t"].to_numpy(dtype=float)
        if len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise ValueError(f"{path}: its t must hold at least two finite, increasing times")
    except ValueError as err:
        return None, [f"{err}; the comparison with the truth is left out"]
    return truth, []


def pair_analysis(
    folder: Path,
    outdir: Path,
    settings: Mapping[str, Any],
    pair: pd.DataFrame,
    tracked: Mapping[str, Any],
) -> dict:
    """The pair step after tracking: fits (a) and (b) on ``pair``, the report, fits.json.

    ``tracked`` is tracking's summary (:func:`track_into`: its ``warnings``, the time
    offset and sync residual of the top camera when known).
    """
    known = known_values(folder)
    truth, truth_warnings = optional_truth(folder)
    fit = ModelFitSettings.of_step(settings)
    with stage(f"{folder.name}: fits (figures 13 and 14)"):
        fits = trajectory_fits(pair, known.lam, known.gamma, known.scale_sigma_frac)
        rotations, theta0_deg, figure = pair_rotation_fit(
            pair, fit, known.lam, known.gamma, folder.name
        )
    fits.append((ROTATION_TITLE, rotations))
    results = dict(zip(FIT_KEYS, (res for _, res in fits), strict=True))
    write_json(
        outdir / FITS_FILE,
        {
            "settings": fit.record(),
            "theta0_deg": theta0_deg,
            "fits": {key: fit_record(res) for key, res in results.items()},
        },
    )
    with stage(f"{folder.name}: sedtrack compare"):
        compared = compare_into(folder, outdir, fit_status(rotations) == "converged")
    summary = write_pair_report(
        outdir / EXPERIMENT_REPORT,
        f"Pair experiment {folder.name}",
        pair,
        known.radius1_m,
        truth,
        warnings=list(tracked["warnings"]) + truth_warnings,
        inputs=member_inputs(folder, outdir, allows_outside(settings)),
        parameters={
            "time offset top (s)": tracked.get("time_offset_s"),
            "sync rms (m)": tracked.get("sync_rms_m"),
            **fit.provenance(settings),
        },
        fits=fits,
        fit_figures={ROTATION_TITLE: figure} if figure is not None else {},
        truth_values=_truth_values(folder),
        held=None
        if fit.contact is None
        else {"phi_L": fit.contact.phi_L_deg, "xi_S": fit.contact.xi_S},
        compared=compared,
    )
    for key, res in results.items():
        summary[f"{key} status"] = fit_status(res)
    for key in ("offset", "ln_xi90"):
        if summary[f"{key} status"] == "converged":
            summary[key] = results[key][key].value
    if theta0_deg is not None:
        summary["theta0 (deg)"] = theta0_deg
    if summary["rotations status"] == "converged":
        summary.update(summary_values(rotations, ROTATION_PARAMS))
    failed = [
        f"fit {key}: {summary[f'{key} status']}"
        for key in FIT_KEYS
        if fit_failed(summary[f"{key} status"])
    ]
    if failed:
        summary[FAILED_KEY] = "; ".join(failed)
    return summary


def _estimator_step(
    folder: Path,
    outdir: Path,
    settings: Mapping[str, Any],
    *,
    results_file: str,
    title: str,
    scale_m: float | None,
    outcome: workflow.Outcome,
    figure,
    inputs: dict,
    warnings: list[str],
    texts: Sequence[str] = (),
    fall: tuple[np.ndarray, np.ndarray, float, float, str] | None = None,
    truth: float | None = None,
) -> dict:
    """Report and results file of a :mod:`sedtrack.estimators.workflow` outcome; its summary.

    ``fall`` is (t, y, t0, level, what): the usable track, the inversion instant and the
    level of ``y`` the estimators need (what to record instead when one fails,
    :func:`sedtrack.reporting.advice.fall_advice`); ``truth`` the quantity's true value
    in a synthetic folder.  The summary has ``"<quantity> <method>"`` for each estimate
    (the methods of ``sedtrack roughness``/``separation``), the failures and the rows
    dropped.
    """
    inputs = {**inputs, **outcome.record()}
    exact = outcome.estimates.get("exact")
    per_s = dict(exact.details).get("rel_bias_per_s_of_inversion") if exact else None
    if per_s is not None:
        texts = [
            *texts,
            f"A vessel that takes τ s to turn reads every estimate low by about "
            f"{-100 * per_s:.3g} % per second of τ at this fall's rate (the fall runs as "
            "if inverted τ(1 − 1/π) s late, which no fit of the track can tell from a "
            "smaller gap): the estimates assume an instantaneous inversion at t0.",
        ]
    if outcome.estimates:
        write_results(outdir / results_file, outcome.estimates, scale_m, inputs)
    write_estimator_report(
        outdir / EXPERIMENT_REPORT,
        f"{title} {folder.name}",
        outcome,
        scale_m,
        figure,
        warnings,
        texts,
        member_inputs(folder, outdir, allows_outside(settings)),
        {**inputs, **settings},
        track=(fall[0], fall[2]) if fall else (np.empty(0), 0.0),
        truth=truth,
        record=fall_advice(*fall) if fall and outcome.failed else None,
    )
    require_estimates(outcome)
    summary = {f"{e.quantity} {method}": e.value for method, e in outcome.estimates.items()}
    summary.update(
        {
            f"{e.quantity} {method} sigma ({e.role})": e.sigma
            for method, e in outcome.estimates.items()
        }
    )
    for e in outcome.estimates.values():
        if truth is not None and e.role == "answer":
            inside = truth_inside(e.value, e.sigma, truth)
            summary[f"{e.quantity} truth inside"] = "yes" if inside else "no"
    summary["estimators failed"] = len(outcome.failed)
    summary["rows dropped"] = outcome.rows_dropped
    return summary


def plane_table_from_tracks(
    folder: Path, outdir: Path, allow_outside: bool = False
) -> pd.DataFrame:
    """The pair table of a sphere-plane fall from the side camera's track of sphere 1.

    Tracking writes a pair table only for two spheres; a plane fall has one, so its
    centre is placed in the world here with the side camera's geometry
    (:meth:`sedtrack.tracking.fuse.View.world`; t is container time + the camera's
    offset), in the :data:`sedtrack.files.schema.PAIR` columns the estimators read, with the
    track's quality flags.  ``allow_outside``: as for tracking (:data:`ALLOW_OUTSIDE`).
    """
    view = read_setup(folder, allow_outside).cameras["side"].view
    tr = read_table(outdir / TRACKS_TABLE)
    side = tr[(tr["camera"] == "side") & (tr["sphere"] == 1)].sort_values("t")
    x, z = view.world(side["x_px"].to_numpy(), side["y_px"].to_numpy())
    table = falls.plane_table(side["t"].to_numpy() + view.time_offset_s, z, float(np.nanmedian(x)))
    return table.assign(x1=x, quality=side["quality"].to_numpy().astype(np.int64))


def fallen(t: np.ndarray, z: np.ndarray, t0: float) -> np.ndarray:
    """How far (m) the sphere has fallen from where it was at the first row at or after
    ``t0`` (zeros when no row is)."""
    after = np.flatnonzero(t >= t0)
    return np.abs(z - z[after[0]]) if after.size else np.zeros_like(z)


def plane_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """A sphere-plane fall: tracking, then δ0/a by eq. (3.1) and the whole-track fits
    (:func:`sedtrack.estimators.workflow.roughness`, as ``sedtrack roughness`` runs them)."""
    tracked = track_into(folder, outdir, settings)
    table = plane_table_from_tracks(folder, outdir, allows_outside(settings))
    write_csv(outdir / PAIR_TABLE, to_disk(table))
    known = known_values(folder)
    a = pick("the sphere radius", None, known.radius1_m, "radius_m")
    t0 = pick("the inversion instant t0", None, known.t0_s, "inversion_s")
    s0 = pick("the uncertainty of t0", None, known.sigma_t0_s, "a side camera")
    with stage(f"{folder.name}: estimators δ0/a (eq. 3.1, whole-track fits)"):
        outcome = workflow.roughness(table, a, t0, s0, scale_sigma=known.scale_sigma_frac)
    t, z, _ = workflow.usable_track(table, "z1")
    truth, _ = optional_truth(folder)
    summary = _estimator_step(
        folder,
        outdir,
        settings,
        results_file=ROUGHNESS_FILE,
        title="Sphere–plane fall",
        scale_m=a,
        outcome=outcome,
        figure=fall_figure(t, z, t0, "z1 (m)", log=False),
        inputs={"radius_m": a, "t0_s": t0, "sigma_t0_s": s0, "noise_m": None, "u0_m_s": None},
        warnings=tracked["warnings"],
        fall=(t, fallen(t, z, t0), t0, 2 * a, "the fall (m)"),
        truth=None if truth is None else fall_truth(truth, t0, "gap") / a,
    )
    return with_warnings(summary, tracked)


def inverted_pair_step(folder: Path, outdir: Path, settings: Mapping[str, Any]) -> dict:
    """An inverted pair: tracking, then ξ0 by eq. (3.2) and the whole-track fits
    (:func:`sedtrack.estimators.workflow.separation`, as ``sedtrack separation`` runs them),
    θ at inversion and λ, γ (for fit (c) in the batch step)."""
    tracked = track_into(folder, outdir, settings)
    summary = inverted_pair_analysis(
        folder, outdir, settings, _pair_of(folder, outdir), tracked["warnings"]
    )
    return with_warnings(summary, tracked)


def inverted_pair_analysis(
    folder: Path,
    outdir: Path,
    settings: Mapping[str, Any],
    table: pd.DataFrame,
    warnings: list[str],
) -> dict:
    """The inverted-pair step after tracking, on its pair table ``table``."""
    known = known_values(folder)
    t0 = pick("the inversion instant t0", None, known.t0_s, "inversion_s")
    s0 = pick("the uncertainty of t0", None, known.sigma_t0_s, "a side camera")
    a1, a2 = known.radius1_m, known.radius2_m
    scale = (a1 + a2) / 2.0 if a1 is not None and a2 is not None else None
    with stage(f"{folder.name}: estimators ξ0 (eq. 3.2, whole-track fits)"):
        outcome = workflow.separation(
            table, t0, s0, lam=known.lam, gamma=known.gamma, scale_sigma=known.scale_sigma_frac
        )
    t, xi, _ = workflow.usable_track(table, "xi")
    truth, _ = optional_truth(folder)
    try:
        theta_deg, why = float(np.degrees(contact_fits.theta_at_inversion(table, t0))), None
    except ValueError as err:
        theta_deg, why = None, str(err)
    summary = _estimator_step(
        folder,
        outdir,
        settings,
        results_file=SEPARATION_FILE,
        title="Inverted pair",
        scale_m=scale,
        outcome=outcome,
        figure=fall_figure(t, np.clip(xi, 1e-6, None), t0, "ξ", log=True),
        inputs={
            "t0_s": t0,
            "sigma_t0_s": s0,
            "xi1": workflow.XI1,
            "xi2": workflow.XI2,
            "radii_m": [a1, a2],
            "noise": None,
        },
        warnings=warnings + ([f"θ at inversion not measured: {why}"] if why else []),
        fall=(t, xi, t0, workflow.XI2, "ξ"),
        truth=None if truth is None else fall_truth(truth, t0, "xi"),
        texts=[
            f"θ at inversion: {theta_deg:.4g}° (median θ of the last usable rows at or "
            f"before t0 = {t0:g} s)"
        ]
        if why is None
        else [],
    )
    summary.update(
        {
            "lambda": known.lam,
            "gamma": known.gamma,
            contact_fits.THETA_INVERSION: theta_deg,
            contact_fits.THETA_INVERSION_STATUS: why or "measured",
            contact_fits.SCALE_SIGMA: known.scale_sigma_frac or 0.0,
        }
    )
    return summary


#: The registry of :func:`sedtrack.pipeline.batch.default_steps`.
STEPS = {"pair": pair_step, "plane": plane_step, "inverted-pair": inverted_pair_step}
