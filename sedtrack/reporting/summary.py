"""The summary at the top of every report, in plain words, built from the results.

A summary is a list of ``(verdict, sentence)`` (:meth:`sedtrack.reporting.html.Report.summary`):
``measured`` (which folder, how many rows usable, over what time and θ), ``result`` (a
fitted value with its interval, level and unit), ``pass`` / ``fail`` (a check: a fit
converged, the truth of a synthetic folder lies inside the interval, no tracked surfaces
overlap), ``record instead`` (a record too short for a fit: what to record, computed by
:mod:`sedtrack.reporting.advice`) and ``note``.  The numbers are those of the report's
tables, rounded to four significant digits.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from sedtrack.files.quality import usable
from sedtrack.fits.engine import FitResult
from sedtrack.fits.records import Skipped, level_label

Line = tuple[str, str]

#: Marks the part of a fit's reason that says what to record instead (the pair step
#: appends :func:`sedtrack.reporting.advice.trajectory_advice` after it).
RECORD = "what to record instead: "

#: A fitted parameter as people read it: (symbol, unit after the number).  The names
#: are those of :meth:`~sedtrack.fits.engine.FitResult.table_for_people`.
SYMBOLS = {
    "beta0_deg": ("β0", "°"),
    "theta0_deg": ("θ0", "°"),
    "phi_L_deg": ("ΦL", "°"),
    "mu_f": ("μf", ""),
    "xi_L": ("ξL", ""),
    "xi_S": ("ξS", ""),
    "c1_deg": ("φ1's offset c1", "°"),
    "c2_deg": ("φ2's offset c2", "°"),
    "offset": ("Δŷ0", " mean radii"),
    "ln_xi90": ("ln ξ90", ""),
}


def _sym(name: str) -> tuple[str, str]:
    """(symbol, unit after the number) of a fitted parameter (:data:`SYMBOLS`)."""
    return SYMBOLS.get(name, (name, ""))


def num(value: float) -> str:
    """A number as the summary shows it: four significant digits."""
    return f"{value:.4g}"


def distinct(*values: float) -> list[str]:
    """``values`` with the fewest significant digits, four or more, at which two values
    that differ also read differently (a truth just outside an interval's end must not
    print as that end)."""
    for digits in range(4, 17):
        shown = [f"{v:.{digits}g}" for v in values]
        if all(
            shown[a] != shown[b]
            for a in range(len(values))
            for b in range(a)
            if values[a] != values[b]
        ):
            return shown
    return shown


def measured_pair(name: str, pair: pd.DataFrame) -> Line:
    """What a pair table holds: rows, usable rows, the time and θ (deg) and ξ ranges."""
    good = usable(pair, "xi") & np.isfinite(pair["xi"].to_numpy(float))
    t = pair["t"].to_numpy(float)
    text = (
        f"{name}: {len(pair)} frames tracked over t = {num(t.min())}–{num(t.max())} s; "
        f"{int(good.sum())} rows have a usable ξ"
    )
    if good.any():
        th = np.degrees(pair["theta"].to_numpy(float)[good])
        xi = pair["xi"].to_numpy(float)[good]
        text += (
            f", over θ = {num(th.min())}–{num(th.max())}° and ξ = {num(xi.min())}–{num(xi.max())}"
        )
    return "measured", text


def fit_lines(title: str, res, beside: pd.DataFrame | None = None) -> list[Line]:
    """A fit's lines: its values with their intervals, converged or not, the truth
    inside each interval (``beside``: :func:`sedtrack.reporting.truth.truth_beside_fit`),
    or why it was not made (``record instead`` when the reason says what to record)."""
    if not isinstance(res, FitResult):
        reason = getattr(res, "reason", res)
        if RECORD in reason:
            head, advice = reason.split(RECORD, 1)
            return [("record instead", f"{title}: not fitted ({head.rstrip('; ')}); {advice}")]
        return [("note" if isinstance(res, Skipped) else "fail", f"{title}: not fitted: {reason}")]
    table = res.table_for_people()
    free = table[~table["fixed"]]
    values = ", ".join(
        f"{_sym(r.name)[0]} = {num(r.value)} [{num(r.lower)}, {num(r.upper)}]{_sym(r.name)[1]}"
        for r in free.itertuples()
    )
    held_text = ", ".join(
        f"{_sym(r.name)[0]} = {num(r.value)}{_sym(r.name)[1]}"
        for r in table[table["fixed"]].itertuples()
    )
    out: list[Line] = [
        (
            "result",
            f"{title}: {values} ({level_label(res.settings.level)} intervals, {res.ndata} points"
            + (f"; held: {held_text}" if held_text else "")
            + ")",
        )
    ]
    if res.at_bound:
        out.append(("fail", f"{title}: the fit ended on a bound of {', '.join(res.at_bound)}"))
    elif res.converged:
        out.append(("pass", f"{title}: the fit converged (reduced χ² {num(res.redchi)})"))
    else:
        out.append(("fail", f"{title}: the fit did not converge"))
    for r in free[free["at_limit"] != ""].itertuples():
        sym = _sym(r.name)[0]
        out.append(
            (
                "note",
                f"{title}: the {r.at_limit} end of {sym}'s interval is its physical bound: "
                "these data do not determine it",
            )
        )
    if beside is not None:
        out += truth_lines(title, beside)
    return out


def truth_lines(title: str, beside: pd.DataFrame) -> list[Line]:
    """One check per fitted quantity with a truth: inside its interval, or not."""
    out: list[Line] = []
    for r in beside.to_dict("records"):
        unit = "°" if r["unit"] == "deg" else ""
        if r["truth inside"] in ("yes", "no"):
            inside = r["truth inside"] == "yes"
            truth, lower, upper, fit = distinct(r["truth"], r["lower"], r["upper"], r["fit"])
            out.append(
                (
                    "pass" if inside else "fail",
                    f"{title}: the truth {r['quantity']} = {truth}{unit} lies "
                    f"{'inside' if inside else 'outside'} the interval "
                    f"[{lower}, {upper}]{unit} (fit {fit}{unit})",
                )
            )
        elif r["truth inside"] == "differs":
            out.append(
                (
                    "note",
                    f"{title}: {r['quantity']} = {num(r['fit'])}{unit}, "
                    f"the truth is {num(r['truth'])}{unit}",
                )
            )
    return out


def overlap_line(pair: pd.DataFrame) -> Line:
    """The check that no usable row has the surfaces overlapping (ξ < 0)."""
    good = usable(pair, "xi")
    n = int((pair["xi"][good] < 0).sum())
    if n:
        return (
            "fail",
            f"ξ < 0 on {n} usable rows: the tracked surfaces overlap there, so the "
            "tracking is wrong there",
        )
    return "pass", "no usable row has ξ < 0 (the tracked surfaces never overlap)"


def truth_error_line(errors: pd.DataFrame) -> Line:
    """The tracking's RMS error against the synthetic truth, per quantity."""
    parts = [
        f"{r.quantity} {num(r.rms)}{(' ' + r.unit) if r.unit else ''}"
        for r in errors.itertuples()
        if r.rows
    ]
    return "result", "tracked minus true, RMS over the usable rows: " + ", ".join(parts)


def estimator_lines(
    name: str,
    outcome,
    table: pd.DataFrame,
    t: np.ndarray,
    t0: float,
    truth: float | None,
    record: str | None,
) -> list[Line]:
    """An estimator report's lines: the fall measured, each answer with its 1σ (and
    the references beside it), the truth inside value ± 1σ or not, the estimators
    that failed, and what to record instead (``record``).  ``table`` is
    :func:`sedtrack.reporting.estimates.estimates_table`; ``t`` the usable rows' times."""
    after = t >= t0
    out: list[Line] = [
        (
            "measured",
            f"{name}: {outcome.rows_used} usable rows ({outcome.rows_dropped} dropped), "
            f"{int(after.sum())} of them after the inversion at t0 = {num(t0)} s, up to "
            f"{num(t.max() - t0) if t.size else 0} s after it",
        )
    ]
    for r in table.to_dict("records"):
        est = outcome.estimates[_method_of(outcome, r["method"])]
        microns = (
            f" ({num(r['value (µm)'])} ± {num(r['sigma (µm)'])} µm)" if "value (µm)" in r else ""
        )
        text = (
            f"{r['quantity']} = {num(r['value'])} ± {num(r['sigma'])} (1σ, 68.3%){microns} "
            f"by {r['method']}"
        )
        if est.role == "answer":
            out.append(("result", text))
            if truth is not None:
                inside = truth_inside(r["value"], r["sigma"], truth)
                out.append(
                    (
                        "pass" if inside else "fail",
                        f"the truth {r['quantity']} = {num(truth)} lies "
                        f"{'inside' if inside else 'outside'} {num(r['value'])} ± "
                        f"{num(r['sigma'])}",
                    )
                )
        else:
            out.append(("note", f"reference (biased, not the answer): {text}"))
    for method, why in outcome.failed.items():
        out.append(("fail", f"estimator {method} failed: {why}"))
    if record is not None:
        out.append(("record instead", record))
    return out


def truth_inside(value: float, sigma: float, truth: float) -> bool:
    """Whether ``truth`` lies in value ± sigma (an estimator's 1σ, 68.3 % interval)."""
    return abs(value - truth) <= sigma


def _method_of(outcome, label: str) -> str:
    """The key of ``outcome.estimates`` whose estimate's method is ``label``."""
    return next(k for k, e in outcome.estimates.items() if e.method == label)


def batch_lines(members: Sequence, records: Iterable[tuple[str, str]]) -> list[Line]:
    """The batch index's lines: folders by kind and status, each failure with its
    reason, the truth checks of every folder counted, and what to record instead
    (``records``: (folder, fit status) pairs whose reason says so)."""
    kinds: dict[str, int] = {}
    for m in members:
        kinds[m.kind] = kinds.get(m.kind, 0) + 1
    failed = [m for m in members if not m.ok]
    out: list[Line] = [
        (
            "measured",
            f"{len(members)} experiment folders ("
            + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
            + f"): {len(members) - len(failed)} succeeded, {len(failed)} failed",
        )
    ]
    out += [("fail", f"{m.name} ({m.kind}): {m.reason}") for m in failed]
    checks = [
        (m.name, k.removesuffix(" truth inside"), v)
        for m in members
        for k, v in m.summary.items()
        if k.endswith(" truth inside") and v in ("yes", "no")
    ]
    if checks:
        outside = [f"{n}: {q}" for n, q, v in checks if v == "no"]
        out.append(
            (
                "fail" if outside else "pass",
                f"the truth lies inside {len(checks) - len(outside)} of the {len(checks)} fitted "
                "intervals of the synthetic folders"
                + (f"; outside: {', '.join(outside)}" if outside else ""),
            )
        )
    for folder, status in records:
        head, advice = status.split(RECORD, 1)
        out.append(
            ("record instead", f"{folder}: {head.removeprefix('skipped: ').rstrip('; ')}; {advice}")
        )
    return out


def record_statuses(members: Sequence, keys: Mapping[str, str]) -> list[tuple[str, str]]:
    """(``folder — fit``, status) of each member fit whose status says what to record
    instead; ``keys`` maps a summary key (``"offset status"``) to the fit's name."""
    return [
        (f"{m.name}, {label}", m.summary[key])
        for m in members
        for key, label in keys.items()
        if isinstance(m.summary.get(key), str) and RECORD in m.summary[key]
    ]
