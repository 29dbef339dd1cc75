"""Separations ξ binned by θ across many runs: the measured points of the paper's figure 15.

:func:`points_by_theta` bins one (θ, ξ) point per run: an inverted pair's θ at
inversion and its ξ0 of the chosen estimator (eq. (3.2), or the whole-track fit:
``SeparationSettings.estimator``), the paper's own measured points and the input of
figure 15's fit (:mod:`sedtrack.fits.separations`).  Each bin gives the number of runs,
their mean ξ and their sample standard deviation (ddof = 1): the ±1 SD of figure 15 is
this spread between runs.  Bins are ``[lo, hi)``, the last closed (``[lo, hi]``), so a
run at exactly the last edge (θ = 90°) is counted.
:func:`sedtrack.reporting.fit_figures.binned_figure` draws the table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Default bin edges in degrees: 5° bins from 0° to 90°.
EDGES_DEG = np.arange(0.0, 95.0, 5.0)


def _edges(edges_deg) -> np.ndarray:
    edges = np.asarray(edges_deg, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError(f"edges_deg = {edges_deg!r}: must be increasing, at least two edges")
    return edges


def outside_edges(theta_deg, edges_deg) -> np.ndarray:
    """Whether each angle (deg) lies outside ``[edges[0], edges[-1]]``, in no bin."""
    edges = _edges(edges_deg)
    theta = np.asarray(theta_deg, dtype=float)
    return ~((theta >= edges[0]) & (theta <= edges[-1]))


def _bin_index(theta_deg: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each angle's bin (``[lo, hi)``, the last closed: ``[lo, hi]``, so θ = 90° at an
    edge of 90° counts) and whether it falls inside the edges."""
    k = np.minimum(np.digitize(theta_deg, edges) - 1, edges.size - 2)
    return k, ~outside_edges(theta_deg, edges)


def _across_runs(long: pd.DataFrame, edges: np.ndarray) -> pd.DataFrame:
    """Per bin, from one value per run and bin (columns ``bin``, ``xi``): runs, mean, SD."""
    stats = long.groupby("bin")["xi"].agg(runs="count", mean_xi="mean", sd_xi="std")
    b = stats.index.to_numpy(dtype=int)
    return pd.DataFrame(
        {
            "theta_lo": edges[b],
            "theta_hi": edges[b + 1],
            "theta_mid": (edges[b] + edges[b + 1]) / 2,
            "runs": stats["runs"].to_numpy(),
            "mean_xi": stats["mean_xi"].to_numpy(),
            "sd_xi": stats["sd_xi"].to_numpy(),
        }
    )


def points_by_theta(points: pd.DataFrame, edges_deg=EDGES_DEG) -> pd.DataFrame:
    """Per θ bin: ``theta_lo, theta_hi, theta_mid`` (deg), ``runs``, ``mean_xi``, ``sd_xi``
    (NaN with fewer than two runs), from one (θ, ξ) point per run; bins no run reaches
    are left out.

    ``points`` has ``theta_deg`` and ``xi``, one row per run: an inverted pair's θ at
    inversion and its ξ0 (of the chosen estimator: eq. (3.2) or the whole-track fit),
    the measured points of figure 15.  Points outside the edges are left out
    (:func:`outside_edges` counts them for a warning).
    """
    edges = _edges(edges_deg)
    if points.empty:
        raise ValueError("points is empty: give at least one (theta_deg, xi) point")
    k, inside = _bin_index(points["theta_deg"].to_numpy(dtype=float), edges)
    long = pd.DataFrame({"bin": k[inside], "xi": points["xi"].to_numpy(dtype=float)[inside]})
    return _across_runs(long, edges)
