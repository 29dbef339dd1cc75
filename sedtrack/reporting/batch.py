"""The batch report of ``sedtrack run``: every member folder, and figure 15's fit (c).

``members`` are the runner's member results (:class:`sedtrack.pipeline.batch.MemberResult`:
``name``, ``kind``, ``status``, ``ok``, ``reason``, ``seconds``, ``outdir`` and the step's
``summary``), read here by attribute.
"""

from __future__ import annotations

import json
import math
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
    STAMP_FILE,
)
from sedtrack.files.outputs import destination
from sedtrack.fits import contact_fits
from sedtrack.fits.engine import FitResult
from sedtrack.fits.records import Skipped, fit_failed, fit_record, fit_status, summary_values
from sedtrack.fits.settings import ModelFitSettings
from sedtrack.model.encounter.ensemble import theta0_nodes
from sedtrack.reporting import summary as words
from sedtrack.reporting.advice import bins_advice
from sedtrack.reporting.fit_figures import separation_figure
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


#: Key numbers of the batch index per kind: (summary key, shown as, format).
KEY_NUMBERS = {
    "pair": (
        ("rotations status", "fit (b)", "{}"),
        ("beta0 (deg)", "β0", "{:.4g}°"),
        ("mu_f", "μf", "{:.3g}"),
        ("xi_L", "ξL", "{:.3g}"),
        ("rms theta (deg)", "θ error (RMS)", "{:.2g}°"),
    ),
    "plane": (("delta0_over_a exact", "δ0/a", "{:.3g}"),),
    "inverted-pair": (
        ("xi0 exact", "ξ0", "{:.3g}"),
        ("theta at inversion (deg)", "θ at inversion", "{:.3g}°"),
    ),
}


def key_numbers(member) -> str:
    """A folder's headline results in words (:data:`KEY_NUMBERS`), with whether the
    truth of a synthetic folder lies inside each fitted interval."""
    s = member.summary
    parts = [
        f"{shown} {fmt.format(s[key])}"
        for key, shown, fmt in KEY_NUMBERS.get(member.kind, ())
        if s.get(key) is not None
    ]
    inside = [k.removesuffix(" truth inside") for k in s if k.endswith(" truth inside")]
    if inside:
        parts.append("truth inside: " + ", ".join(f"{k} {s[f'{k} truth inside']}" for k in inside))
    return "; ".join(parts)


def index_table(members: Sequence) -> pd.DataFrame:
    """The batch index: folder, kind, status, key numbers, reason (the times are in
    batch-summary.csv: a report that is the same for the same results has none)."""
    return pd.DataFrame(
        {
            "folder": [m.name for m in members],
            "kind": [m.kind for m in members],
            "status": [m.status for m in members],
            "key numbers": [key_numbers(m) for m in members],
            "reason": [m.reason for m in members],
        }
    )


def _report_link(member, batch_dir: Path) -> str | None:
    """The member's report relative to where the batch report goes (``batch_dir`` may be
    its staging folder), URL-encoded; None when it wrote none."""
    page = Path(member.outdir) / EXPERIMENT_REPORT
    if not page.exists():
        return None
    return quote(Path(os.path.relpath(page, destination(batch_dir))).as_posix())


def batch_report(members: Sequence, batch_dir: Path, settings: Mapping[str, Any]) -> dict:
    """The default batch step: the batch report, with figure 15's fit (c).

    A summary at the top (:func:`sedtrack.reporting.summary.batch_lines`: folders by
    kind and status, failures, the truth checks counted, what to record instead; then
    fit (c)'s lines), a short index of the members (:func:`index_table`: status, key
    numbers, a link to each one's report), a warning per failed folder, every summary
    value collapsed, fit (c) across the inverted-pair members (:func:`separation_section`), and
    provenance with the input hashes recorded in the members' stamps.
    """
    failed = [m for m in members if not m.ok]
    rep = Report("sedtrack batch report")
    rep.section("Folders")
    rep.text(
        f"{len(members)} experiment folders: {len(members) - len(failed)} succeeded, "
        f"{len(failed)} failed. Each folder's name links to its own report (its fits, "
        "figures and tables); the key numbers are its headline results."
    )
    rep.table(
        index_table(members),
        "Folders, their status and key numbers",
        links={"folder": [_report_link(m, batch_dir) for m in members]},
    )
    for m in failed:
        rep.warning(f"{m.name} ({m.kind}) failed: {m.reason}")
    rep.table(
        summary_table(members).drop(columns=["seconds"]),
        "Every summary value of every folder (also in batch-summary.csv)",
        collapse=True,
    )
    fit = ModelFitSettings.of_step(settings)
    summary, lines = separation_section(rep, members, fit)
    records = words.record_statuses(members, RECORDED_FITS)
    rep.summary(words.batch_lines(members, records) + lines)
    inputs: dict[str, str] = {}
    for m in members:
        if m.ok:
            inputs.update(json.loads((Path(m.outdir) / STAMP_FILE).read_text())["inputs"])
    rep.provenance(inputs, fit.provenance(settings))
    rep.write(batch_dir / BATCH_REPORT)
    return {"report": BATCH_REPORT, "members": len(members), "failed": len(failed), **summary}


#: Pair fits whose skipped status may say what to record instead: summary key -> name.
RECORDED_FITS = {"offset status": "figure 13's Δŷ0", "ln_xi90 status": "figure 13's ξ90"}

#: Title of fit (c) in the batch report.
SEPARATION_TITLE = "ξL, μf from ξ0 against θ over the inverted pairs (figure 15, fit c)"


def separation_section(
    rep: Report, members: Sequence, fit: ModelFitSettings
) -> tuple[dict, list[words.Line]]:
    """Fit (c) into the batch report (:func:`sedtrack.fits.contact_fits.separation_fit`); its
    summary (``"separations status"``, the fitted values when converged, the record) and
    its lines for the page's summary (:func:`separation_lines`)."""
    rep.section(SEPARATION_TITLE)
    reason = fit.separation_reason()
    if reason is not None:
        rep.warning(reason)
        return {"separations status": fit_status(Skipped(reason))}, [
            ("note", f"fit (c) not made: {reason}")
        ]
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
    lines = separation_lines(out, sep, len(left_out))
    summary = {"separations status": fit_status(res), "separations": fit_record(res)}
    if fit_failed(summary["separations status"]):
        summary[FAILED_KEY] = f"fit (c): {summary['separations status']}"
    if not isinstance(res, FitResult):
        rep.warning(f"fit (c) not made: {res}")
        return summary, lines
    report_fit(rep, res, "Fit (c)")
    if summary["separations status"] == "converged":
        summary.update(summary_values(res, sep.free, "fit c"))
    return summary, lines


def separation_lines(out, sep, left_out: int) -> list[words.Line]:
    """Fit (c)'s summary lines: the runs and θ bins it had, its values or why not, and
    when too few bins held two runs, which runs to record (:func:`bins_advice`)."""
    points, binned = out.points, out.binned
    full = 0 if binned is None else int((binned["runs"] >= 2).sum())
    if points.empty:
        measured = f"fit (c): no inverted-pair run usable ({left_out} left out)"
    else:
        measured = (
            f"fit (c) over {len(points)} inverted-pair runs ({left_out} left out), θ at "
            f"inversion {words.num(points['theta_deg'].min())}–"
            f"{words.num(points['theta_deg'].max())}°, in "
            f"{0 if binned is None else len(binned)} θ bins of {sep.bin_width_deg:g}° "
            f"({full} with two or more runs)"
        )
    lines = [("measured", measured), *words.fit_lines("Fit (c)", out.result)]
    need = len(sep.free) + 1
    if not isinstance(out.result, FitResult) and full < need:
        first = math.degrees(float(theta0_nodes(sep.n_theta0)[0]))
        lines.append(("record instead", bins_advice(binned, need, first, sep.bin_width_deg)))
    return lines
