"""A fit's outcome as people and files read it: status, record, summary values.

A fit step ends in one of three ways: a :class:`~sedtrack.fits.engine.FitResult`, a
reason string (the track or the model refused it) or :class:`Skipped` (its settings are
absent).  :func:`fit_status` names the outcome in one line, :func:`fit_record` writes it
as strict-JSON-able data (``fits.json``, ``batch.json``) and :func:`summary_values` gives
a converged fit's values for a summary table.  Angles are degrees in every record
(:data:`ANGLES`, named ``*_deg``), radians in the fits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from sedtrack.fits.engine import ANGLES, FitResult


def level_label(level: float) -> str:
    """An interval's level as people read it: 0.6827 → '68.3%'."""
    return f"{100 * level:.3g}%"


def estimates_table(res: FitResult) -> pd.DataFrame:
    """A fit's estimates for people (:meth:`~sedtrack.fits.engine.FitResult.table_for_people`:
    angles in degrees, named ``*_deg``, the level of every interval in a ``level`` column)."""
    return res.table_for_people()


@dataclass(frozen=True)
class Skipped:
    """A fit that was not attempted (its settings are absent), with the reason."""

    reason: str


def fit_status(res: FitResult | str | Skipped) -> str:
    """'converged', 'at bound: NAMES', 'not converged', 'failed: REASON' (a string) or
    'skipped: REASON'."""
    if isinstance(res, Skipped):
        return f"skipped: {res.reason}"
    if isinstance(res, str):
        return f"failed: {res}"
    if res.at_bound:
        return f"at bound: {', '.join(res.at_bound)}"
    return "converged" if res.converged else "not converged"


def fit_failed(status: str) -> bool:
    """Whether a :func:`fit_status` is a failure that fails its folder: the fit was
    asked for and failed, or did not converge (a skipped fit, or one that ended on a
    physical bound, is not)."""
    return status.startswith("failed") or status == "not converged"


def fit_record(res: FitResult | str | Skipped) -> dict:
    """A fit as strict-JSON-able data: status, estimates (angles in degrees, ``*_deg``),
    notes, warnings, χ², the correlations of the varied parameters and, when the fit
    modelled serially correlated errors, ρ and τ_int (``serial_correlation``)."""
    out: dict = {"status": fit_status(res)}
    if not isinstance(res, FitResult):
        return out
    corr = res.correlations
    out.update(
        estimates=estimates_table(res).to_dict("records"),
        notes=list(res.notes),
        warnings=list(res.warnings),
        chisqr=res.chisqr,
        redchi=res.redchi,
        ndata=res.ndata,
        level=res.settings.level,
        correlations={
            str(i): {str(j): float(corr.loc[i, j]) for j in corr.columns} for i in corr.index
        },
    )
    if res.serial is not None:
        out["serial_correlation"] = res.serial.record()
    return out


def summary_values(res: FitResult, names: Sequence[str], tag: str = "") -> dict[str, float]:
    """A converged fit's values and interval ends for a summary table: ``"NAME"``,
    ``"NAME lower 68.3%"``, ``"NAME upper 68.3%"`` (the fit's level; angles in degrees,
    ``"NAME (deg)"``; ``tag`` is appended in the parentheses, e.g. ``"xi_L (fit c)"``)
    and the systematic part's 1σ, ``"NAME sys 1σ"``."""
    out = {}
    level = level_label(res.settings.level)
    for name in names:
        e = res[name]
        angle = name in ANGLES
        f = math.degrees(1.0) if angle else 1.0
        unit = ", ".join(u for u in ("deg" if angle else "", tag) if u)
        key = f"{name} ({unit})" if unit else name
        out.update(
            {
                key: e.value * f,
                f"{key} lower {level}": e.lower * f,
                f"{key} upper {level}": e.upper * f,
                f"{key} sys 1σ": e.sys_sigma * f,
            }
        )
    return out
