"""Coverage of every fit's intervals at table level → reports/fitting/coverage.md.

``make coverage`` runs ``python -m tests.benchmarks.coverage_study reports``; ``--only
NAME`` reruns one study (its section file, one of reports/fitting/coverage/*.md, is
rewritten and coverage.md reassembled from all section files), ``-n N`` sets the
repeats.  Each study makes synthetic experiments whose truth is known, with the
tracker's measured error model (below, and in each section), runs the fit as
``sedtrack run`` does, and counts how often its 68.3 % and 95 % intervals hold the
truth, with the binomial standard error √(p(1 − p)/n) and the Clopper–Pearson 95 %
interval.  Target at n = 200: 61–75 % and 91–98 % (two binomial SDs about 68.3 % and
95 %).  The cases run on a process pool of two workers (the machines have two cores).
A parameter "k at a limit" had k intervals with an end set by a limit (its bound, or
where the model fails) rather than by the data: the data do not determine that end,
and such an interval holds the truth more often than its level says.

The tracker's error model, measured on rendered scenes with truth:

- ξ of an inverted pair (the six data_samples/inverted_theta* renders): SD 1.2–5.5e-4,
  lag-1 autocorrelation 0.01–0.95, means up to 4e-4; modelled as white 1.5e-4 plus an
  AR(1) 3e-4 with ρ = 0.95 (a slowly wandering bias).
- Rotation angles of a touching pair (issue 15's scene rendered, five seeds):
  :data:`ANGLE_ERRORS`, and a scale error per sphere of 1σ 5e-4
  (reports/fitting/rotation_bias.md), which fit (b) is told.
- The camera scale: 1σ 5e-4, common to a run's lengths (and to all runs of fit (c)),
  which the fits are told (experiment.toml ``scale_sigma_frac``).
- The inversion instant: uniform within ±½ frame, the estimators told its σ, frame/√12.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sedtrack.files.io import write_text
from tests.benchmarks.coverage_table import clopper_pearson

#: z of the two levels counted (68.27 % and 95 %).
Z68, Z95 = 1.0, 1.959963984540054
#: The camera scale's 1σ, and the tracked angles' (fraction), in every study.
SCALE_SIGMA = 5e-4
ANGLE_SCALE_SIGMA = 1e-3
#: Tracked angle errors of issue 15's touching pair, rendered (σ in degrees, lag-1 ρ).
ANGLE_ERRORS = {"phi1": (0.075, 0.1), "phi2": (0.13, 0.15)}
#: Tracked ξ errors (white σ, AR(1) σ and ρ).
XI_WHITE, XI_SLOW, XI_RHO = 1.5e-4, 3e-4, 0.95


def ar1(rng, n: int, sigma: float, rho: float) -> np.ndarray:
    """A stationary AR(1) series of marginal SD ``sigma``."""
    from tests.fitting.rotation_scenes import ar1_noise

    return ar1_noise(rng.normal(0.0, sigma, n), rho)


@dataclass(frozen=True)
class Row:
    """One parameter of one synthetic experiment: its truth, value, interval ends at
    68.3 % and 95 %, and whether an end is a limit (a bound, or where the model fails),
    not the data's."""

    param: str
    truth: float
    value: float
    lo68: float
    hi68: float
    lo95: float
    hi95: float
    limited: bool = False


def _symmetric(param, truth, value, sigma) -> Row:
    return Row(
        param, truth, value, value - sigma, value + sigma, value - Z95 * sigma, value + Z95 * sigma
    )


def _from_fit(param, truth, est) -> Row:
    """A FitResult estimate at 68.3 %; its 95 % interval has each side's half-width
    scaled by 1.96 (exact for covariance intervals and the systematic part, an
    approximation for a profile's)."""
    lo, hi = est.value - est.lower, est.upper - est.value
    return Row(
        param,
        truth,
        est.value,
        est.lower,
        est.upper,
        est.value - Z95 * lo,
        est.value + Z95 * hi,
        bool(est.at_limit),
    )


# ------------------------------------------------------------------------- estimators

RADIUS_M = 3.18e-3
U0_M_S = 5.69e-4  # the paper's teflon sphere in its 22 °C fluid (§3)


def estimator_32(seed: int) -> list[Row]:
    """An inverted pair (λ = 1, γ = 0.02) falling from ξ0 = 0.016 at 12 frames/s, recorded
    until ξ = 0.12 (ξ2 = 0.10 near its end), the estimators of ``sedtrack run``."""
    from sedtrack.estimators import falls, workflow

    rng = np.random.default_rng(seed)
    law, xi0, fps = falls.pair_exact(1.0, 0.02), 0.016, 12.0
    rate = falls.pair_rate(1.0, 0.02, U0_M_S, RADIUS_M)
    fall = falls.SyntheticFall(xi0, rate, 0.5, fps, float(law.elapsed(xi0, 0.12)) / rate, pre=0.5)
    t = fall.times()
    eps = rng.normal(0.0, SCALE_SIGMA)
    xi = (2 + fall.positions(law, t)) * (1 + eps) - 2
    xi += rng.normal(0.0, XI_WHITE, t.size) + ar1(rng, t.size, XI_SLOW, XI_RHO)
    t0 = 0.5 + rng.uniform(-0.5, 0.5) / fps
    out = workflow.separation(
        falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M),
        t0,
        1 / fps / math.sqrt(12),
        lam=1.0,
        gamma=0.02,
        scale_sigma=SCALE_SIGMA,
    )
    return [
        _symmetric(f"xi0 {k} ({e.role})", xi0, e.value, e.sigma) for k, e in out.estimates.items()
    ]


def estimator_31(seed: int) -> list[Row]:
    """A sphere under a plane falling from δ0/a = 3.14e-3 (10 µm) by Brenner's law at
    29.97 frames/s over 2.6 radii, z1 tracked at 20 px/mm."""
    from sedtrack.estimators import falls, workflow

    rng = np.random.default_rng(seed)
    law, eps0, fps, px = falls.plane_brenner(), 1e-5 / RADIUS_M, 29.97, 5e-5
    rate = U0_M_S / RADIUS_M
    fall = falls.SyntheticFall(eps0, rate, 2.0, fps, float(law.elapsed(eps0, eps0 + 2.6)) / rate)
    t = fall.times()
    scale = 1 + rng.normal(0.0, SCALE_SIGMA)
    z = -RADIUS_M * (fall.positions(law, t) - eps0) * scale
    z += rng.normal(0.0, 0.05 * px, t.size) + ar1(rng, t.size, 0.1 * px, XI_RHO)
    t0 = 2.0 + rng.uniform(-0.5, 0.5) / fps
    out = workflow.roughness(
        falls.plane_table(t, z), RADIUS_M, t0, 1 / fps / math.sqrt(12), scale_sigma=SCALE_SIGMA
    )
    return [
        _symmetric(f"delta0/a {k} ({e.role})", eps0, e.value, e.sigma)
        for k, e in out.estimates.items()
    ]


# ---------------------------------------------------------------------------- fit (a)


def fit_a(seed: int) -> list[Row]:
    """Figure 13's fits on the FIGURE13 encounter (tests/fitting/trajectory_scenes.py)
    with its Δx̂ noise and a camera scale off by N(0, SCALE_SIGMA), which they are told."""
    import pandas as pd

    from sedtrack.files.schema import PAIR
    from sedtrack.pipeline.steps import trajectory_fits
    from tests.fitting.trajectory_scenes import FIGURE13

    rng = np.random.default_rng(seed)
    dx, dz, xi, theta = FIGURE13.data(seed=seed)
    f = 1 + rng.normal(0.0, SCALE_SIGMA)
    s = np.hypot(dx, dz) * f
    pair = PAIR.validate(
        pd.DataFrame(
            {
                "t": np.arange(dx.size, dtype=float),
                **{c: np.zeros(dx.size) for c in ("x1", "y1", "z1", "x2", "y2", "z2")},
                "theta": np.arctan2(dx, dz),
                "gap": (s - 2) * RADIUS_M,
                "xi": s - 2,
                "phi1": np.zeros(dx.size),
                "phi2": np.zeros(dx.size),
                "quality": np.zeros(dx.size, dtype=np.int64),
            }
        )
    )
    (_, off), (_, sep) = trajectory_fits(
        pair, FIGURE13.params.lam, FIGURE13.params.gamma, SCALE_SIGMA
    )
    _, xi90 = FIGURE13.truth()
    return [
        _from_fit("offset (Δŷ0)", FIGURE13.offset, off["offset"]),
        _from_fit("ln ξ90", math.log(xi90), sep["ln_xi90"]),
    ]


# ---------------------------------------------------------------------------- fit (b)

#: Issue 15's touching pair: λ = 0.8, γ = 0.05, μf = 0.22, β0 = −24°, ξL = 0.045,
#: θ0 = 18°, closure "consistent", with ξS = 0.009 and ΦL = 30°.
PAIR_B = {"beta0": math.radians(-24.0), "mu_f": 0.22, "xi_L": 0.045}


def _pair_b_fixed():
    from sedtrack.fits.settings import FixedContact

    return FixedContact(
        xi_S=0.009, phi_L=math.radians(30.0), gamma=0.05, lam=0.8, closure="consistent"
    )


#: Frames of the rendered scene in contact (5 frames/s from θ0 to 90°).
FRAMES_B = 260


def pair_b_theta() -> np.ndarray:
    """θ at the rendered scene's frames in contact: :data:`FRAMES_B` instants evenly
    spaced in time (the model's T) from contact to θ = 90°, those above θ0."""
    from sedtrack.model.contact.simulate import simulate

    fixed = _pair_b_fixed()
    path = simulate(
        fixed.params(PAIR_B["mu_f"], PAIR_B["xi_L"]), math.radians(18.0), PAIR_B["beta0"]
    ).path.drop_duplicates("T")
    big_t = np.linspace(0.0, float(path["T"].iloc[-1]), FRAMES_B)
    theta = np.unique(np.interp(big_t, path["T"], path["theta"]))
    return theta[(theta > math.radians(18.0)) & (theta < math.pi / 2 - 1e-6)]


def fit_b(seed: int) -> list[Row]:
    """Fit (b) at table level: the model's φ1, φ2 at the scene's θ, AR(1) angle errors
    (:data:`ANGLE_ERRORS`) and a scale error per sphere (N(0, ANGLE_SCALE_SIGMA)), fitted
    as ``sedtrack run`` does (AR(1) errors, β0's profile) with θ0 known and 2 starts."""
    from sedtrack.fits.rotations import fit_rotations, model_rotations

    rng = np.random.default_rng(seed)
    fixed = _pair_b_fixed()
    theta0 = math.radians(18.0)
    theta = pair_b_theta()
    m1, m2 = model_rotations(fixed, PAIR_B["beta0"], PAIR_B["mu_f"], PAIR_B["xi_L"], theta0, theta)
    phis = []
    for m, (sd, rho) in zip((m1, m2), ANGLE_ERRORS.values(), strict=True):
        scale = 1 + rng.normal(0.0, ANGLE_SCALE_SIGMA)
        phis.append(m * scale + ar1(rng, theta.size, math.radians(sd), rho) + rng.normal(0, 0.1))
    res = fit_rotations(
        theta,
        *phis,
        math.radians(0.1),
        fixed,
        theta0=theta0,
        beta0_starts=2,
        angle_scale_sigma=ANGLE_SCALE_SIGMA,
    )
    rows = []
    for name, truth in PAIR_B.items():
        e = res[name]
        if name == "beta0":  # on the circle: the truth in the value's own period
            truth = e.value + (truth - e.value + fixed.phi_L / 2) % fixed.phi_L - fixed.phi_L / 2
        rows.append(_from_fit(name, truth, e))
    return rows


# ---------------------------------------------------------------------------- fit (c)

#: Six inverted pairs at θ = 42°…88° (two per 10° bin), truth ξL = 0.040, μf = 0.30
#: (issue 15), ξS = 0.008, ΦL = 30°, λ = 0.8, γ = 0.05, closure "consistent".
RUNS_C = (42.0, 48.0, 62.0, 68.0, 82.0, 88.0)
TRUTH_C = {"xi_L": 0.040, "xi_S": 0.008, "mu_f": 0.30, "phi_L": math.radians(30.0)}
#: The 1σ of each run's ξ0 from the exact estimator on a record like estimator_32's.
SIGMA_RUN_C = 3e-4
#: Grid of the (5.1) emulator of fit (c)'s study (ξL, μf), on which every fit runs.  The
#: model's fast path fails at larger μf (the line of centres stops turning in a slipping
#: stage: "θ does not increase"), so the real fit meets a penalty there; the grid ends
#: beyond it, and the emulator fails in every cell with a failed corner, as the real
#: fit's residual does.
EMULATOR_XI_L = np.linspace(0.012, 0.08, 13)
EMULATOR_MU_F = np.linspace(0.0, 1.2, 13)


def _model_c():
    from sedtrack.fits.separations import SeparationModel

    return SeparationModel(gamma=0.05, lam=0.8, closure="consistent", n_theta0=8, n_beta0=8)


def _emulator_point(args):
    xi_L, mu_f, theta = args
    model = _model_c()
    try:
        d = model.distributions({**TRUTH_C, "xi_L": xi_L, "mu_f": mu_f}, theta)
    except (ValueError, ArithmeticError, RuntimeError):  # the model fails here
        return [np.nan] * len(theta), [np.nan] * len(theta)
    return [x.mean for x in d], [x.sd for x in d]


def _fill(grid: np.ndarray) -> np.ndarray:
    """A grid (ξL, μf) with the points where the model failed filled along μf from
    their neighbours (linear), for the splines only: :class:`Emulator` is NaN in the
    cells they touch."""
    out = grid.copy()
    for i in range(out.shape[0]):
        bad = ~np.isfinite(out[i])
        if bad.any() and (~bad).sum() >= 2:
            out[i, bad] = np.interp(EMULATOR_MU_F[bad], EMULATOR_MU_F[~bad], out[i, ~bad])
    return out


class Emulator:
    """fit (c)'s (5.1) means and SDs at the bins' midpoints, interpolated (bicubic) over
    a (ξL, μf) grid of the real ensemble (:data:`EMULATOR_XI_L` × :data:`EMULATOR_MU_F`),
    so that 200 fits cost seconds; outside the grid, and in a grid cell with a corner
    where the model failed, it raises RuntimeError, as the real model does where it
    fails (the fit's penalty)."""

    def __init__(self, theta: np.ndarray, pool=None):
        from scipy.interpolate import RectBivariateSpline

        self.theta = np.asarray(theta, dtype=float)
        jobs = [(x, m, self.theta) for x in EMULATOR_XI_L for m in EMULATOR_MU_F]
        got = list(pool.map(_emulator_point, jobs)) if pool else [_emulator_point(j) for j in jobs]
        shape = (EMULATOR_XI_L.size, EMULATOR_MU_F.size, self.theta.size)
        means = np.array([g[0] for g in got]).reshape(shape)
        sds = np.array([g[1] for g in got]).reshape(shape)
        self.valid = np.isfinite(means).all(axis=-1) & np.isfinite(sds).all(axis=-1)
        self.failed = int((~self.valid).sum())
        means = np.stack([_fill(means[..., k]) for k in range(shape[2])], axis=-1)
        sds = np.stack([_fill(sds[..., k]) for k in range(shape[2])], axis=-1)
        self.mean = [
            RectBivariateSpline(EMULATOR_XI_L, EMULATOR_MU_F, means[..., k])
            for k in range(self.theta.size)
        ]
        self.sd = [
            RectBivariateSpline(EMULATOR_XI_L, EMULATOR_MU_F, sds[..., k])
            for k in range(self.theta.size)
        ]
        model = _model_c()
        self.gamma, self.lam, self.closure = model.gamma, model.lam, model.closure
        self.n_theta0, self.n_beta0 = model.n_theta0, model.n_beta0

    def _at(self, splines, values, theta):
        x, m = float(values["xi_L"]), float(values["mu_f"])
        inside = (
            EMULATOR_XI_L[0] <= x <= EMULATOR_XI_L[-1]
            and EMULATOR_MU_F[0] <= m <= EMULATOR_MU_F[-1]
        )
        if inside:  # every corner of the cell holding (ξL, μf) where the model worked
            i = min(int(np.searchsorted(EMULATOR_XI_L, x, side="right")), EMULATOR_XI_L.size - 1)
            j = min(int(np.searchsorted(EMULATOR_MU_F, m, side="right")), EMULATOR_MU_F.size - 1)
            inside = bool(self.valid[max(i - 1, 0) : i + 1, max(j - 1, 0) : j + 1].all())
        if not inside:
            raise RuntimeError(f"xi_L = {x:.6g}, mu_f = {m:.6g}: outside the emulator's grid")
        out = []
        for t in np.atleast_1d(theta):
            k = int(np.argmin(np.abs(self.theta - t)))
            out.append(float(splines[k](x, m)[0, 0]))
        return np.array(out)

    def means(self, values, theta):
        return self._at(self.mean, values, theta)

    def distributions(self, values, theta):
        from types import SimpleNamespace

        return tuple(SimpleNamespace(sd=s) for s in self._at(self.sd, values, theta))


_EMULATOR: Emulator | None = None
_DRAWS = None


def _c_state():
    """The emulator and each run's (5.1) distribution at the truth (made once a worker)."""
    global _EMULATOR, _DRAWS
    if _EMULATOR is None:
        import pickle

        _EMULATOR = pickle.loads(Path(os.environ["SEDTRACK_COVERAGE_C"]).read_bytes())
        model = _model_c()
        _DRAWS = model.distributions(TRUTH_C, np.radians(RUNS_C))
    return _EMULATOR, _DRAWS


def fit_c_runs(xi, model):
    """Fit (c) on the six runs' ξ0 (at :data:`RUNS_C`) as the study runs it: 10° bins from
    40°, each run's σ :data:`SIGMA_RUN_C`, ξL and μf free from 0.036 and 0.25, the model's
    spread, the camera scale's systematic part; the FitResult."""
    import pandas as pd

    from sedtrack.fits import theta_bins
    from sedtrack.fits.engine import FitSettings
    from sedtrack.fits.separations import fit_separations

    points = pd.DataFrame({"theta_deg": RUNS_C, "xi": xi})
    binned = theta_bins.points_by_theta(points, np.arange(0.0, 100.0, 10.0)).assign(
        sigma_xi=SIGMA_RUN_C
    )
    return fit_separations(
        binned[binned["theta_mid"] >= 40],
        model,
        {**TRUTH_C, "xi_L": 0.036, "mu_f": 0.25},
        settings=FitSettings(scale_covar=False),
        spread="model",
        scale_sigma=SCALE_SIGMA,
    )


def fit_c(seed: int) -> list[Row]:
    """Fit (c) at table level: each run's ξ0 drawn from the (5.1) distribution at its θ,
    plus the estimator's error (:data:`SIGMA_RUN_C`) and a camera scale common to the
    runs (N(0, SCALE_SIGMA)); binned in 10° bins, fitted with ξL, μf free as
    ``sedtrack run`` does (model spread, bounded profiles, the scale's systematic part) on
    the :class:`Emulator`, which fails where the model does (μf beyond 0.45–0.75 by ξL:
    the fast path's line of centres stops turning in a slipping stage), as the real fit
    meets it."""
    emulator, draws = _c_state()
    rng = np.random.default_rng(seed)
    xi = []
    for d in draws:
        if rng.random() < d.p_S:
            xi.append(d.xi_S)
        else:
            xi.append(float(rng.choice(d.samples, p=d.weights / d.weights.sum())))
    eps = rng.normal(0.0, SCALE_SIGMA)
    xi = (2 + np.array(xi)) * (1 + eps) - 2 + rng.normal(0.0, SIGMA_RUN_C, len(xi))
    res = fit_c_runs(xi, emulator)
    if not res.converged:
        return [
            Row(k, TRUTH_C[k], np.nan, np.nan, np.nan, np.nan, np.nan) for k in ("xi_L", "mu_f")
        ]
    return [_from_fit(k, TRUTH_C[k], res[k]) for k in ("xi_L", "mu_f")]


# ------------------------------------------------------------------------------ runner

STUDIES = {
    "estimator-3.1": (estimator_31, "Eq. (3.1): δ0/a of a sphere–plane fall"),
    "estimator-3.2": (estimator_32, "Eq. (3.2): ξ0 of an inverted pair"),
    "fit-a": (fit_a, "Fit (a), figure 13: Δŷ0 and ln ξ90 from a trajectory"),
    "fit-b": (fit_b, "Fit (b), figure 14: β0, μf, ξL from the rotations (table level)"),
    "fit-c": (fit_c, "Fit (c), figure 15: ξL, μf from six inverted pairs"),
}


def run(
    name: str, n: int, workers: int = 2, emulator: Path | None = None
) -> tuple[list[Row], float]:
    """The study ``name`` over seeds 0 … n − 1; (rows, seconds per case).  Fit (c)'s
    emulator is read from ``emulator`` when that file exists, else built (and written
    there when given)."""
    fn = STUDIES[name][0]
    start = time.perf_counter()
    rows: list[Row] = []
    with ProcessPoolExecutor(workers) as pool:
        if name == "fit-c":
            import pickle
            import tempfile

            path = emulator or Path(tempfile.mkdtemp()) / "emulator.pkl"
            if not path.is_file():
                mids = np.radians([45.0, 65.0, 85.0])
                path.write_bytes(pickle.dumps(Emulator(mids, pool)))
            os.environ["SEDTRACK_COVERAGE_C"] = str(path)
    with ProcessPoolExecutor(workers) as pool:
        for i, got in enumerate(pool.map(fn, range(n), chunksize=1)):
            rows += got
            if (i + 1) % 10 == 0 or i + 1 == n:
                print(f"{name}: {i + 1}/{n} cases, {time.perf_counter() - start:.0f} s", flush=True)
    return rows, (time.perf_counter() - start) * workers / n


#: Accuracy limits a study's parameters are counted against (issue 15): |error| at
#: most this (relative to the truth for ξL).
LIMITS = {
    "beta0": (math.radians(0.1), False, "0.1°"),
    "mu_f": (0.01, False, "0.01"),
    "xi_L": (0.01, True, "1 %"),
}
#: Fit (c)'s limit on ξL from six standard-length runs (issue 15: within 10 %).
LIMITS_C = {"xi_L": (0.10, True, "10 %")}


def _within(param: str, rows: list[Row], limits: dict) -> str:
    if param not in limits:
        return "—"
    limit, relative, label = limits[param]
    k = sum(abs(r.value - r.truth) <= limit * (abs(r.truth) if relative else 1) for r in rows)
    return f"{k}/{len(rows)} within {label}"


def table(rows: list[Row], limits: dict | None = None) -> list[str]:
    """The coverage table of one study: one line per parameter."""
    out = [
        "| parameter | n | mean error | accuracy | 68.3 % interval holds truth | ± binomial SD | "
        "Clopper–Pearson 95 % | 95 % interval holds truth | ± binomial SD | in target |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for param in dict.fromkeys(r.param for r in rows):
        rs = [r for r in rows if r.param == param and np.isfinite(r.value)]
        failed = sum(1 for r in rows if r.param == param) - len(rs)
        n = len(rs)
        k68 = sum(r.lo68 <= r.truth <= r.hi68 for r in rs)
        k95 = sum(r.lo95 <= r.truth <= r.hi95 for r in rs)
        p68, p95 = k68 / n, k95 / n
        lo, hi = clopper_pearson(k68, n)
        ok = "yes" if 0.61 <= p68 <= 0.75 and 0.91 <= p95 <= 0.98 else "no"
        err = np.mean([r.value - r.truth for r in rs])
        limited = sum(r.limited for r in rs)
        notes = [f"{failed} failed"] * bool(failed) + [f"{limited} at a limit"] * bool(limited)
        label = param + (f" ({', '.join(notes)})" if notes else "")
        out.append(
            f"| {label} | {n} | {err:+.3g} | {_within(param, rs, limits or {})} | "
            f"{k68}/{n} = {p68:.3f} | "
            f"{math.sqrt(p68 * (1 - p68) / n):.3f} | [{lo:.3f}, {hi:.3f}] | "
            f"{k95}/{n} = {p95:.3f} | {math.sqrt(p95 * (1 - p95) / n):.3f} | {ok} |"
        )
    return out


def section(name: str, rows: list[Row], per_case: float) -> str:
    fn, title = STUDIES[name]
    doc = " ".join((fn.__doc__ or "").split())
    limits = {"fit-b": LIMITS, "fit-c": LIMITS_C}.get(name)
    return "\n".join(
        [
            f"## {title}",
            "",
            doc,
            "",
            *table(rows, limits),
            "",
            f"{per_case:.2f} s per case (one core).",
            "",
        ]
    )


def assemble(reports: Path) -> Path:
    """coverage.md from the section files that exist (in :data:`STUDIES` order, then the
    rendered study's)."""
    folder = reports / "fitting" / "coverage"
    lines = [
        "# Coverage of the fits' intervals",
        "",
        "Generated by `make coverage` (tests/benchmarks/coverage_study.py, "
        "tests/benchmarks/rendered_rotation_study.py); do not edit.",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python "
        f"{platform.python_version()}; load average {os.getloadavg()[1]:.1f} when assembled.",
        "",
        "Seeds: case i of a table-level study draws from numpy.random.default_rng(i), "
        "i = 0 … n − 1 (n in its table); the rendered scenes use noise seeds 0 … n − 1. "
        "`make coverage` runs n = 200 (20 rendered seeds); a table with a smaller n was "
        "run at the size the shared machine afforded (`--only NAME -n N`).  Times per case "
        "are wall time × 2 workers / n, so on a loaded machine they overstate the CPU "
        "time.",
        "",
        " ".join((__doc__ or "").split("\n\n")[1].split()),
        "",
        "The tracker's error model (measured on rendered scenes): ξ of an inverted pair "
        f"white {XI_WHITE:g} + AR(1) {XI_SLOW:g}, ρ = {XI_RHO:g}; rotation angles "
        + ", ".join(f"{k} {s:g}° (ρ = {r:g})" for k, (s, r) in ANGLE_ERRORS.items())
        + f", scale 1σ {ANGLE_SCALE_SIGMA:g} per sphere; camera scale 1σ {SCALE_SIGMA:g}; "
        "the inversion instant uniform within ±½ frame.",
        "",
    ]
    for name in [*STUDIES, "rendered-b"]:
        path = folder / f"{name}.md"
        if path.exists():
            lines.append(path.read_text())
    return write_text(reports / "fitting" / "coverage.md", "\n".join(lines))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("reports", nargs="?", default="reports")
    p.add_argument("--only", choices=tuple(STUDIES), action="append")
    p.add_argument("-n", type=int, default=200)
    p.add_argument(
        "--emulator",
        type=Path,
        metavar="FILE",
        help="fit (c)'s emulator: read from FILE when it exists, else built and written there "
        "(it depends only on EMULATOR_XI_L, EMULATOR_MU_F and the model)",
    )
    args = p.parse_args(argv)
    reports = Path(args.reports)
    for name in args.only or STUDIES:
        rows, per_case = run(name, args.n, emulator=args.emulator)
        write_text(reports / "fitting" / "coverage" / f"{name}.md", section(name, rows, per_case))
    print(assemble(reports))
    return 0


if __name__ == "__main__":
    sys.exit(main())
