"""Sideways tipping: the 3D contact model against eq. (5.1).

``python -m sedtrack.reporting.contact3d [ROOT]``.

Writes ``reports/contact3d.md``, its plots and a CSV of the curves under
``reports/contact3d/`` (``make contact3d``).  At figure 15's conditions (§5) it compares
the axisymmetric average of eq. (5.1) with the three-dimensional one
(``sedtrack.model.contact3d.ensemble3d``) on:

* the paper's ring in the plane of motion (the check: it must be eq. (5.1));
* the paper's ring at uniformly random orientations (the surface taken literally);
* random surfaces of the same mean spacing ΦL (hard-core bumps, 8π/(√3 ΦL²) of them)
  and at other spacings (coverage) and lognormal height spreads;
* each random surface *projected* as the paper does (bumps within a band about the
  plane of motion moved onto it, the band chosen for one bump per ΦL), so the pair
  stays in its plane: the difference from the same surface in 3D is what sideways
  geometry and tipping do, the difference from eq. (5.1) what random spacing does.

Every number in the report comes from this run; the machine and the wall times are
stated.  Do not edit the outputs by hand.
"""

from __future__ import annotations

import math
import os
import platform
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sedtrack.files import io  # noqa: E402
from sedtrack.model.contact import ContactParams  # noqa: E402
from sedtrack.model.contact3d import (  # noqa: E402
    PairParams,
    axisymmetric_samples,
    count_for_spacing,
    ensemble3d,
    ring,
)
from sedtrack.model.contact3d.ensemble import random_starts  # noqa: E402
from sedtrack.model.contact3d.geometry import frame, line_of_centres, rotation_matrix  # noqa: E402
from sedtrack.model.contact3d.topography import HARD_CORE, random_surface  # noqa: E402
from sedtrack.model.encounter.ensemble import average_separation, theta0_nodes  # noqa: E402

D = math.radians
#: Figure 15's parameters (§5).
FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25)
THETA_DEG = np.arange(2.0, 90.1, 2.0)
#: Angles of the table: the experiments' 22°, 48°, 86° (figure 15 caption) and 90°.
REPORT_DEG = (22.0, 48.0, 86.0, 90.0)
#: 3D ensembles: θ0 nodes × samples per node; surface realisations per configuration
#: (sized for ~8 CPU minutes; the ± of every 3D number in the report is its sampling error).
N_THETA0, N_SAMPLES, N_SURFACES = 32, 16, 16
#: Axisymmetric reference (the plane's fast path) and the in-plane check.
N_PLANE, N_CHECK = 64, 12
SEED = 2024


@dataclass(frozen=True)
class Config:
    """One 3D ensemble: its surface and closure."""

    name: str
    closure: str = "paper"
    kind: str = "random"  # random | projected | ring
    spacing_deg: float = 29.0
    sigma: float = 0.0  # s.d. of ln ξL

    def surfaces(self) -> list:
        if self.kind == "ring":
            return [ring(FIG15["xi_L"], FIG15["phi_L"], FIG15["xi_S"])]
        return [
            random_surface(
                D(self.spacing_deg), FIG15["xi_L"], FIG15["xi_S"], self.sigma, seed=SEED + k
            )
            for k in range(N_SURFACES)
        ]


CONFIGS = (
    Config("ring, random orientation", kind="ring"),
    Config("random, ΦL = 29°"),
    Config("random, ΦL = 29°, projected", kind="projected"),
    Config("random, ΦL = 20°", spacing_deg=20.0),
    Config("random, ΦL = 40°", spacing_deg=40.0),
    Config("random, ΦL = 29°, σ = 0.25", sigma=0.25),
    Config("random, ΦL = 29°, σ = 0.5", sigma=0.5),
    Config("random, ΦL = 29°", closure="consistent"),
    Config("random, ΦL = 29°, projected", closure="consistent", kind="projected"),
)


def band_half_width(spacing: float) -> float:
    """Half-width (rad) of the band about the plane of motion holding one bump per
    spacing on the projected circle: N sin w = 2π/ΦL with N = 8π/(√3 ΦL²)."""
    return math.asin(min(1.0, 2.0 * math.pi / (count_for_spacing(spacing) * spacing)))


def projected_surfaces(
    surfaces: list, quats: np.ndarray, psi0: np.ndarray, spacing: float
) -> list[list]:
    """Per θ0 node and sample: surface k mod K projected onto the body circle that the
    start puts in the plane of motion."""
    nodes = theta0_nodes(N_THETA0)
    out = []
    for i, t0 in enumerate(nodes):
        row = []
        for k in range(N_SAMPLES):
            ep = frame(line_of_centres(float(t0), float(psi0[i, k])))[5]
            normal = rotation_matrix(quats[i, k]).T @ ep
            row.append(surfaces[k % len(surfaces)].projected(normal, band_half_width(spacing)))
        out.append(row)
    return out


def run_config(cfg: Config, theta: np.ndarray, executor) -> tuple:
    pair = PairParams(
        gamma=FIG15["gamma"], lam=FIG15["lam"], mu_f=FIG15["mu_f"], closure=cfg.closure
    )
    surfaces = cfg.surfaces()
    quats, psi0 = random_starts(N_THETA0, N_SAMPLES, SEED)
    if cfg.kind == "projected":
        surfaces = projected_surfaces(surfaces, quats, psi0, D(cfg.spacing_deg))
    start = time.perf_counter()
    ens = ensemble3d(
        pair, surfaces, theta, n_theta0=N_THETA0, n_samples=N_SAMPLES, executor=executor, seed=SEED
    )
    return ens, time.perf_counter() - start


def _at(theta_deg: float) -> int:
    return int(np.flatnonzero(np.isclose(THETA_DEG, theta_deg))[0])


def _point_mass(ens, i: int) -> float:
    return ens.distribution(i)[2]


def study(root: Path) -> str:
    theta = np.radians(THETA_DEG)
    out = root / "contact3d"
    curves: list[pd.DataFrame] = []
    t_start = time.perf_counter()
    workers = min(2, os.cpu_count() or 1)
    plane = {}
    for closure in ("paper", "consistent"):
        params = ContactParams(**FIG15, closure=closure)
        plane[closure] = average_separation(params, theta, N_PLANE, N_PLANE, method="fast")
        curves.append(
            pd.DataFrame(
                {
                    "config": f"eq. (5.1), axisymmetric ({closure})",
                    "theta_deg": THETA_DEG,
                    "mean_xi": plane[closure].mean,
                    "se_xi": 0.0,
                }
            )
        )
    with ProcessPoolExecutor(max_workers=workers) as pool:
        # the check: the ring in the plane at the plane's β0 nodes is eq. (5.1)
        params = ContactParams(**FIG15, closure="paper")
        check_plane = average_separation(
            params, theta, N_CHECK, N_CHECK, rtol=1e-5, atol=1e-8, executor=pool
        )
        q = axisymmetric_samples(theta0_nodes(N_CHECK), params.phi_L, N_CHECK)
        check = ensemble3d(
            PairParams.from_axisymmetric(params),
            ring(params.xi_L, params.phi_L, params.xi_S),
            theta,
            n_theta0=N_CHECK,
            n_samples=N_CHECK,
            orientations=q,
            azimuths=np.zeros((N_CHECK, N_CHECK)),
            executor=pool,
        )
        check_diff = float(np.nanmax(np.abs(check.mean - check_plane.mean)))
        results = {}
        for cfg in CONFIGS:
            ens, seconds = run_config(cfg, theta, pool)
            results[cfg] = (ens, seconds)
            print(f"{cfg.name} ({cfg.closure}): {seconds:.0f} s", file=sys.stderr)
            curves.append(
                pd.DataFrame(
                    {
                        "config": f"{cfg.name} ({cfg.closure})",
                        "theta_deg": THETA_DEG,
                        "mean_xi": ens.mean,
                        "se_xi": ens.standard_error(),
                    }
                )
            )
    total = time.perf_counter() - t_start
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime  # the pool's workers
    table = pd.concat(curves, ignore_index=True)
    io.write_csv(out / "averages.csv", table)
    _plots(out, plane, results)
    return _text(plane, results, check_diff, total, workers, cpu)


def _plots(out: Path, plane: dict, results: dict) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, closure in zip(axes, ("paper", "consistent"), strict=True):
        ax.plot(THETA_DEG, plane[closure].mean, "k-", lw=1.6, label="eq. (5.1), axisymmetric")
        for cfg, (ens, _) in results.items():
            if cfg.closure != closure:
                continue
            ax.plot(
                THETA_DEG, ens.mean, "--" if cfg.kind == "projected" else "-", lw=1, label=cfg.name
            )
        ax.axhline(FIG15["xi_L"], color="grey", lw=0.5)
        ax.axhline(FIG15["xi_S"], color="grey", lw=0.5)
        ax.axvline(22.0, color="grey", lw=0.5, ls=":")
        ax.set_xlabel("θ (deg)")
        ax.set_title(f"closure {closure}", fontsize=9)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("⟨ξ⟩")
    fig.tight_layout()
    _save(fig, out / "averages.png")

    i = _at(22.0)
    fig, ax = plt.subplots(figsize=(6, 4))
    bins = np.linspace(FIG15["xi_S"], FIG15["xi_L"] * 1.6, 40)
    x, w, p_s = plane["paper"].distribution(i)
    ax.hist(
        x, bins=bins, weights=w, histtype="step", color="k", label=f"eq. (5.1) (P(ξS) = {p_s:.2f})"
    )
    for cfg, (ens, _) in results.items():
        if cfg.closure == "paper" and cfg.name in (
            "random, ΦL = 29°",
            "random, ΦL = 29°, projected",
        ):
            x, w, p_s = ens.distribution(i)
            ax.hist(
                x, bins=bins, weights=w, histtype="step", label=f"{cfg.name} (P(ξS) = {p_s:.2f})"
            )
    ax.set_xlabel("ξ at θ = 22° (off the small bumps)")
    ax.set_ylabel("probability")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, out / "distribution_22deg.png")

    fig, ax = plt.subplots(figsize=(6, 4))
    for cfg, (ens, _) in results.items():
        if cfg.closure == "paper" and cfg.kind != "projected":
            ax.plot(THETA_DEG, [_drift(ens, i) for i in range(THETA_DEG.size)], label=cfg.name)
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("⟨|ψ − ψ0|⟩ (deg): azimuth drift of the line of centres")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, out / "azimuth_drift.png")


def _save(fig, path: Path) -> None:
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def _drift(ens, i: int) -> float:
    """⟨|ψ − ψ0|⟩ (deg) at θ index i, with the (5.1) weights (NaN before any θ0)."""
    w = ens.plane.weights()[:, i]
    use = w > 0
    if not np.any(use):
        return math.nan
    d = np.degrees(np.abs(ens.azimuth[use, :, i]))
    return float(np.sum(np.mean(d, axis=1) * w[use]) / w[use].sum())


def _text(
    plane: dict, results: dict, check_diff: float, total: float, workers: int, cpu: float
) -> str:
    idx = [_at(t) for t in REPORT_DEG]
    head = " | ".join(f"⟨ξ({t:g}°)⟩" for t in REPORT_DEG)
    lines = [
        "# Sideways tipping: the contact model in three dimensions against eq. (5.1)",
        "",
        f"Generated by `python -m sedtrack.reporting.contact3d` (`make contact3d`) on "
        f"{platform.machine()}, {os.cpu_count()} cores shared, {workers} workers, Python "
        f"{platform.python_version()}, in {total / 60:.1f} min ({cpu / 60:.1f} CPU min in the "
        "workers).  Do not edit.  The model "
        "is docs/contact3d.md; the curves are in `reports/contact3d/averages.csv`.",
        "",
        "## Conditions",
        "",
        f"Figure 15 (§5): ξL = {FIG15['xi_L']}, ξS = {FIG15['xi_S']}, ΦL = 29°, γ = "
        f"{FIG15['gamma']}, λ = {FIG15['lam']}, μf = {FIG15['mu_f']}.  Eq. (5.1) with the "
        f"plane's fast path on {N_PLANE} × {N_PLANE} (θ0, β0) nodes.  Each 3D ensemble: "
        f"{N_THETA0} θ0 nodes (midpoints in sin²θ0, as eq. (5.1)) × {N_SAMPLES} encounters, "
        f"sphere 1's orientation uniform on SO(3), the offset azimuth uniform, "
        f"{N_SURFACES} surface realisations; random surfaces are hard-core bumps "
        f"(N = 8π/(√3 ΦL²) of them, none closer than {HARD_CORE} ΦL), heights ξL or "
        "lognormal about it (σ = s.d. of ln ξL, truncated above ξS).  *Projected*: the "
        "same surfaces and starts with the bumps inside a band about the plane of motion "
        "moved onto it and the others dropped (the band holds one bump per ΦL), the "
        'paper\'s "projected onto the equator" (§5): the pair then stays in its plane.  '
        f"Solver tolerances rtol 1e-5, atol 1e-8 (the plane's FAST; "
        "reports/accuracy/contact3d.md).  ± is the standard error of the mean.",
        "",
        f"**Check.**  The paper's ring held in the plane of motion at the plane's β0 "
        f"nodes ({N_CHECK} × {N_CHECK}) reproduces eq. (5.1) to max |Δ⟨ξ⟩| = "
        f"{check_diff:.1e} over θ (the reading of ξ(θ) between output points; the "
        "encounters agree to 1e-7, tests/contact3d/test_reduction.py).",
        "",
        "## ⟨ξ⟩ against θ",
        "",
        f"| surface | closure | {head} | P(ξ = ξS) at 22° | starts on a large bump | "
        "large-bump contacts ended sideways | ⟨\\|ψ − ψ0\\|⟩ at 22°, 90° | wall (s) |",
        "|---|---|" + "---|" * (len(REPORT_DEG) + 5),
    ]
    for closure in ("paper", "consistent"):
        m = plane[closure].mean
        cells = " | ".join(f"{m[i]:.5f}" for i in idx)
        lines.append(
            f"| eq. (5.1), axisymmetric | {closure} | {cells} | "
            f"{_point_mass(plane[closure], idx[0]):.2f} | — | — | 0°, 0° | — |"
        )
    for cfg, (ens, seconds) in results.items():
        m, se = ens.mean, ens.standard_error()
        cells = " | ".join(f"{m[i]:.5f} ± {se[i]:.5f}" for i in idx)
        s = ens.samples
        starts = float(np.mean(~s.start_stage.isin(["CS", "NC"])))
        made = int(s.bump_contacts.sum())
        side = float(s.sideways_exits.sum() / made) if made else math.nan
        lines.append(
            f"| {cfg.name} | {cfg.closure} | {cells} | "
            f"{_point_mass(ens, idx[0]):.2f} | {starts:.2f} | {side:.2f} | "
            f"{_drift(ens, idx[0]):.1f}°, {_drift(ens, idx[-1]):.1f}° | "
            f"{seconds:.0f} |"
        )
    lines += [
        "",
        "![⟨ξ⟩ against θ](contact3d/averages.png)",
        "",
        "![ξ at 22°](contact3d/distribution_22deg.png)",
        "",
        "![azimuth drift](contact3d/azimuth_drift.png)",
        "",
    ]
    lines += _conclusion(plane, results)
    return "\n".join(lines) + "\n"


def _percent(part: float, whole: float) -> str:
    return f"{100 * part / whole:+.0f}%" if whole > 0 else "n/a"


def _conclusion(plane: dict, results: dict) -> list[str]:
    i = _at(22.0)
    xs = FIG15["xi_S"]
    out = ["## What it says about the small-θ discrepancy", ""]
    for closure in ("paper", "consistent"):
        base = float(plane[closure].mean[i])
        full = next(
            e
            for c, (e, _) in results.items()
            if c.closure == closure and c.name == "random, ΦL = 29°"
        )
        proj = next(
            e for c, (e, _) in results.items() if c.closure == closure and c.kind == "projected"
        )
        f3, p3 = float(full.mean[i]), float(proj.mean[i])
        se3, sep = float(full.standard_error()[i]), float(proj.standard_error()[i])
        tip = f3 - p3
        out.append(
            f"- **{closure}**: eq. (5.1) gives ⟨ξ(22°)⟩ = {base:.5f}, {base - xs:.5f} above "
            f"ξS.  The random surface of the same spacing gives {f3:.5f} ± {se3:.5f} in "
            f"3D and {p3:.5f} ± {sep:.5f} projected into the plane.  Sideways geometry "
            f"and tipping (3D − projected): {tip:+.5f} ± {math.hypot(se3, sep):.5f} "
            f"({_percent(tip, p3 - xs)} of the projected excess over ξS); random "
            f"instead of periodic spacing (projected − eq. 5.1): {p3 - base:+.5f}; all "
            f"together {f3 - base:+.5f} ({_percent(f3 - base, base - xs)} of the "
            "axisymmetric excess over ξS)."
        )
    out += ["", _uniformity(results), ""]
    out += [
        "The paper reports the measured mean at θ ≈ 22° below the model's (§5, 29 runs) "
        "but its figure 15 is not in the extracted text, so the size of that gap is not "
        "known here; the rows above give the size and sign of what three-dimensional "
        "contact changes, for the paper's surface statistics and for other coverages "
        "and height spreads, against which the measured gap can be set.  Each 3D "
        "number carries its ± (sampling of orientations and surfaces); differences "
        "smaller than about twice it are not resolved by this run.",
    ]
    return out


def _uniformity(results: dict) -> str:
    """Is the 3D reduction a small-θ effect?  The 3D excess over ξS as a fraction of the
    projected one at 22° and at 90° per closure, with standard errors propagated from
    both means (independent to first order)."""
    xs = FIG15["xi_S"]
    parts, same = [], []
    for closure in ("paper", "consistent"):
        full, proj = (
            next(
                e
                for c, (e, _) in results.items()
                if c.closure == closure
                and c.spacing_deg == 29.0
                and c.sigma == 0.0
                and c.kind == kind
            )
            for kind in ("random", "projected")
        )
        ratios = []
        for i in (_at(22.0), _at(90.0)):
            a, b = full.mean[i] - xs, proj.mean[i] - xs
            sa, sb = full.standard_error()[i], proj.standard_error()[i]
            r = a / b
            ratios.append((r, abs(r) * math.hypot(sa / a, sb / b)))
        (r22, s22), (r90, s90) = ratios
        same.append(abs(r22 - r90) <= 2.0 * math.hypot(s22, s90))
        parts.append(f"{closure} {r22:.2f} ± {s22:.2f} at 22°, {r90:.2f} ± {s90:.2f} at 90°")
    text = (
        "**Small θ only?**  The excess over ξS in 3D as a fraction of the projected one "
        "(random surface, ΦL = 29°): " + "; ".join(parts) + ".  "
    )
    if all(same):
        return text + (
            "The fractions at 22° and 90° agree within twice their standard error for "
            "both closures: sideways geometry and tipping lower ⟨ξ⟩ by about the same "
            "proportion at every θ, not at small θ alone.  With the roughness fitted where "
            "the model matches (larger θ), they would be absorbed into a larger ξL rather "
            "than explain a discrepancy confined to small θ."
        )
    return text + (
        "For at least one closure the fractions at 22° and 90° differ by more than twice "
        "their standard error: the reduction depends on θ."
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m sedtrack.reporting.contact3d [ROOT] [--quick]``: ``--quick`` runs 8 × 4
    ensembles (a smoke test of the pipeline; its numbers are not the report's)."""
    global N_THETA0, N_SAMPLES, N_SURFACES, N_PLANE, N_CHECK
    argv = sys.argv[1:] if argv is None else argv
    if "--quick" in argv:
        argv = [a for a in argv if a != "--quick"]
        N_THETA0, N_SAMPLES, N_SURFACES, N_PLANE, N_CHECK = 8, 4, 2, 8, 4
    root = Path(argv[0] if argv else "reports")
    io.write_text(root / "contact3d.md", study(root))
    print(root / "contact3d.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
