"""Separations ξ binned by θ across many runs: the measured points of the paper's figure 15.

Rows of one run are strongly correlated (one encounter passes through a bin in a few
consecutive frames), so a run counts once per bin: each run's rows whose ξ is usable
(no :data:`XI_UNUSABLE` flag; CONTACT, discs touching in the image, is kept: it is
where contact is measured) are averaged within the bin first, then the bin's mean and
standard deviation are taken across runs.  The ±1 SD of figure 15 is this spread
between runs.  :func:`figure` draws it, each point labelled with its number of runs.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.tracking.flags import Quality

#: Quality flags that make a row's ξ and θ unusable: no position, a cut or hidden
#: disc, a failed fit, or uncertain identities.  PLANE (a plane of motion off the side
#: view) is not one: θ and ξ are 3-D (tracking.fuse); it spoils only φ
#: (pair_report.PHI_UNUSABLE).
XI_UNUSABLE = (Quality.MISSING | Quality.BORDER | Quality.OCCLUDED | Quality.FIT
               | Quality.IDENTITY)

#: Default bin edges in degrees: 5° bins from 0° to 90°.
EDGES_DEG = np.arange(0.0, 95.0, 5.0)


def xi_by_theta(runs: Mapping[str, pd.DataFrame], edges_deg=EDGES_DEG) -> pd.DataFrame:
    """Per θ bin: ``theta_lo, theta_hi, theta_mid`` (deg), ``runs``, ``mean_xi``, ``sd_xi``.

    ``runs`` maps a run's name to its pair table (schema.PAIR; ``theta`` in radians).
    ``sd_xi`` is the sample standard deviation across runs (NaN with fewer than two);
    bins no run reaches are left out.
    """
    edges = np.asarray(edges_deg, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError(f"edges_deg = {edges_deg!r}: must be increasing, at least two edges")
    per_run = []
    for name, df in runs.items():
        good = df[(df["quality"].to_numpy() & int(XI_UNUSABLE)) == 0]
        k = np.digitize(np.degrees(good["theta"].to_numpy()), edges) - 1
        inside = (k >= 0) & (k < edges.size - 1)
        means = good["xi"][inside].groupby(k[inside]).mean()
        per_run.append(pd.DataFrame({"bin": means.index, "xi": means.to_numpy(), "run": name}))
    if not per_run:
        raise ValueError("runs is empty: give at least one pair table")
    long = pd.concat(per_run, ignore_index=True)
    stats = long.groupby("bin")["xi"].agg(runs="count", mean_xi="mean", sd_xi="std")
    b = stats.index.to_numpy()
    return pd.DataFrame({
        "theta_lo": edges[b], "theta_hi": edges[b + 1], "theta_mid": (edges[b] + edges[b + 1]) / 2,
        "runs": stats["runs"].to_numpy(), "mean_xi": stats["mean_xi"].to_numpy(),
        "sd_xi": stats["sd_xi"].to_numpy(),
    })


def figure(table: pd.DataFrame) -> Figure:
    """Mean ξ per θ bin with ±1 SD across runs (figure 15's measured points)."""
    fig = Figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    ax.errorbar(table["theta_mid"], table["mean_xi"], yerr=table["sd_xi"].fillna(0.0),
                fmt="o", capsize=3, label="measured, mean ± 1 SD across runs")
    for row in table.itertuples():
        ax.annotate(str(row.runs), (row.theta_mid, row.mean_xi), textcoords="offset points",
                    xytext=(4, 4), fontsize="x-small")
    ax.set(xlabel="θ (deg)", ylabel="ξ")
    ax.legend(fontsize="small")
    return fig
