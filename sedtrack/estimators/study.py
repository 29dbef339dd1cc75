"""The bias and cost study of the estimators → ``reports/accuracy/estimators.md``.

Run ``python -m sedtrack.estimators.study [REPORTS]`` (default ``reports``); it writes
``REPORTS/accuracy/estimators.md``, which ``make accuracy`` assembles into the
accuracy-versus-time study.

Sections: the method bias of (3.1) and (3.2) from exact crossing times (no sampling, no
noise) against δ0/a, ξ0, ξ1, ξ2; Monte Carlo over frame rate, tracking noise and t0 error
for every estimator at the paper's values; and the cost of each estimator as a ratio to
(3.1) on the same track, measured in the same run.
"""

from __future__ import annotations

import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

from sedtrack.estimators import falls, fits, tracks
from sedtrack.estimators.formulas import bias_31, bias_32, lubrication_bias
from sedtrack.files import io

# The paper's experiment (§3): a = 0.318 cm, ρ1 = 2.154, ρ2 = 1.134, ρ = 1.112 g/cm³,
# ν = 363 cm²/s (22 °C); the side camera at 29.97 frames/s and, as an assumption, 20 px/mm.
RADIUS_M = 3.18e-3
_RHO, _RHO1, _RHO2 = 1112.0, 2154.0, 1134.0
U0_M_S = 2 * (_RHO1 - _RHO) * 9.80665 * RADIUS_M**2 / (9 * 363e-4 * _RHO)
GAMMA = (_RHO2 - _RHO) / (_RHO1 - _RHO)
FPS = 29.97
PX_M = 1.0 / 20e3


def _plane_track(eps, law, fps, noise_m, rng, fall_radii=2.6):
    rate = U0_M_S / RADIUS_M
    duration = float(law.elapsed(eps, eps + fall_radii)) / rate
    fall = falls.SyntheticFall(eps, rate, 10.0, fps, duration, pre=2.0)
    t = fall.times()
    z = -RADIUS_M * (fall.positions(law, t) - eps)
    return t, z + rng.normal(0.0, noise_m, t.shape)


def _pair_track(xi0, law, fps, noise, rng, xi_end=0.6):
    rate = falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M)
    duration = float(law.elapsed(xi0, xi_end)) / rate
    fall = falls.SyntheticFall(xi0, rate, 5.0, fps, duration, pre=2.0)
    t = fall.times()
    return t, fall.positions(law, t) + rng.normal(0.0, noise, t.shape)


def _table(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def _pct(x: float) -> str:
    return f"{100 * x:+.2f} %"


def method_bias_section() -> str:
    brenner, lub = falls.plane_brenner(), falls.plane_lubrication()
    rows = []
    for eps in (1e-4, 3e-4, 1e-3, 3.1e-3, 1e-2, 3e-2, 1e-1):
        rows.append(
            [
                f"{eps:g}",
                _pct(lubrication_bias(eps)),
                _pct(bias_31(eps, lub)),
                _pct(bias_31(eps, brenner)),
            ]
        )
    t31 = _table(
        [
            "δ0/a",
            "on lubrication falls (closed form)",
            "same, tabulated law",
            "on Brenner (1961) exact falls",
        ],
        rows,
    )
    exact = falls.pair_exact(1.0, GAMMA)
    rows = []
    for xi0 in (0.0034, 0.0057, 0.01, 0.036):
        row = [f"{xi0:g}"]
        for xi1, xi2 in ((0.05, 0.10), (0.02, 0.05), (0.1, 0.2)):
            row.append(_pct(bias_32(xi0, exact, xi1, xi2)) if xi0 < xi1 else "—")
        rows.append(row)
    t32 = _table(["ξ0", "ξ1, ξ2 = 0.05, 0.10 (paper)", "0.02, 0.05", "0.10, 0.20"], rows)
    return (
        "### Method bias (exact crossing times: no sampling, no noise)\n\n"
        "Eq. (3.1), relative error of δ0.  Against the lubrication law it is the "
        "leading-order error of the derivation (−0.33 % at 1e-3 and −2.6 % at 1e-2; the "
        "issue's \"−3.3 % at 1e-3\" is a slip of a decade); against Brenner's exact "
        "mobility, which resists more than δ/(a+δ) near contact, (3.1) reads high.\n\n"
        f"{t31}\n\n"
        "Eq. (3.2), relative error of ξ0 on exact equal-sphere falls (λ = 1, "
        f"γ = {GAMMA:.4f}, exact L = x11a − x12a): the law ln ξ ∝ t it assumes fails "
        "already at ξ = 0.05 (L/(L1ξ) = 0.79), so it reads high by tens of per cent; "
        "lower levels help, at the price of resolving smaller gaps.\n\n"
        f"{t32}\n"
    )


def _summary(errors: list[float]) -> str:
    e = np.asarray(errors)
    refused = int(np.isnan(e).sum())
    text = f"{_pct(np.nanmean(e))} ± {100 * np.nanstd(e):.2f}" if refused < e.size else "—"
    return text + (f" ({refused} refused)" if refused else "")


def _try(truth: float, estimator, *args, **kwargs) -> float:
    """Relative error of ``estimator(*args, **kwargs)``, NaN when it refuses the track."""
    try:
        return estimator(*args, **kwargs).value / truth - 1.0
    except ValueError:
        return math.nan


def _plane_row(eps, fps, noise_px, t0_frames, reps, seed) -> list[str]:
    """Errors of (3.1) and both whole-track fits on ``reps`` sampled Brenner falls."""
    brenner, lub = falls.plane_brenner(), falls.plane_lubrication()
    rng = np.random.default_rng(seed)
    frame = 1.0 / fps
    errs: dict[str, list[float]] = {"paper": [], "lub": [], "exact": []}
    for _ in range(reps):
        t, z = _plane_track(eps, brenner, fps, noise_px * PX_M, rng)
        t0 = 10.0 + rng.uniform(-t0_frames, t0_frames) * frame
        errs["paper"].append(_try(eps, tracks.roughness_from_track, t, z, RADIUS_M, t0, frame))
        errs["lub"].append(_try(eps, fits.fit_plane_fall, t, z, RADIUS_M, t0, 0.0, lub))
        errs["exact"].append(_try(eps, fits.fit_plane_fall, t, z, RADIUS_M, t0, 0.0, brenner))
    return [_summary(v) for v in errs.values()]


def _pair_row(xi0, noise_px, t0_frames, reps, seed) -> list[str]:
    """Errors of (3.2) and both whole-track fits on ``reps`` sampled exact λ = 1 falls."""
    exact, lead = falls.pair_exact(1.0, GAMMA), falls.pair_leading_order()
    rng = np.random.default_rng(seed)
    frame = 1.0 / FPS
    noise = noise_px * PX_M / RADIUS_M  # ξ = gap/a for equal spheres
    errs: dict[str, list[float]] = {"paper": [], "lead": [], "exact": []}
    for _ in range(reps):
        t, x = _pair_track(xi0, exact, FPS, noise, rng)
        t0 = 5.0 + rng.uniform(-t0_frames, t0_frames) * frame
        errs["paper"].append(_try(xi0, tracks.separation_from_track, t, x, t0, frame))
        errs["lead"].append(_try(xi0, fits.fit_pair_fall, t, x, t0, 0.0, lead, xi_max=0.10))
        errs["exact"].append(_try(xi0, fits.fit_pair_fall, t, x, t0, 0.0, exact))
    return [_summary(v) for v in errs.values()]


def monte_carlo_section(reps: int) -> str:
    rows = []
    for k, eps_m in enumerate((10e-6, 95e-6)):
        for j, (fps, noise_px, t0_frames) in enumerate(
            (
                (FPS, 0.05, 1.0),
                (FPS, 0.5, 1.0),
                (15.0, 0.05, 1.0),
                (60.0, 0.05, 1.0),
                (FPS, 0.05, 5.0),
            )
        ):
            rows.append(
                [f"{eps_m * 1e6:g} µm", f"{fps:g}", f"{noise_px:g}", f"±{t0_frames:g}"]
                + _plane_row(eps_m / RADIUS_M, fps, noise_px, t0_frames, reps, seed=100 * k + j)
            )
    plane = _table(
        [
            "δ0 (a = 3.18 mm)",
            "frames/s",
            "noise (px)",
            "t0 error (frames)",
            "(3.1)",
            "whole-track, lubrication law",
            "whole-track, Brenner exact",
        ],
        rows,
    )
    rows = []
    for k, xi0 in enumerate((0.0034, 0.036)):
        for j, (noise_px, t0_frames) in enumerate(((0.05, 1.0), (0.5, 1.0), (0.05, 5.0))):
            rows.append(
                [f"{xi0:g}", f"{noise_px:g}", f"±{t0_frames:g}"]
                + _pair_row(xi0, noise_px, t0_frames, reps, seed=1000 + 100 * k + j)
            )
    pair = _table(
        [
            "ξ0",
            "noise (px)",
            "t0 error (frames)",
            "(3.2) ξ1, ξ2 = 0.05, 0.10",
            "whole-track, ln ξ ∝ t to ξ = 0.10",
            "whole-track, exact L(ξ)",
        ],
        rows,
    )
    return (
        f"### Monte Carlo on sampled exact falls ({reps} tracks per row)\n\n"
        "Mean relative error ± its standard deviation.  Falls made with the exact laws "
        "(Brenner 1961; equal-sphere L(ξ)), sampled at the frame rate, with Gaussian "
        "tracking noise in pixels at 20 px/mm, and the t0 handed to the estimator off by "
        "a uniform error of up to the stated number of frames.  Plane: U0 = "
        f"{U0_M_S * 1e3:.3f} mm/s from the paper's fluid.\n\n{plane}\n\n{pair}\n"
    )


def cost_section(repeats: int) -> str:
    brenner, lub = falls.plane_brenner(), falls.plane_lubrication()
    rng = np.random.default_rng(5)
    t, z = _plane_track(10e-6 / RADIUS_M, brenner, FPS, 0.05 * PX_M, rng)

    def timed(fn):
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - start)
        return best

    base = timed(lambda: tracks.roughness_from_track(t, z, RADIUS_M, 10.0, 1 / FPS))
    rows = [["(3.1) crossing times (baseline)", f"{base * 1e3:.2f} ms", "1"]]
    for name, fn in (
        (
            "whole-track fit, lubrication law",
            lambda: fits.fit_plane_fall(t, z, RADIUS_M, 10.0, 1 / FPS, lub),
        ),
        (
            "whole-track fit, Brenner exact",
            lambda: fits.fit_plane_fall(t, z, RADIUS_M, 10.0, 1 / FPS, brenner),
        ),
    ):
        s = timed(fn)
        rows.append([name, f"{s * 1e3:.1f} ms", f"{s / base:.0f}"])
    start = time.perf_counter()
    falls.build_law("Brenner, rebuilt for timing", falls._brenner_mobility, 1e-9, 20.0)
    build = time.perf_counter() - start
    rows.append(
        ["tabulating Brenner's law (once per process)", f"{build:.2f} s", f"{build / base:.0f}"]
    )
    return (
        f"### Cost (one track of {t.size} frames, best of {repeats})\n\n"
        + _table(["estimator", "time", "ratio to (3.1)"], rows)
        + "\n\nThe fits include the two refits at t0 ± σ_t0 that give the t0 part of the "
        "uncertainty.\n"
    )


def write_report(reports: Path, reps: int = 40) -> Path:
    """Run the study and write ``reports/accuracy/estimators.md``; return its path."""
    header = (
        "## Estimators: roughness (eq. 3.1) and separation (eq. 3.2)\n\n"
        f"Generated by `python -m sedtrack.estimators.study` on {platform.machine()} "
        f"with 2 cores shared, Python {sys.version.split()[0]}.  Do not edit.\n\n"
    )
    body = method_bias_section() + "\n" + monte_carlo_section(reps) + "\n" + cost_section(5)
    return io.write_text(Path(reports) / "accuracy" / "estimators.md", header + body)


if __name__ == "__main__":
    print(write_report(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
