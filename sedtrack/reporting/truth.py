"""Truth beside the fit: for a synthetic folder (its ``truth.json``, written by
``sedtrack simulate``), each fitted quantity's true value, the fit, its interval and
whether the truth lies inside, with β0 in the fits' fold.

β0 is the angle from the line of centres to the nearest large bump at first contact,
with the sign of the paper's figure 3.  The bumps repeat every ΦL, so β0 and β0 + k·ΦL
are the same start: fits and truth are both shown folded into
:data:`sedtrack.files.units.BETA0_RANGE` (:func:`sedtrack.files.units.fold_beta0`), and
the truth is inside when one of its images β0 + k·ΦL lies in the interval (a fit at
−44.99° with ΦL = 45° has found the truth 0°, one period away).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from sedtrack.files.units import BETA0_RANGE, fold_beta0
from sedtrack.fits.engine import FitResult

#: Fitted name -> (truth.json key, shown as, factor from the fit's unit, unit shown).
QUANTITIES = {
    "beta0": ("beta0_deg", "β0", math.degrees(1.0), "deg"),
    "mu_f": ("mu_f", "μf", 1.0, ""),
    "xi_L": ("xi_L", "ξL", 1.0, ""),
    "xi_S": ("xi_S", "ξS", 1.0, ""),
    "phi_L": ("phi_L_deg", "ΦL", math.degrees(1.0), "deg"),
}


def fold_text(phi_L_deg: float) -> str:
    """The fold in words, for the report."""
    return (
        f"β0 is the angle from the line of centres to the nearest large bump at first "
        f"contact, signed as in the paper's figure 3. The large bumps repeat every "
        f"ΦL = {phi_L_deg:.4g}°, so β0 and β0 ± {phi_L_deg:.4g}° are the same start: truth "
        f"and fit are both shown folded into {BETA0_RANGE} = (−{phi_L_deg:.4g}°, 0°], and the "
        "truth counts as inside when any of its images β0 + k·ΦL lies in the interval."
    )


def _nearest_image(truth: float, value: float, period: float) -> float:
    """``truth + k·period`` nearest ``value``."""
    return truth + period * round((value - truth) / period)


def truth_beside_fit(
    res: FitResult, truth: Mapping, held: Mapping[str, float] | None = None
) -> pd.DataFrame | None:
    """One row per fitted quantity the truth knows: quantity, unit, truth, fit, lower,
    upper, level, "truth inside" (yes/no), then one per value the fit ``held`` fixed
    (name -> value in the shown unit, e.g. ``{"phi_L": 45.0, "xi_S": 0.012}``) beside its
    truth.  β0 is folded by the ΦL held (or the truth's).  None when the truth knows
    none of the fit's quantities."""
    held = dict(held or {})
    phi_L_deg = held.get("phi_L", truth.get("phi_L_deg"))
    rows = []
    for est in res.estimates:
        spec = QUANTITIES.get(est.name)
        if spec is None or truth.get(spec[0]) is None:
            continue
        key, shown, factor, unit = spec
        true = float(truth[key])
        value, lower, upper = (factor * v for v in (est.value, est.lower, est.upper))
        judged = true
        if est.name == "beta0" and phi_L_deg:
            true, value = fold_beta0(true, phi_L_deg), fold_beta0(value, phi_L_deg)
            lower, upper = (
                value - (factor * est.value - lower),
                value + (upper - factor * est.value),
            )
            judged = _nearest_image(true, value, phi_L_deg)
        inside = lower <= judged <= upper if math.isfinite(lower + upper) else None
        rows.append(
            {
                "quantity": shown + (" (fixed)" if est.fixed else ""),
                "unit": unit,
                "truth": true,
                "fit": value,
                "lower": lower,
                "upper": upper,
                "level": f"{res.settings.level:.4g}",
                "truth inside": "—" if inside is None or est.fixed else ("yes" if inside else "no"),
            }
        )
    if not rows:
        return None
    for name, value in held.items():
        key, shown, _, unit = QUANTITIES[name]
        if truth.get(key) is not None:
            rows.append(
                {
                    "quantity": f"{shown} (held: fit settings)",
                    "unit": unit,
                    "truth": float(truth[key]),
                    "fit": value,
                    "truth inside": "same" if math.isclose(value, truth[key]) else "differs",
                }
            )
    return pd.DataFrame(rows)


def truth_summary(table: pd.DataFrame) -> dict[str, Any]:
    """Summary keys of a truth table: ``"NAME truth (UNIT)"`` and ``"NAME truth inside"``
    for each fitted quantity (the batch index shows them)."""
    out: dict[str, Any] = {}
    for row in table.to_dict("records"):
        if "held" in row["quantity"]:
            continue
        name = next(k for k, v in QUANTITIES.items() if row["quantity"].startswith(v[1]))
        unit = f" ({row['unit']})" if row["unit"] else ""
        out[f"{name} truth{unit}"] = row["truth"]
        out[f"{name} truth inside"] = row["truth inside"]
    return out


def fall_truth(truth: pd.DataFrame, t0: float, col: str) -> float:
    """A synthetic fall's true ``col`` (a pair-table column: ``gap`` in m, ``xi``) at the
    inversion instant ``t0`` (s), from its ``truth.csv``: what eqs. (3.1) and (3.2)
    estimate (δ0 = gap, ξ0 = ξ at t0)."""
    return float(np.interp(t0, truth["t"].to_numpy(float), truth[col].to_numpy(float)))
