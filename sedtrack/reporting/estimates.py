"""The report of an estimator step (a sphere–plane fall, eq. 3.1; an inverted pair,
eq. 3.2): a summary in plain words (:mod:`sedtrack.reporting.summary`), the estimates
with their 1σ, the notes, and the fall after t0."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.estimators.formulas import Estimate
from sedtrack.estimators.results import failure_notes, rows_note
from sedtrack.reporting.html import Report
from sedtrack.reporting.summary import estimator_lines


def estimates_table(estimates: list[Estimate], scale_m: float | None) -> pd.DataFrame:
    """One row per estimate: method, quantity, value and its 1σ (total, noise, t0), and
    value and σ in µm when ``scale_m`` (the length the quantity is scaled by, m) is known."""
    rows = []
    for e in estimates:
        row = {
            "method": e.method,
            "quantity": e.quantity,
            "value": e.value,
            "sigma": e.sigma,
            "sigma noise": e.sigma_noise,
            "sigma t0": e.sigma_t0,
        }
        if scale_m is not None:
            row.update(
                {"value (µm)": e.value * scale_m * 1e6, "sigma (µm)": e.sigma * scale_m * 1e6}
            )
        rows.append(row)
    return pd.DataFrame(rows)


def fall_figure(t, y, t0: float, ylabel: str, log: bool) -> Figure:
    """``y`` against t − t0 (s), with t0 marked; a log axis when ``log`` and rows exist."""
    fig = Figure(figsize=(5, 3))
    ax = fig.add_subplot()
    ax.plot(t - t0, y, ".", ms=3)
    ax.axvline(0.0, color="grey", lw=0.8)
    ax.set(
        xlabel="t − t0 (s)", ylabel=ylabel, yscale="log" if log and np.size(y) else "linear"
    )  # no usable row: no log axis
    return fig


def write_estimator_report(
    path: str | os.PathLike,
    title: str,
    outcome,
    scale_m: float | None,
    figure: Figure,
    warnings: Sequence[str],
    texts: Sequence[str],
    inputs: Sequence[str | os.PathLike],
    parameters: Mapping[str, Any],
    track: tuple[np.ndarray, float] = (np.empty(0), 0.0),
    truth: float | None = None,
    record: str | None = None,
) -> Path:
    """Write the report of an estimator :class:`~sedtrack.estimators.workflow.Outcome`.

    The summary (:func:`sedtrack.reporting.summary.estimator_lines`: ``track`` is the
    usable rows' times (s) and t0, ``truth`` the quantity's true value in a synthetic
    folder, ``record`` what to record instead when an estimator failed), the warnings
    given, one per failed estimator and the rows dropped, then ``texts`` (notes in the
    summary too), the estimates (in metres too when ``scale_m``, the length that scales
    them, is known), the figure, and provenance (``inputs`` hashed, ``parameters``).
    """
    rep = Report(title)
    table = estimates_table(list(outcome.estimates.values()), scale_m)
    lines = estimator_lines(title, outcome, table, *track, truth, record)
    rep.summary([lines[0], *(("note", text) for text in texts), *lines[1:]])
    rep.section("Estimates")
    notes = failure_notes(outcome)
    if outcome.rows_dropped:
        notes.append(rows_note(outcome))
    for w in list(warnings) + notes:
        rep.warning(w)
    for text in texts:
        rep.text(text)
    if outcome.estimates:
        rep.table(table, "Estimates with their 1σ")
    rep.figure(figure, "The fall after the inversion instant t0")
    rep.provenance(inputs, parameters)
    return rep.write(path)
