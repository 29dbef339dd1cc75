"""Column names on disk: every column of a written table carries its unit (docs/files.md).

Inside sedtrack the tables keep their short names and SI units with angles in radians
(:mod:`sedtrack.files.schema`: ``t``, ``x1``, ``theta``…), as the theory and the
estimators use them.  At the file boundary, and only there, :func:`to_disk` renames them
to the convention ``t_s``, ``x1_m``, ``theta_deg`` and converts radians to degrees, and
:func:`from_disk` undoes it when a table is read (:func:`read_table`).  A file in the
legacy form (short names, radians) is read as it is, with a one-line notice.

:data:`ON_DISK` is the one table of that mapping; a column it does not list is written
under its own name, which must then carry its unit already (``x_px``, ``r_px``) or be
dimensionless or a word (``xi``, ``quality``, ``camera``): :data:`UNITLESS`.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class DiskColumn:
    """One column at the file boundary: its internal name and unit, its name and unit on
    disk, and the factor from the internal unit to the disk's (value_disk = factor x value)."""

    internal: str
    disk: str
    unit: str
    factor: float = 1.0


_DEG = math.degrees(1.0)

#: internal name -> how it is written (the tracks, pair, truth and truth-frames tables).
ON_DISK: dict[str, DiskColumn] = {
    c.internal: c
    for c in (
        DiskColumn("t", "t_s", "s"),
        *(DiskColumn(f"{a}{k}", f"{a}{k}_m", "m") for k in (1, 2) for a in "xyz"),
        DiskColumn("gap", "gap_m", "m"),
        *(DiskColumn(f"{a}{k}_sigma", f"{a}{k}_sigma_m", "m") for k in (1, 2) for a in "xyz"),
        DiskColumn("gap_sigma", "gap_sigma_m", "m"),
        DiskColumn("theta", "theta_deg", "deg", _DEG),
        DiskColumn("phi1", "phi1_deg", "deg", _DEG),
        DiskColumn("phi2", "phi2_deg", "deg", _DEG),
        DiskColumn("angle", "angle_deg", "deg", _DEG),
        DiskColumn("level", "level_grey", "grey levels"),
        DiskColumn("rms", "rms_grey", "grey levels"),
    )
}
_FROM_DISK = {c.disk: c for c in ON_DISK.values()}

#: Unit suffixes a column name may end with, and what they mean.
SUFFIXES = {
    "_s": "seconds",
    "_m": "metres",
    "_um": "micrometres",
    "_px": "pixels",
    "_deg": "degrees",
    "_grey": "grey levels (0-255)",
    "_frac": "a fraction (relative, dimensionless)",
    "_status": "a word: what became of it (converged, failed: why…)",
    "_inside": "yes or no: the truth lies inside the fitted interval",
}

#: Columns that are words or counts, or dimensionless numbers, so carry no unit suffix:
#: name -> what it is.  Its qualified forms (:func:`has_unit`) follow it.
UNITLESS = {
    "frame": "frame index (count)",
    "field": "field of an interlaced frame, 0 or 1",
    "camera": "camera name, a word",
    "views": "views a centre is from: 2, 1 or 0",
    "sphere": "1 = heavy, 2 = light",
    "quality": "bit flags (sedtrack.files.quality)",
    "rim": "fraction of the rim visible, 0 to 1",
    "xi": "ξ = 2 gap/(a1 + a2)",
    "folder": "experiment folder, relative to ROOT",
    "kind": "kind of experiment (experiment.toml)",
    "status": "what became of the folder, a word",
    "reason": "why it failed, words",
    "mu_f": "friction coefficient μf",
    "xi_L": "large bump height ξL = 2δL/(a1 + a2)",
    "xi0_exact": "nominal separation ξ0, exact-mobility fit",
    "xi0_leading": "nominal separation ξ0, leading-order fit",
    "xi0_paper": "nominal separation ξ0, eq. (3.2)",
    "delta0_over_a_exact": "roughness δ0/a, Brenner's exact mobility",
    "delta0_over_a_lubrication": "roughness δ0/a, lubrication law",
    "delta0_over_a_paper": "roughness δ0/a, eq. (3.1)",
    "gamma": "density ratio γ = (ρ2 − ρ)/(ρ1 − ρ)",
    "lambda": "size ratio λ = a2/a1",
    "offset": "far-field offset Δŷ0 (mean radii), figure 13",
    "ln_xi90": "ln ξ at θ = 90°, figure 13",
    "rotations": "figure 14's fit (b)",
    "theta_at_inversion": "θ at inversion",
    "rms_xi": "RMS of ξ, tracked against the truth",
    "rows": "rows of the pair table (count)",
    "usable_rows": "rows without a spoiling quality flag (count)",
    "rows_dropped": "rows dropped by their quality flags (count)",
    "estimators_failed": "estimators that refused the track (count)",
    "xi_min_usable_rows": "smallest ξ over the usable rows",
}

#: Batch-summary keys renamed outright (the rest by :func:`summary_column`).
_SUMMARY_RENAMES = {"seconds": "time_s"}
_UNITS_IN_KEYS = {"deg": "deg", "µm": "um", "s": "s", "m": "m"}
_BRACKETS = re.compile(r"\(([^)]*)\)")
#: What may follow a quantity's name: an interval's end and level, its 1σ and systematic
#: part, whether it is the answer or a reference estimate, a fit's tag, a synthetic
#: folder's truth.
_QUALIFIERS = re.compile(
    r"(_(lower|upper|sys|sigma|answer|reference|status|truth|inside|\d+(_\d+)?pct|1sigma"
    r"|fit_[a-z]))+$"
)


def summary_column(key: str) -> str:
    """A batch-summary key as its column name on disk: words joined by ``_``, a unit in
    brackets moved to the end as its suffix (``"beta0 (deg) lower 68.3%"`` ->
    ``beta0_lower_68_3pct_deg``, ``"rms gap (µm)"`` -> ``rms_gap_um``, ``"xi_L (fit c)"``
    -> ``xi_L_fit_c``)."""
    if key in _SUMMARY_RENAMES:
        return _SUMMARY_RENAMES[key]
    unit = ""

    def words(m: re.Match) -> str:
        nonlocal unit
        kept = []
        for part in (p.strip() for p in m[1].split(",")):
            if part in _UNITS_IN_KEYS:
                unit = _UNITS_IN_KEYS[part]
            else:
                kept.append(part)
        return " ".join(kept)

    base = _BRACKETS.sub(words, key).replace("%", "pct").replace("σ", "sigma")
    name = re.sub(r"[^0-9A-Za-z]+", "_", base).strip("_")
    name = re.sub(r"(\d)_pct", r"\1pct", name)
    return f"{name}_{unit}" if unit else name


def has_unit(name: str) -> bool:
    """True when ``name`` ends with a unit suffix (:data:`SUFFIXES`) or is declared
    unitless (:data:`UNITLESS`), alone or with qualifiers (``_lower``, ``_upper``, a level
    ``_68_3pct``, ``_sigma``, ``_sys_1sigma``, ``_answer`` or ``_reference``, a fit's tag
    ``_fit_c``, ``_truth``)."""
    if any(name.endswith(s) for s in SUFFIXES):
        return True
    return name in UNITLESS or _QUALIFIERS.sub("", name) in UNITLESS


def to_disk(df: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``df`` with the columns of :data:`ON_DISK` renamed and converted."""
    out = df.copy()
    for name in df.columns:
        col = ON_DISK.get(name)
        if col is not None and col.factor != 1.0:
            out[name] = out[name] * col.factor
    return out.rename(columns={n: ON_DISK[n].disk for n in df.columns if n in ON_DISK})


def from_disk(df: pd.DataFrame, source: str | Path = "table") -> pd.DataFrame:
    """The internal form of a table read from disk (:func:`to_disk` undone).

    A table in the legacy form (short names, radians) is returned as it is, after a
    one-line notice on stderr naming the file.
    """
    old = [n for n in df.columns if n in ON_DISK]
    if old:
        print(
            f"sedtrack: note: {source} has column names without units ({', '.join(old)}; "
            "angles in radians), as older versions of sedtrack wrote it; read as such",
            file=sys.stderr,
        )
    out = df.rename(columns={n: _FROM_DISK[n].internal for n in df.columns if n in _FROM_DISK})
    for name in df.columns:
        col = _FROM_DISK.get(name)
        if col is not None and col.factor != 1.0:
            out[col.internal] = out[col.internal] / col.factor
    return out


def summary_to_disk(table: pd.DataFrame) -> pd.DataFrame:
    """The batch summary table with its columns named by :func:`summary_column`."""
    return table.rename(columns={k: summary_column(k) for k in table.columns})


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV table that sedtrack wrote (tracks, pair, truth) in its internal form."""
    return from_disk(pd.read_csv(path), path)
