"""The per-experiment report of a pair experiment, from its pair table (schema.PAIR).

A summary in plain words opens it (:mod:`sedtrack.reporting.summary`).  Then what was
measured, drawn the way the paper draws it: the heavy sphere's path relative to the
light one in radii (figure 13), θ and ξ against time, and both rotation angles against
time (figure 14), with the quality flags counted.  When the folder is synthetic (it
holds ``truth.csv``, written by ``sedtrack simulate``) the truth is drawn beside the
measurement and the measurement's error against it is tabulated; a real experiment has
no truth and its report says nothing about it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.files.quality import XI_UNUSABLE, describe, usable
from sedtrack.fits.engine import FitResult
from sedtrack.fits.records import estimates_table
from sedtrack.reporting import summary as words
from sedtrack.reporting.html import Report
from sedtrack.reporting.truth import fold_text, truth_beside_fit, truth_summary

#: Columns compared with the truth, with the factor and unit they are shown in.
COMPARED = {
    "theta": (np.degrees(1.0), "deg"),
    "xi": (1.0, ""),
    "phi1": (np.degrees(1.0), "deg"),
    "phi2": (np.degrees(1.0), "deg"),
    "gap": (1e6, "µm"),
}


def report_fit(rep: Report, res: FitResult, label: str) -> None:
    """A fit into ``rep``: its warnings (one more when it did not converge), its notes, and
    its estimates (:func:`estimates_table`) captioned "LABEL: values and LEVEL intervals"."""
    for w in res.warnings + (() if res.converged else ("the fit did not converge",)):
        rep.warning(w)
    for n in res.notes:
        rep.text(n)
    rep.table(estimates_table(res), f"{label}: values and {res.settings.level:.4g} intervals")


def truth_error(pair: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    """Measured minus true on the usable rows, with the truth interpolated on ``t``.

    One row per compared column: its unit, the number of rows, the mean error (bias),
    the RMS error and the largest absolute error.
    """
    rows = []
    for col, (factor, unit) in COMPARED.items():
        good = pair[usable(pair, col)]
        err = factor * (good[col].to_numpy() - np.interp(good["t"], truth["t"], truth[col]))
        rows.append(error_row(col, unit, err))
    return pd.DataFrame(rows)


def error_row(quantity: str, unit: str, err: np.ndarray) -> dict:
    """One row of an error table: the finite errors' count, mean (bias), RMS, max |err|.

    Non-finite errors (a row without the quantity) are left out; with none left, the
    statistics are NaN and ``rows`` is 0.
    """
    err = np.asarray(err, dtype=float)
    err = err[np.isfinite(err)]
    return {
        "quantity": quantity,
        "unit": unit,
        "rows": err.size,
        "bias": err.mean() if err.size else np.nan,
        "rms": np.sqrt(np.mean(err**2)) if err.size else np.nan,
        "max abs": np.abs(err).max() if err.size else np.nan,
    }


def _plot(ax, x, y, label, truth=False):
    ax.plot(x, y, "--" if truth else ".-", lw=1, ms=2, label=label, alpha=0.8 if truth else 1)


def figures(pair: pd.DataFrame, radius_m: float, truth: pd.DataFrame | None = None):
    """The report's figures as (Figure, caption) pairs."""
    sets = [(pair, "measured", False)] + (
        [(truth, "truth (synthetic)", True)] if truth is not None else []
    )
    out = []
    fig = Figure(figsize=(4.5, 4.5))
    ax = fig.add_subplot()
    for df, label, is_truth in sets:
        _plot(ax, (df.x1 - df.x2) / radius_m, (df.z1 - df.z2) / radius_m, label, is_truth)
    ax.set(xlabel="Δx / a1", ylabel="Δz / a1", aspect="equal")
    ax.legend()
    out.append((fig, "Heavy sphere relative to the light one, in radii (figure 13)"))

    fig = Figure(figsize=(7, 3))
    ax1, ax2 = fig.subplots(1, 2)
    for df, label, is_truth in sets:
        _plot(ax1, df.t, np.degrees(df.theta), label, is_truth)
        _plot(ax2, df.t, df.xi, label, is_truth)
    ax1.set(xlabel="t (s)", ylabel="θ (deg)")
    ax2.set(xlabel="t (s)", ylabel="ξ", yscale="log")
    ax1.legend()
    fig.tight_layout()
    out.append((fig, "Angle of the line of centres from gravity, and the separation ξ"))

    fig = Figure(figsize=(4.5, 3))
    ax = fig.add_subplot()
    for df, label, is_truth in sets:
        _plot(ax, df.t, np.degrees(df.phi1), f"φ1 {label}", is_truth)
        _plot(ax, df.t, np.degrees(df.phi2), f"φ2 {label}", is_truth)
    ax.set(xlabel="t (s)", ylabel="rotation (deg)")
    ax.legend(fontsize="small")
    out.append((fig, "Rotation angles of the heavy (φ1) and light (φ2) sphere (figure 14)"))
    return out


def write_pair_report(
    path: str | os.PathLike,
    title: str,
    pair: pd.DataFrame,
    radius_m: float,
    truth: pd.DataFrame | None = None,
    warnings: Sequence[str] = (),
    inputs: Sequence[str | os.PathLike] = (),
    parameters: Mapping[str, Any] | None = None,
    fits: Sequence[tuple[str, Any]] = (),
    fit_figures: Mapping[str, Figure] | None = None,
    truth_values: Mapping[str, Any] | None = None,
    held: Mapping[str, float] | None = None,
    compared: tuple[str | None, Any] | None = None,
) -> dict:
    """Write the report of one pair experiment to ``path``; return its summary numbers.

    ``fits`` are (title, result) pairs shown with their tables, notes and warnings; a
    result that is not a :class:`~sedtrack.fits.engine.FitResult` (a reason string, or a
    :class:`sedtrack.fits.contact_fits.Skipped`) is shown as the reason the fit was not made.
    ``fit_figures`` maps a fit's title to a figure drawn after its table.
    ``truth_values`` (a synthetic folder's ``truth.json``) puts the truth beside each
    fit (:func:`sedtrack.reporting.truth.truth_beside_fit`; ``held``: what the fits held
    fixed, in degrees for angles), with β0's fold in words.  ``compared`` is
    ``(file, {reference: residuals})`` of ``sedtrack compare`` beside the report, linked
    with its residuals, or ``(None, reason)``.
    """
    rep = Report(title)
    lines = [words.measured_pair(title, pair), words.overlap_line(pair)]
    good = int(usable(pair, "xi").sum())
    summary = {
        "rows": len(pair),
        "usable rows": good,
        "theta max (deg)": float(np.degrees(pair["theta"].max())),
        "xi min (usable rows)": float(pair["xi"][usable(pair, "xi")].min()),
    }
    rep.section("Measurement")
    for w in warnings:
        rep.warning(w)
    overlap = int((pair["xi"][usable(pair, "xi")] < 0).sum())
    if overlap:
        rep.warning(
            f"ξ < 0 on {overlap} usable rows: the measured surfaces overlap, which "
            "solid spheres cannot; the tracking is wrong there"
        )
    if good < len(pair):
        rep.warning(
            f"{len(pair) - good} of {len(pair)} rows have flags that make ξ unusable "
            f"({describe(int(XI_UNUSABLE))})"
        )
    rep.table(pd.DataFrame([summary]), "Pair table")
    for fig, caption in figures(pair, radius_m, truth):
        rep.figure(fig, caption)
    if truth is not None:
        rep.section("Against the synthetic truth")
        errors = truth_error(pair, truth)
        rep.table(errors, "Measured minus true (usable rows)")
        lines.append(words.truth_error_line(errors))
        summary.update(
            {
                f"rms {r.quantity}" + (f" ({r.unit})" if r.unit else ""): float(r.rms)
                for r in errors.itertuples()
            }
        )
    if fits:
        rep.section("Model fits")
        for title, res in fits:
            rep.text(title)
            if not isinstance(res, FitResult):
                rep.warning(f"not fitted: {getattr(res, 'reason', res)}")
                lines += words.fit_lines(title, res)
                continue
            report_fit(rep, res, title)
            beside = truth_beside_fit(res, truth_values, held) if truth_values else None
            lines += words.fit_lines(title, res, beside)
            if beside is not None:
                rep.table(beside, f"{title}: truth (the scene's) beside the fit")
                phi = (held or {}).get("phi_L", truth_values.get("phi_L_deg"))
                if phi and any(e.name == "beta0" for e in res.estimates):
                    rep.text(fold_text(phi))
                    lines.append(
                        (
                            "note",
                            f"β0 is shown folded into (−{phi:.4g}°, 0]: the large bumps repeat "
                            f"every ΦL = {phi:.4g}°, so β0 and β0 ± {phi:.4g}° are the same start",
                        )
                    )
                summary.update(truth_summary(beside))
            if fit_figures and title in fit_figures:
                rep.figure(fit_figures[title], f"{title}: measured and the fitted model")
    if compared is not None:
        rep.section("Compared with the truth and the fitted model (sedtrack compare)")
        page, tables = compared
        if page is None:
            rep.warning(f"not compared: {tables}")
            lines.append(("note", f"not compared with sedtrack compare: {tables}"))
        else:
            rep.link(f"{page}: the overlays and residuals against time", page)
            for label, table in tables.items():
                rep.table(table, f"Measured − {label}")
    rep.summary(lines)
    rep.provenance(inputs, parameters)
    rep.write(Path(path))
    return summary
