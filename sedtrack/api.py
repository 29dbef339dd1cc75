"""The Python face of sedtrack: the calls a scientist makes in a notebook.

Each is re-exported by :mod:`sedtrack` (``sedtrack.simulate``, ``sedtrack.track`` …) and
loaded on first use.  They are the functions ``sedtrack`` runs on the command line, with
the same defaults and the same checks; every result prints itself (``print(result)``).
Units: SI and degrees at this boundary, ξ = 2δ/(a1 + a2) for gaps (docs/files.md).

The examples run from the repository's root (they read ``data_samples/``); the tests run
them (tests/test_api.py).  A longer walk from a scene to a fitted roughness is
docs/tutorial.py.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd

from sedtrack.calibration.positions import FolderCalibration
from sedtrack.estimators import workflow
from sedtrack.estimators.workflow import ROUGHNESS_METHODS, SEPARATION_METHODS, XI1, XI2, Outcome
from sedtrack.files.accuracy import DEFAULT, tracking_background
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import known_values, pick
from sedtrack.files.io import output_folder
from sedtrack.files.names import COMPARE_REPORT, PAIR_TABLE, TRACKS_TABLE
from sedtrack.files.schema import load_pair
from sedtrack.fits import contact_fits
from sedtrack.fits.engine import FitResult
from sedtrack.fits.settings import ModelFitSettings, find_fit_settings, read_fit_settings
from sedtrack.pipeline.batch import BatchResult, run_batch, scheduler_executor
from sedtrack.pipeline.steps import plane_table_from_tracks, trajectory_fits, with_accuracy
from sedtrack.reporting.compare import load_inputs, write_compare_report
from sedtrack.scenes.scene import Scene, read_scene
from sedtrack.scenes.simulate import simulate as _simulate
from sedtrack.tracking.run import track_folder

__all__ = [
    "Tracked",
    "compare",
    "load_pair",
    "read_scene",
    "fit_rotations",
    "fit_separations",
    "fit_trajectory",
    "roughness",
    "run",
    "separation",
    "simulate",
    "track",
]


def simulate(
    scene: str | os.PathLike | Scene, out: str | os.PathLike, *, force: bool = False
) -> Path:
    """Render a scene into an experiment folder with its exact truth.

    Parameters
    ----------
    scene : path or Scene
        A scene file (TOML, SI units; format in docs/files.md) or a scene already read
        (:func:`sedtrack.scenes.scene.read_scene`).
    out : path
        The experiment folder to create: ``experiment.toml``, one video per camera,
        ``truth.csv`` (the pair table at every captured instant, exact) and
        ``truth_frames.csv``.
    force : bool
        Replace ``out`` when it is a folder this function wrote; any other existing path
        is refused.

    Returns
    -------
    Path
        The folder.

    Examples
    --------
    >>> import sedtrack, tempfile
    >>> work = tempfile.mkdtemp()
    >>> folder = sedtrack.simulate("data_samples/plane_fall.toml", f"{work}/fall")
    >>> sorted(p.name for p in folder.iterdir())
    ['experiment.toml', 'side.mkv', 'truth.csv', 'truth.json', 'truth_frames.csv']
    """
    if not isinstance(scene, Scene):
        scene = read_scene(scene)
    return _simulate(scene, out, force=force)


@dataclass(frozen=True, repr=False)
class Tracked:
    """What tracking measured in one experiment folder.

    ``tracks`` is the tracks table (one row per frame, camera and sphere, pixels;
    docs/files.md), ``pair`` the pair table (both centres in metres, θ, the gap, ξ, the
    rotation angles; None for one sphere), ``summary`` tracking's record
    (``track.json``: time offset, identities, radius check, flag counts) and ``outdir``
    where they were written.
    """

    folder: Path
    outdir: Path
    tracks: pd.DataFrame
    pair: pd.DataFrame | None
    summary: Mapping[str, Any]

    def __str__(self) -> str:
        frames = ", ".join(f"{cam} {n}" for cam, n in self.summary.get("frames", {}).items())
        flags = ", ".join(f"{k} {v}" for k, v in self.summary.get("flags", {}).items())
        lines = [
            f"tracked {self.folder} -> {self.outdir}",
            f"frames: {frames or 'none'}; flagged rows: {flags or 'none'}",
        ]
        if self.pair is not None:
            lines.append(f"pair table: {len(self.pair)} rows")
        if self.summary.get("time_offset_s") is not None:
            lines.append(f"top camera offset: {self.summary['time_offset_s']:.6g} s")
        return "\n".join(lines)

    __repr__ = __str__


def track(
    folder: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    overlay: bool = False,
    force: bool = False,
    scale_from_radius: bool = False,
    allow_outside: bool = False,
    accuracy: str = DEFAULT,
) -> Tracked:
    """Track both spheres in an experiment folder's videos (paper §3).

    Centres and radii to a hundredth of a pixel (edge fits with exact pixel coverage),
    marker angles, identities kept by motion and appearance, the cameras synchronised,
    and the pair table in the world frame (docs/architecture.md, "Frames, signs and units").

    Parameters
    ----------
    folder : path
        An experiment folder (``experiment.toml`` and one video per camera).
    out : path, optional
        Write to ``out/<folder name>/`` instead of ``folder/sedtrack/``.
    overlay : bool
        Also write annotated videos (fitted circles, identities, flags).
    force : bool
        Track again even when the outputs are current (their stamp matches the inputs).
    scale_from_radius : bool
        Calibrate each camera's scale from the fitted and the known radii instead of
        ``scale_px_per_m``.
    allow_outside : bool
        Let camera files lie outside the experiment folder.
    accuracy : str
        ``"fast"``, ``"default"`` (the settings as given) or ``"reference"``: at ``fast``,
        each camera's background is ``level`` (every frame re-fitted from the prediction)
        (:mod:`sedtrack.files.accuracy`).

    Returns
    -------
    Tracked

    Examples
    --------
    >>> import sedtrack, tempfile
    >>> work = tempfile.mkdtemp()
    >>> tracked = sedtrack.track("data_samples/plane_fall", out=work)
    >>> list(tracked.tracks.columns[:5])
    ['frame', 't', 'camera', 'sphere', 'x_px']
    >>> tracked.pair is None  # one sphere: no pair table
    True
    """
    folder = Path(folder)
    summary = track_folder(
        folder,
        out,
        overlay=overlay,
        force=force,
        scale_from_radius=scale_from_radius,
        progress=False,
        allow_outside=allow_outside,
        pair_hook=FolderCalibration(),
        background=tracking_background(accuracy),
    )
    outdir = output_folder(folder, out)
    pair = outdir / PAIR_TABLE
    return Tracked(
        folder,
        outdir,
        read_table(outdir / TRACKS_TABLE),
        load_pair(pair) if pair.exists() else None,
        summary,
    )


def _pair_and_known(source, pair_kind: str):
    """The pair table and the known values of an estimator's source: an experiment folder
    already tracked (its ``DIR/sedtrack/pair.csv`` and ``experiment.toml``) or a table."""
    if isinstance(source, pd.DataFrame):
        return source, known_values(None)
    folder = Path(source)
    known = known_values(folder)
    if known.kind != pair_kind:
        raise ValueError(f"{folder}: kind = {known.kind!r}; this estimate needs kind {pair_kind!r}")
    outdir = output_folder(folder)
    if pair_kind == "plane":  # one sphere: its table is made from the side camera's track
        return plane_table_from_tracks(folder, outdir), known
    return load_pair(outdir / PAIR_TABLE), known


def roughness(
    source: str | os.PathLike | pd.DataFrame,
    *,
    radius_m: float | None = None,
    t0_s: float | None = None,
    sigma_t0_s: float | None = None,
    methods: Sequence[str] = ROUGHNESS_METHODS,
    noise_m: float | None = None,
    u0_m_s: float | None = None,
) -> Outcome:
    """Hydrodynamic roughness δ0/a of a sphere that falls away from a plane (eq. 3.1).

    Three estimators, each with its 1σ split into tracking noise and the uncertainty of
    the inversion instant t0: ``paper`` (eq. 3.1 from the times to fall one radius and
    one diameter; leading order in δ0/a, it reads exact falls high), ``lubrication``
    (whole-track fit of the law behind eq. 3.1) and ``exact`` (whole-track fit with
    Brenner's 1961 mobility).  Rows whose quality flags spoil the centre are dropped.

    Parameters
    ----------
    source : path or DataFrame
        A tracked experiment folder of kind ``plane`` (its pair table and
        ``experiment.toml``), or a pair table (then give the values below).
    radius_m, t0_s, sigma_t0_s : float, optional
        Sphere radius a (m), inversion instant t0 and its 1σ (s); default from
        ``experiment.toml`` (σ of t0: one side-camera frame).
    methods : sequence of str
        A subset of ``("paper", "lubrication", "exact")``.
    noise_m, u0_m_s : float, optional
        Tracking noise of the centre height (m; estimated when omitted) and a measured
        Stokes velocity (m/s; fixes it in the fits).

    Returns
    -------
    Outcome
        ``estimates`` by method (dimensionless δ0/a; ``value * radius_m`` is δ0 in m),
        ``failed`` by method with the reason, the rows used and dropped.

    Examples
    --------
    >>> import sedtrack, tempfile
    >>> work = tempfile.mkdtemp()
    >>> folder = sedtrack.simulate("data_samples/plane_fall.toml", f"{work}/fall")
    >>> _ = sedtrack.track(folder)
    >>> outcome = sedtrack.roughness(folder, methods=["exact"])
    >>> e = outcome.estimates["exact"]
    >>> e.quantity, round(e.value * 3.18e-3 * 1e6)  # δ0 in µm; the scene's is 10 µm
    ('delta0_over_a', 10)
    """
    table, known = _pair_and_known(source, "plane")
    a = pick("the sphere radius", radius_m, known.radius1_m, "radius_m")
    t0 = pick("the inversion instant t0", t0_s, known.t0_s, "t0_s")
    s0 = pick("the uncertainty of t0", sigma_t0_s, known.sigma_t0_s, "sigma_t0_s")
    return workflow.roughness(table, a, t0, s0, list(methods), noise_m, u0_m_s)


def separation(
    source: str | os.PathLike | pd.DataFrame,
    *,
    t0_s: float | None = None,
    sigma_t0_s: float | None = None,
    methods: Sequence[str] = SEPARATION_METHODS,
    xi1: float = XI1,
    xi2: float = XI2,
    noise: float | None = None,
    lam: float | None = None,
    gamma: float | None = None,
) -> Outcome:
    """Nominal separation ξ0 = 2δ0/(a1 + a2) of an inverted pair at the inversion (eq. 3.2).

    Three estimators: ``paper`` (eq. 3.2, with its missing logarithm restored, from the
    times to reach ξ1 and ξ2; it assumes L = L1 ξ and reads high), ``leading`` (whole-track
    fit of the law behind eq. 3.2 up to ξ2) and ``exact`` (whole-track fit with the exact
    two-sphere L(ξ), which needs λ and γ).

    Parameters
    ----------
    source : path or DataFrame
        A tracked experiment folder of kind ``inverted-pair``, or a pair table.
    t0_s, sigma_t0_s : float, optional
        Inversion instant and its 1σ (s); default from ``experiment.toml``.
    methods : sequence of str
        A subset of ``("paper", "leading", "exact")``.
    xi1, xi2 : float
        The levels of eq. (3.2) (the paper's 0.05 and 0.10).
    noise : float, optional
        Tracking noise of ξ (estimated when omitted).
    lam, gamma : float, optional
        λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ) for ``exact``; default from the folder.

    Returns
    -------
    Outcome

    Examples
    --------
    >>> import sedtrack
    >>> truth = sedtrack.load_pair("data_samples/inverted_theta52/truth.csv")
    >>> outcome = sedtrack.separation(truth, t0_s=0.5, sigma_t0_s=0.05, lam=1.0,
    ...                               gamma=0.02, methods=["exact"])
    >>> round(outcome.estimates["exact"].value, 4)  # the scene's ξ at t0 is 0.0159
    0.0159
    """
    table, known = _pair_and_known(source, "inverted-pair")
    t0 = pick("the inversion instant t0", t0_s, known.t0_s, "t0_s")
    s0 = pick("the uncertainty of t0", sigma_t0_s, known.sigma_t0_s, "sigma_t0_s")
    lam = known.lam if lam is None else lam
    gamma = known.gamma if gamma is None else gamma
    return workflow.separation(table, t0, s0, list(methods), xi1, xi2, noise, lam, gamma)


def fit_trajectory(
    pair: pd.DataFrame, lam: float, gamma: float, part: str = "approach"
) -> FitResult:
    """Figure 13's fit of a pair's relative trajectory, free motion only (paper §5).

    ``part = "approach"``: the far-field offset Δŷ0 (parameter ``offset``, in mean radii
    (a1 + a2)/2) from the path upstream of contact; ``"separation"``: ln ξ at θ = 90°
    (parameter ``ln_xi90``) from the path downstream.  Rows with ξ ≤ 0.1 and rows whose
    flags spoil ξ are left out.  Raises ValueError when the track has too few rows.

    Parameters
    ----------
    pair : DataFrame
        A pair table (docs/files.md).
    lam, gamma : float
        λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ).
    part : {"approach", "separation"}

    Examples
    --------
    >>> import sedtrack
    >>> truth = sedtrack.load_pair("data_samples/pair_encounter/truth.csv")
    >>> res = sedtrack.fit_trajectory(truth, lam=1.0, gamma=0.02)
    >>> round(res["offset"].value, 2)  # the scene's Δŷ0 is 0.5
    0.5
    """
    parts = {"approach": 0, "separation": 1}
    if part not in parts:
        raise ValueError(f"part = {part!r}: must be one of {', '.join(parts)}")
    _, res = trajectory_fits(pair, lam, gamma)[parts[part]]
    if not isinstance(res, FitResult):
        raise ValueError(res)
    return res


def _settings(settings: str | os.PathLike | ModelFitSettings) -> ModelFitSettings:
    return settings if isinstance(settings, ModelFitSettings) else read_fit_settings(settings)


def fit_rotations(
    pair: pd.DataFrame,
    settings: str | os.PathLike | ModelFitSettings,
    lam: float,
    gamma: float,
    *,
    accuracy: str = DEFAULT,
    **rotations: Any,
) -> FitResult:
    """Figure 14's fit (b): β0, μf and ξL of the contact model from the rotation angles.

    φ1 and φ2 against θ from first contact (the first usable row with ξ ≤
    ``contact_xi``, whose θ is θ0) to θ = 90° are fitted with the two-roughness model
    (paper §2), ξS, ΦL and the closure held at the settings' ``[contact]``.  β0 and the
    angle offsets c1, c2 are in radians in the result and in degrees in its report.

    Parameters
    ----------
    pair : DataFrame
        A pair table with θ, ξ, φ1, φ2 (docs/files.md).
    settings : path or ModelFitSettings
        A fit settings file (``fit.toml``, docs/files.md) with ``[contact]`` and
        ``[rotations]``.
    lam, gamma : float
        λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ).
    accuracy : str
        ``"fast"``, ``"default"`` (the settings as given) or ``"reference"``: the local
        fits' starts and the profiled parameters, from the settings' ``beta0_starts`` and
        ``profile`` (:mod:`sedtrack.files.accuracy`).
    **rotations
        Keys of ``[rotations]`` to override (e.g. ``profile=()``, ``errors="white"``),
        after ``accuracy``.

    Examples
    --------
    >>> import sedtrack
    >>> truth = sedtrack.load_pair("data_samples/pair_contact/truth.csv").iloc[::4]
    >>> res = sedtrack.fit_rotations(truth, "data_samples/fit.toml", lam=1.0, gamma=0.02,
    ...                              profile=(), errors="white")
    >>> round(res["mu_f"].value, 4), round(res["xi_L"].value, 4)  # the scene's: 0.15, 0.06
    (0.15, 0.06)
    """
    fit = _settings(settings)
    reason = fit.rotation_reason()
    if reason is not None:
        raise ValueError(reason)
    rot = replace(with_accuracy(fit, accuracy).rotations, **rotations)
    res, _, _ = contact_fits.rotation_fit(pair, fit.contact, rot, lam, gamma)
    return res


def fit_separations(
    runs: pd.DataFrame,
    settings: str | os.PathLike | ModelFitSettings,
    *,
    accuracy: str = DEFAULT,
) -> FitResult:
    """Figure 15's fit (c): ξL, μf (or any of ξL, ξS, μf, ΦL) from ξ0 against θ (eq. 5.1).

    The runs' ξ0 are binned by their θ at inversion; each bin's mean and spread across
    runs are fitted with the ensemble average of eq. (5.1) over first contacts.

    Parameters
    ----------
    runs : DataFrame
        One row per inverted pair: ``theta_deg`` (θ at inversion, degrees), ``xi0`` (its
        ξ0), ``lam``, ``gamma`` (the pair's; one pair of spheres for all runs), and
        optionally ``name``, ``sigma_xi`` (ξ0's 1σ; absent: not measured) and
        ``scale_sigma`` (the camera scale's relative 1σ; absent: not stated, 0).
    settings : path or ModelFitSettings
        A fit settings file with ``[contact]`` and ``[separations]``.
    accuracy : str
        ``"fast"``, ``"default"`` (the settings as given) or ``"reference"``: the (5.1)
        ensemble's grid, from the settings' ``n_theta0`` and ``n_beta0``
        (:mod:`sedtrack.files.accuracy`).

    Examples
    --------
    >>> import pandas as pd, sedtrack
    >>> runs = pd.DataFrame({"theta_deg": [32, 38, 52, 58, 72, 78],
    ...                      "xi0": [0.01603, 0.03339, 0.01591, 0.03317, 0.02261, 0.0363],
    ...                      "lam": 1.0, "gamma": 0.02})
    >>> res = sedtrack.fit_separations(runs, "data_samples/fit.toml")
    >>> 0.05 < res["xi_L"].value < 0.07  # the runs were made with ξL = 0.06
    True
    """
    fit = with_accuracy(_settings(settings), accuracy)
    reason = fit.separation_reason()
    if reason is not None:
        raise ValueError(reason)
    missing = sorted({"theta_deg", "xi0", "lam", "gamma"} - set(runs.columns))
    if missing:
        raise ValueError(f"runs: missing column(s) {missing}")
    points = runs.rename(columns={"xi0": "xi"})
    if "name" not in points:
        points = points.assign(name=[f"run {i + 1}" for i in range(len(points))])
    if "sigma_xi" not in points:
        points = points.assign(sigma_xi=float("nan"))  # not measured
    if "scale_sigma" not in points:
        points = points.assign(scale_sigma=0.0)  # not stated
    cols = ["name", "theta_deg", "xi", "sigma_xi", "scale_sigma", "lam", "gamma"]
    out = contact_fits.separation_fit(points[cols], fit.contact, fit.separations)
    if not isinstance(out.result, FitResult):
        raise ValueError(out.result)
    return out.result


def run(
    root: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    jobs: int | None = None,
    fit_settings: str | os.PathLike | None = None,
    force: bool = False,
    scheduler: str | None = None,
    allow_outside: bool = False,
    progress: bool = False,
    accuracy: str = DEFAULT,
) -> BatchResult:
    """Every experiment folder under ``root`` by its kind, then the batch report.

    Pair folders: tracking and fits (a), (b); plane falls: eq. (3.1); inverted pairs:
    eq. (3.2) and θ at inversion; then figure 15's fit (c) over the inverted pairs.
    Resumable (a folder whose stamp is current is skipped) and safe against kills.

    Parameters
    ----------
    root : path
        The folder to search for experiment folders.
    out : path, optional
        Output root (``out/<folder relative to root>/``); default each folder's
        ``sedtrack/``.
    jobs : int, optional
        Worker processes of the local pool (default one per CPU).
    fit_settings : path, optional
        The fit settings (default ``root/fit.toml`` when it exists).
    force : bool
        Redo every step.
    scheduler : str, optional
        The address of a Dask scheduler to run on instead of the local pool.
    allow_outside : bool
        Let camera files lie outside their experiment folder.
    progress : bool
        Show the finished folders as they come (a bar on a terminal, else a line each),
        as ``sedtrack run`` does.
    accuracy : str
        ``"fast"``, ``"default"`` (the settings as given) or ``"reference"``: tracking's
        background, fit (b)'s starts and profiles, fit (c)'s ensemble grid
        (:mod:`sedtrack.files.accuracy`).

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> import shutil, sedtrack, tempfile
    >>> work = tempfile.mkdtemp()
    >>> _ = shutil.copytree("data_samples/plane_fall", f"{work}/lab/plane_fall")
    >>> result = sedtrack.run(f"{work}/lab", jobs=1)
    >>> result.table[["folder", "kind", "status"]].values.tolist()
    [['plane_fall', 'plane', 'ran']]
    """
    fit = find_fit_settings(root, fit_settings)
    if scheduler is None:
        return run_batch(
            root,
            out,
            jobs=jobs,
            force=force,
            fit=fit,
            allow_outside=allow_outside,
            show_progress=progress,
            accuracy=accuracy,
        )
    if jobs is not None:
        raise ValueError("jobs sets the local pool; with a scheduler the cluster decides")
    with scheduler_executor(scheduler) as executor:
        return run_batch(
            root,
            out,
            executor=executor,
            force=force,
            fit=fit,
            allow_outside=allow_outside,
            show_progress=progress,
            accuracy=accuracy,
        )


def compare(
    folder: str | os.PathLike,
    simulation: str | os.PathLike | None = None,
    *,
    model: bool = False,
    out: str | os.PathLike | None = None,
    time_offset_s: float = 0.0,
    force: bool = False,
) -> dict[str, pd.DataFrame]:
    """A tracked experiment against a simulation of it, or the contact model fitted to it.

    Writes the comparison report (HTML: θ(t), ξ(θ), φ1, φ2 and the relative path
    overlaid, with residuals) and returns, per reference, the residual statistics: for
    θ, φ1, φ2 (degrees), ξ, the gap and r1 − r2 (µm) the rows compared, bias, RMS and
    largest residual.

    Parameters
    ----------
    folder : path
        An experiment folder already tracked, or its output folder.
    simulation : path, optional
        A folder :func:`simulate` wrote, or its ``truth.csv``.
    model : bool
        Also compare with the contact model at fit (b)'s values (``fits.json`` of
        ``sedtrack run``).
    out : path, optional
        The report (default ``compare.html`` beside the pair table).
    time_offset_s : float
        Measured time of the simulation's t = 0.
    force : bool
        Replace an existing report.

    Examples
    --------
    >>> import sedtrack, tempfile
    >>> work = tempfile.mkdtemp()
    >>> _ = sedtrack.track("data_samples/pair_clean", out=work)
    >>> tables = sedtrack.compare(f"{work}/pair_clean", "data_samples/pair_clean")
    >>> stats = tables["simulation"].set_index("quantity")
    >>> bool(stats.loc["theta", "rms"] < 0.05)  # degrees
    True
    """
    inputs = load_inputs(folder, simulation, None, model)
    path = out if out is not None else inputs.pair_path.parent / COMPARE_REPORT
    return write_compare_report(path, inputs, time_offset_s, force)
