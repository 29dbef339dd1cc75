"""The batch report of ``sedtrack run``: every member folder, and figure 15's fit (c).

``members`` are the runner's member results (:class:`sedtrack.pipeline.batch.MemberResult`:
``name``, ``kind``, ``status``, ``ok``, ``reason``, ``seconds``, ``outdir`` and the step's
``summary``), read here by attribute.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

import pandas as pd

from sedtrack.files.names import (
    BATCH_REPORT,
    EXPERIMENT_REPORT,
    FAILED_KEY,
    PAIR_TABLE,
    STAMP_FILE,
)
from sedtrack.files.outputs import destination
from sedtrack.fits import contact_fits, theta_bins
from sedtrack.fits.engine import FitResult
from sedtrack.fits.records import Skipped, fit_failed, fit_record, fit_status, summary_values
from sedtrack.fits.settings import ModelFitSettings
from sedtrack.reporting.fit_figures import binned_figure, separation_figure
from sedtrack.reporting.html import Report
from sedtrack.reporting.pair import report_fit


def summary_table(members: Sequence) -> pd.DataFrame:
    """One row per member: name, kind, status, reason, seconds, then its summary's scalars."""
    rows = [
        {
            "folder": r.name,
            "kind": r.kind,
            "status": r.status,
            "reason": r.reason,
            "seconds": round(r.seconds, 3),
            **{k: v for k, v in r.summary.items() if isinstance(v, (str, int, float, bool))},
        }
        for r in members
    ]
    fixed = ["folder", "kind", "status", "reason", "seconds"]
    extra = sorted({k for row in rows for k in row} - set(fixed))
    return pd.DataFrame(rows, columns=fixed + extra)


def batch_report(members: Sequence, batch_dir: Path, settings: Mapping[str, Any]) -> dict:
    """The default batch step: the batch report, with figure 15's fit (c).

    A table of every member (kind, ok or failed with its reason, its summary), a
    warning per failed folder, links to the members' own reports, fit (c) on the
    inverted-pair members (:func:`separation_section`), ξ per θ bin across the pair runs
    that wrote a pair table (:mod:`sedtrack.fits.theta_bins`), and provenance with the input
    hashes recorded in the members' stamps.
    """
    failed = [m for m in members if not m.ok]
    rep = Report("sedtrack batch report")
    rep.section("Folders")
    table = summary_table(members).drop(columns=["seconds"])
    table["status"] = ["ok" if m.ok else "failed" for m in members]
    rep.table(table, f"{len(members)} experiment folders, {len(failed)} failed")
    for m in failed:
        rep.warning(f"{m.name} ({m.kind}) failed: {m.reason}")
    reports = [m for m in members if (Path(m.outdir) / EXPERIMENT_REPORT).exists()]
    if reports:
        rep.section("Experiment reports")
        for m in reports:
            href = os.path.relpath(Path(m.outdir) / EXPERIMENT_REPORT, destination(batch_dir))
            rep.link(m.name, quote(Path(href).as_posix()))
    fit = ModelFitSettings.of_step(settings)
    summary = separation_section(rep, members, fit)
    pairs = {
        m.name: pd.read_csv(Path(m.outdir) / PAIR_TABLE)
        for m in members
        if m.ok and m.kind == "pair" and (Path(m.outdir) / PAIR_TABLE).exists()
    }
    if pairs:
        rep.section("Tracked ξ against θ over the pair runs")
        binned = theta_bins.xi_by_theta(pairs)
        rep.figure(
            binned_figure(binned),
            f"ξ per θ bin over {len(pairs)} pair runs, each run counted once per bin "
            "(the separation while the pair rolls; fit (c) uses the inverted pairs)",
        )
        rep.table(binned, "ξ per θ bin (good rows only)")
    inputs: dict[str, str] = {}
    for m in members:
        if m.ok:
            inputs.update(json.loads((Path(m.outdir) / STAMP_FILE).read_text())["inputs"])
    rep.provenance(inputs, fit.provenance(settings))
    rep.write(batch_dir / BATCH_REPORT)
    return {"report": BATCH_REPORT, "members": len(members), "failed": len(failed), **summary}


#: Title of fit (c) in the batch report.
SEPARATION_TITLE = "ξL, μf from ξ0 against θ over the inverted pairs (figure 15, fit c)"


def separation_section(rep: Report, members: Sequence, fit: ModelFitSettings) -> dict:
    """Fit (c) into the batch report (:func:`sedtrack.fits.contact_fits.separation_fit`); its
    summary: ``"separations status"``, the fitted values when converged, the record."""
    rep.section(SEPARATION_TITLE)
    reason = fit.separation_reason()
    if reason is not None:
        rep.warning(reason)
        return {"separations status": fit_status(Skipped(reason))}
    sep = fit.separations
    points, left_out = contact_fits.inversion_points(members, sep.estimator)
    for why in left_out:
        rep.warning(f"left out of fit (c): {why}")
    out = contact_fits.separation_fit(points, fit.contact, sep)
    for w in out.warnings:
        rep.warning(w)
    if not points.empty:
        rep.table(
            points, f"Inverted-pair runs: θ at inversion and ξ0 ({sep.estimator!r} estimator)"
        )
    if out.binned is not None:
        rep.figure(
            separation_figure(out),
            "ξ0 per θ bin, mean ± 1 SD across runs (number of runs beside each), "
            "and the fitted (5.1) model's mean ± 1 SD (figure 15)",
        )
        rep.table(out.binned, f"ξ0 per {sep.bin_width_deg:g}° θ bin")
    res = out.result
    summary = {"separations status": fit_status(res), "separations": fit_record(res)}
    if fit_failed(summary["separations status"]):
        summary[FAILED_KEY] = f"fit (c): {summary['separations status']}"
    if not isinstance(res, FitResult):
        rep.warning(f"fit (c) not made: {res}")
        return summary
    report_fit(rep, res, "Fit (c)")
    if summary["separations status"] == "converged":
        summary.update(summary_values(res, sep.free, "fit c"))
    return summary
