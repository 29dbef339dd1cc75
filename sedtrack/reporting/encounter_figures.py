"""Figures 13 and 15 of the paper from the model (``python -m sedtrack.reporting.encounter_figures
reports``): relative trajectories of whole encounters, and ensemble-averaged separations.

Figure 13: the heavy sphere's centre relative to the light one, Δẑ against Δx̂ (both over
(a1+a2)/2), for the fitted offsets Δŷ0 = 0.26, 0.28, 0.48 at the parameters of figure 15
and β0 = −6° (the value fitted for figure 14).  Figure 15: ⟨ξ(θ)⟩ over β0 for
θ0 = 5…70° (solid), and the overall average of eq. (5.1) for ξS = 0.0057 and 0.0034
(dashed), closure "paper".  Each figure is written as CSV and PNG to ``reports/paper/``.
"""

from __future__ import annotations

import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sedtrack.files import io  # noqa: E402
from sedtrack.files.units import to_degrees  # noqa: E402
from sedtrack.model.contact import ContactParams  # noqa: E402
from sedtrack.model.encounter import encounter  # noqa: E402
from sedtrack.model.encounter.ensemble import FAST, sample_separations  # noqa: E402

FIG15 = dict(
    xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
)
FIG13_OFFSETS = (0.26, 0.28, 0.48)
FIG13_BETA0_DEG = -6.0
FIG15_THETA0_DEG = (5, 10, 20, 30, 40, 50, 60, 70)
FIG15_XI_S = (0.0057, 0.0034)
#: Quadrature nodes of the figure-15 curves (the convergence study is in
#: reports/accuracy/ensembles.md).
N_BETA0, N_THETA0 = 32, 32


def _save(fig, path: str | Path) -> None:
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def plot_averages(table: pd.DataFrame, path: str | Path) -> None:
    """⟨ξ⟩ against θ, one line per (sweep value, θ0 set) of a ``sedtrack ensemble`` table."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for (name, value, t0), grp in table.groupby(
        ["sweep", "value", "theta0_deg"], dropna=False, sort=False
    ):
        label = "all θ0" if t0 == "all" else f"θ0 = {float(t0):.3g}°"
        if name:
            label += f", {name} = {value:g}"
        ax.plot(grp.theta_deg, grp.mean_xi, "--" if t0 == "all" else "-", label=label)
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("⟨ξ⟩")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)


def figure13(out: Path) -> pd.DataFrame:
    """Relative trajectories for the three offsets of figure 13."""
    params = ContactParams(**FIG15)
    frames = []
    for off in FIG13_OFFSETS:
        enc = encounter(params, off, math.radians(FIG13_BETA0_DEG), start=12.0)
        frames.append(enc.path.assign(offset=off))
    table = pd.concat(frames, ignore_index=True)
    fig, ax = plt.subplots(figsize=(4, 6))
    for off, grp in table.groupby("offset"):
        ax.plot(grp.dx, grp.dz, label=f"Δŷ0 = {off:g}")
    ax.add_patch(plt.Circle((0, 0), 2.0, fill=False, ls=":"))
    ax.set_aspect("equal")
    ax.set_xlim(-0.5, 3.0)
    ax.set_ylim(-6, 6)
    ax.set_xlabel("Δx̂")
    ax.set_ylabel("Δẑ")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, out / "fig13_model.png")
    io.write_csv(
        out / "fig13_model.csv",
        to_degrees(table[["offset", "T", "dx", "dz", "xi", "theta", "stage"]]),
    )
    return table


def figure15(out: Path, executor=None) -> pd.DataFrame:
    """⟨ξ(θ)⟩ for fixed θ0 over β0, and the overall averages of eq. (5.1)."""
    theta = np.radians(np.arange(1.0, 90.5, 1.0))
    rows = []
    params = ContactParams(**FIG15)
    fixed = sample_separations(
        params,
        theta,
        n_beta0=N_BETA0,
        executor=executor,
        theta0=np.radians(FIG15_THETA0_DEG),
        **FAST,
    )
    for i, t0 in enumerate(FIG15_THETA0_DEG):
        rows.append(
            pd.DataFrame(
                {
                    "curve": f"theta0={t0}",
                    "theta_deg": np.degrees(theta),
                    "mean_xi": fixed.mean_fixed(i),
                }
            )
        )
    for xi_s in FIG15_XI_S:
        ens = sample_separations(
            params.with_(xi_S=xi_s), theta, N_THETA0, N_BETA0, executor=executor, **FAST
        )
        rows.append(
            pd.DataFrame(
                {
                    "curve": f"average xi_S={xi_s}",
                    "theta_deg": np.degrees(theta),
                    "mean_xi": ens.mean,
                }
            )
        )
    table = pd.concat(rows, ignore_index=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, grp in table.groupby("curve", sort=False):
        ax.plot(
            grp.theta_deg,
            grp.mean_xi,
            "--" if name.startswith("average") else "-",
            lw=1,
            label=name,
        )
    ax.axhline(FIG15["xi_L"], color="grey", lw=0.5)
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("⟨ξ⟩")
    ax.set_xlim(0, 90)
    ax.legend(fontsize=6)
    fig.tight_layout()
    _save(fig, out / "fig15_model.png")
    io.write_csv(out / "fig15_model.csv", table)
    return table


def main(argv: list[str] | None = None) -> int:
    """Write figures 13 and 15 under ``<root>/paper/``."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "reports") / "paper"
    figure13(out)
    with ProcessPoolExecutor() as ex:
        figure15(out, ex)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
