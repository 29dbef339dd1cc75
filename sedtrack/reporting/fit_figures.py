"""The figures of the fits: figure 14's rotations with the fitted model, and ξ per θ bin
with the fitted (5.1) band of figure 15.  Degrees on every axis."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.fits.contact_fits import BAND_POINTS, SeparationOutcome
from sedtrack.fits.engine import FitResult
from sedtrack.fits.rotations import model_rotations
from sedtrack.fits.settings import ContactSettings
from sedtrack.model.encounter.ensemble import theta0_nodes


def rotation_figure(
    rows: pd.DataFrame, res: FitResult, contact: ContactSettings, lam: float, gamma: float
) -> Figure:
    """φ1, φ2 against θ: the fitted rows and the model at the fitted values (figure 14)."""
    theta = rows["theta"].to_numpy()
    grid = np.linspace(theta[0], theta[-1], 200)
    m1, m2 = model_rotations(
        contact.fixed(gamma, lam),
        res["beta0"].value,
        res["mu_f"].value,
        res["xi_L"].value,
        res["theta0"].value,
        grid,
    )
    fig = Figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    for col, name, model, off in (
        ("phi1", "φ1", m1, res["c1"].value),
        ("phi2", "φ2", m2, res["c2"].value),
    ):
        (line,) = ax.plot(
            np.degrees(theta), np.degrees(rows[col]), ".", ms=3, label=f"{name} measured"
        )
        ax.plot(
            np.degrees(grid),
            np.degrees(model + off),
            "-",
            color=line.get_color(),
            lw=1,
            label=f"{name} model, fitted",
        )
    ax.set(xlabel="θ (deg)", ylabel="rotation (deg)")
    ax.legend(fontsize="small")
    return fig


def binned_figure(
    table: pd.DataFrame,
    band: pd.DataFrame | None = None,
    label: str = "measured, mean ± 1 SD across runs",
) -> Figure:
    """Mean ξ per θ bin with ±1 SD across runs (figure 15's measured points).

    ``band`` (columns ``theta_deg, mean, sd``), when given, is the model's mean ⟨ξ⟩ of
    eq. (5.1) drawn as a line with its ±1 SD across the ensemble shaded.
    """
    fig = Figure(figsize=(5, 3.5))
    ax = fig.add_subplot()
    if band is not None:
        ax.plot(
            band["theta_deg"],
            band["mean"],
            "-",
            color="C1",
            lw=1,
            label="model ⟨ξ⟩, eq. (5.1), fitted",
        )
        ax.fill_between(
            band["theta_deg"],
            band["mean"] - band["sd"],
            band["mean"] + band["sd"],
            color="C1",
            alpha=0.2,
            lw=0,
            label="model ± 1 SD across the ensemble",
        )
    ax.errorbar(
        table["theta_mid"],
        table["mean_xi"],
        yerr=table["sd_xi"].fillna(0.0),
        fmt="o",
        color="C0",
        capsize=3,
        label=label,
    )
    for row in table.itertuples():
        ax.annotate(
            str(row.runs),
            (row.theta_mid, row.mean_xi),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize="x-small",
        )
    ax.set(xlabel="θ (deg)", ylabel="ξ")
    ax.legend(fontsize="small")
    return fig


def separation_figure(out: SeparationOutcome) -> Figure:
    """Figure 15: ⟨ξ⟩ ± 1 SD across runs per θ bin, with the fitted model's mean ± 1 SD
    of the (5.1) distribution when the fit was made."""
    band = None
    if out.model is not None:
        lo = max(
            math.radians(float(out.binned["theta_lo"].min())),
            float(theta0_nodes(out.model.n_theta0)[0]),
        )
        grid = np.linspace(lo, math.pi / 2, BAND_POINTS)
        dists = out.model.distributions(out.values, grid)
        band = pd.DataFrame(
            {
                "theta_deg": np.degrees(grid),
                "mean": [d.mean for d in dists],
                "sd": [d.sd for d in dists],
            }
        )
    return binned_figure(out.binned, band, label="inverted pairs: ξ0 mean ± 1 SD across runs")
