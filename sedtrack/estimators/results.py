"""An estimator outcome as people and files read it: one line per estimate, the notes,
and the results file (``roughness.json``, ``separation.json``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from sedtrack.estimators.formulas import Estimate
from sedtrack.files import io


def require_estimates(outcome) -> None:
    """Raise ValueError with every estimator's reason when none of them succeeded."""
    if not outcome.estimates:
        raise ValueError(
            "no estimator succeeded: "
            + "; ".join(f"{name}: {why}" for name, why in outcome.failed.items())
        )


def failure_notes(outcome) -> list[str]:
    """One line per estimator that failed: its name and its reason."""
    return [f"estimator {name} failed: {why}" for name, why in outcome.failed.items()]


def rows_note(outcome) -> str:
    """The rows the estimators used and those dropped, and why rows are dropped."""
    return (
        f"{outcome.rows_used} rows used, {outcome.rows_dropped} dropped "
        "(unusable quality flags or no value)"
    )


def format_estimate(e: Estimate, scale_m: float | None, symbol: str) -> str:
    """One terminal line: value ± σ (noise, t0), and in metres when ``scale_m`` is known."""
    line = (
        f"{symbol} = {e.value:.4g} ± {e.sigma:.2g}  (noise ±{e.sigma_noise:.2g}, "
        f"t0 ±{e.sigma_t0:.2g})"
    )
    if scale_m is not None:
        line += f"  → {e.value * scale_m * 1e6:.4g} ± {e.sigma * scale_m * 1e6:.2g} µm"
    return f"{line}   [{e.method}]"


def write_results(
    path: Path, estimates: Mapping[str, Estimate], scale_m: float | None, inputs: dict
) -> Path:
    """Write ``path`` (``roughness.json`` or ``separation.json``) atomically
    (:func:`sedtrack.files.io.write_json`): the inputs used and every estimate, each with
    its method's name (``"method_name"``, as ``--methods`` spells it)."""
    rows = []
    for method, e in estimates.items():
        row = {"method_name": method, **e.as_dict()}
        if scale_m is not None:
            row["value_m"] = e.value * scale_m
            row["sigma_m"] = e.sigma * scale_m
        rows.append(row)
    return io.write_json(path, {"inputs": inputs, "estimates": rows})
