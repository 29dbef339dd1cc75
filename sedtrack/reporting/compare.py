"""Overlay a tracked experiment and a simulation or the fitted model, with residuals.

``sedtrack compare DIR [SIM] [--model]`` (:mod:`sedtrack.cli.compare`) puts the
pair table a tracking run measured (schema.PAIR, ``pair.csv``) beside

- a simulation of it: the ``truth.csv`` that ``sedtrack simulate`` writes (the same
  columns, exact), and/or
- the contact model (paper §2) run with figure 14's fitted parameters, fit (b), from
  the ``fits.json`` that ``sedtrack run`` writes (:func:`model_reference`),

and reports, on one self-contained HTML page (:class:`sedtrack.reporting.html.Report`), θ(t),
ξ(θ), φ1(t), φ2(t) and the heavy sphere's path relative to the light one drawn over
each other, the residuals against time, and per quantity the number of rows compared,
the bias (mean of measured − reference), the RMS and the largest absolute residual.

The tables are joined on time ("compare = join on t", docs/architecture.md): the reference
is interpolated linearly at each measured instant (a simulation after a stated time
offset); measured rows outside the reference's interval are not compared (and
counted), never extrapolated.  Rows whose quality flags spoil a quantity are left out
of it as the pair report leaves them out (:func:`sedtrack.reporting.pair.usable`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sedtrack.files.experiment import read_experiment
from sedtrack.files.io import file_digest, output_folder
from sedtrack.files.names import (
    EXPERIMENT_FILE,
    FITS_FILE,
    PAIR_TABLE,
    TRACK_SUMMARY,
    TRUTH_FILE,
)
from sedtrack.files.quality import usable
from sedtrack.files.schema import PAIR, load_pair
from sedtrack.files.units import PairScales, fold_beta0
from sedtrack.fits.contact_fits import first_contact
from sedtrack.fits.settings import ContactSettings, FixedContact
from sedtrack.model.contact.simulate import simulate
from sedtrack.reporting.html import Report
from sedtrack.reporting.pair import error_row, truth_error

#: The relative-position residual's row in the statistics table.
RELATIVE = "r1 - r2"


@dataclass(frozen=True)
class Reference:
    """What the measurement is compared with: a table with schema.PAIR's columns.

    ``label`` names it in the report ("simulation", "contact model"), ``source`` is
    the file it came from, ``note`` says how it was made.
    """

    label: str
    table: pd.DataFrame
    source: Path
    note: str


@dataclass(frozen=True)
class Inputs:
    """What a comparison reads: the measured table and its file, a1 (m), the references,
    and the name of the experiment folder (the report's title)."""

    pair: pd.DataFrame
    pair_path: Path
    radius_m: float
    references: tuple[Reference, ...]
    name: str

    @property
    def shown(self) -> str:
        """The measured table as the report names it: ``NAME/pair.csv``."""
        return f"{self.name}/{self.pair_path.name}"


def find_pair_table(folder: str | os.PathLike, pair: str | os.PathLike | None = None) -> Path:
    """The measured pair table of ``folder``: ``pair`` if given, else the first that exists
    of ``folder/pair.csv`` (``folder`` is an output folder, e.g. ``sedtrack run -o OUT``'s
    ``OUT/NAME``) and ``folder/sedtrack/pair.csv`` (``sedtrack track folder``)."""
    if pair is not None:
        return Path(pair)
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(
            f"{folder}: not a folder (give an experiment folder tracked by "
            "`sedtrack track` or `sedtrack run`)"
        )
    for path in (folder / PAIR_TABLE, output_folder(folder) / PAIR_TABLE):
        if path.is_file():
            return path
    raise ValueError(
        f"{folder}: no pair table ({PAIR_TABLE} in the folder or in its "
        f"{output_folder(folder).name}/ output folder): run `sedtrack track "
        f"{folder}` first, or name the table with --pair"
    )


def find_simulation(path: str | os.PathLike) -> Path:
    """The simulation's table: ``path/truth.csv`` for a folder, else ``path`` itself."""
    path = Path(path)
    if path.is_dir():
        if not (path / TRUTH_FILE).is_file():
            raise ValueError(
                f"{path}: no {TRUTH_FILE}: not a folder `sedtrack simulate` "
                "wrote (make one with `sedtrack simulate SCENE.toml -o DIR`)"
            )
        return path / TRUTH_FILE
    if not path.exists():
        raise ValueError(f"{path}: no such simulation folder or {TRUTH_FILE} file")
    return path


def experiment_of(*folders: Path | None):
    """The experiment (experiment.toml) of the first of ``folders`` that has one: the
    folder given, the one tracking recorded (:func:`tracked_folder`), the simulation's."""
    for folder in folders:
        if folder is not None and (folder / EXPERIMENT_FILE).is_file():
            return read_experiment(folder)
    names = ", ".join(str(f) for f in folders if f is not None)
    raise ValueError(f"no experiment.toml in {names}: the spheres' radii and densities are needed")


def load_inputs(
    folder: str | os.PathLike,
    simulation: str | os.PathLike | None = None,
    pair: str | os.PathLike | None = None,
    model: bool = False,
) -> Inputs:
    """Read the measured table, and the simulation and/or the fitted model to compare with.

    Tables are checked against schema.PAIR (errors name the file).  ``model``: the
    contact model with fit (b)'s parameters (:func:`fitted_model`).
    """
    if simulation is None and not model:
        raise ValueError("nothing to compare with: give a simulation (SIM), --model, or both")
    pair_path = find_pair_table(folder, pair)
    measured = load_pair(pair_path)
    sim_path = None if simulation is None else find_simulation(simulation)
    exp = experiment_of(
        Path(folder), tracked_folder(pair_path), None if sim_path is None else sim_path.parent
    )
    refs = []
    if sim_path is not None:
        sim = load_pair(sim_path)
        if len(sim) < 2 or np.any(np.diff(sim["t"].to_numpy()) < 0):
            raise ValueError(f"{sim_path}: needs at least two rows in increasing t")
        refs.append(Reference("simulation", sim, sim_path, f"the simulation's table {sim_path}"))
    if model:
        scales = exp.pair_scales()
        refs.append(model_reference(fitted_model(pair_path, scales), scales, measured))
    name = Path(folder).resolve().name
    return Inputs(measured, pair_path, exp.sphere(1).radius_m, tuple(refs), name)


def tracked_folder(pair_path: Path) -> Path | None:
    """The experiment folder tracking recorded beside the pair table (``track.json``)."""
    record = pair_path.parent / TRACK_SUMMARY
    try:
        folder = json.loads(record.read_text(encoding="utf-8")).get("folder")
    except (OSError, ValueError, AttributeError):
        return None
    return Path(folder) if isinstance(folder, str) else None


#: What to check when no measured instant lies in a reference's interval, by its label.
NO_OVERLAP_HINT = {
    "simulation": "check the simulation's --time-offset",
    "contact model": "the model's contact instant t_c is aligned with the track by θ (its "
    "note states t_c): check fits.json and experiment.toml's viscosity",
}


def overlap(
    pair: pd.DataFrame, sim: pd.DataFrame, time_offset_s: float = 0.0, label: str = "simulation"
):
    """The measured rows inside the reference's interval, and the shifted reference.

    The reference's time is moved by ``time_offset_s`` (its t = 0 is then measured
    t = time_offset_s).  Raises when no measured row lies in its interval, with what to
    check for the reference named ``label`` (:data:`NO_OVERLAP_HINT`).
    """
    sim = sim.assign(t=sim["t"] + time_offset_s)
    t = pair["t"].to_numpy()
    inside = (t >= sim["t"].iloc[0]) & (t <= sim["t"].iloc[-1])
    if not inside.any():
        raise ValueError(
            f"no measured instant lies in the compared interval [{sim['t'].iloc[0]:g}, "
            f"{sim['t'].iloc[-1]:g}] s of the {label} (measured {t.min():g} to "
            f"{t.max():g} s): {NO_OVERLAP_HINT[label]}"
        )
    return pair[inside].reset_index(drop=True), sim


def _relative(df: pd.DataFrame) -> np.ndarray:
    return df[["x1", "y1", "z1"]].to_numpy() - df[["x2", "y2", "z2"]].to_numpy()


def residual_table(pair: pd.DataFrame, sim: pd.DataFrame) -> pd.DataFrame:
    """Per quantity: unit, rows, bias, RMS, max abs of measured − simulated.

    θ, ξ, φ1, φ2 and the gap as :func:`sedtrack.reporting.pair.truth_error` has them, and
    the relative position r1 − r2 (µm): the length of its residual vector, so its
    "bias" is the mean length (3D, independent of the plane of motion); rows without a
    3D position (no y: DEPTH) are left out of it, :func:`no_3d_rows` counts them.
    ``pair`` must lie inside the simulated interval (:func:`overlap`).
    """
    table = truth_error(pair, sim)
    good = pair[usable(pair, "xi")]
    at = good["t"].to_numpy()
    sim_rel = np.column_stack([np.interp(at, sim["t"], c) for c in _relative(sim).T])
    err = 1e6 * np.linalg.norm(_relative(good) - sim_rel, axis=1)
    row = error_row(RELATIVE, "µm", err)
    return pd.concat([table, pd.DataFrame([row])], ignore_index=True)


def no_3d_rows(pair: pd.DataFrame) -> int:
    """The rows whose centres are usable but not known in 3D (no y without a top view:
    DEPTH), which the r1 − r2 statistics of :func:`residual_table` leave out."""
    good = pair[usable(pair, "xi")]
    return int((~np.all(np.isfinite(_relative(good)), axis=1)).sum())


def _in_plane(df: pd.DataFrame, e: np.ndarray, a1: float) -> tuple[np.ndarray, np.ndarray]:
    d = _relative(df)
    return (d[:, :2] @ e) / a1, d[:, 2] / a1


def horizontal_axis(pair: pd.DataFrame) -> np.ndarray:
    """The unit horizontal direction along which r1 − r2 moves most (principal axis)."""
    d = _relative(pair)[:, :2]
    d = d[np.all(np.isfinite(d), axis=1)]
    if len(d) < 2:
        return np.array([1.0, 0.0])
    _, _, vt = np.linalg.svd(d - d.mean(axis=0), full_matrices=False)
    e = vt[0]
    return e if e[0] >= 0 else -e


def figures(
    pair: pd.DataFrame, sim: pd.DataFrame, a1: float, label: str = "simulation"
) -> list[tuple[Figure, str]]:
    """The overlays of ``sim`` (named ``label``) and the residuals, as (Figure, caption)."""
    meas = dict(ls="", marker=".", ms=3, label="measured")
    simu = dict(ls="-", lw=1.2, color="k", alpha=0.7, label=label)
    deg = np.degrees
    out = []
    good = {c: pair[usable(pair, c)] for c in ("xi", "phi1", "phi2")}
    fig = Figure(figsize=(9, 3.2))
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(good["xi"].t, deg(good["xi"].theta), **meas)
    ax1.plot(sim.t, deg(sim.theta), **simu)
    ax1.set(xlabel="t (s)", ylabel="θ (deg)")
    ax2.plot(deg(good["xi"].theta), good["xi"].xi, **meas)
    ax2.plot(deg(sim.theta), sim.xi, **simu)
    ax2.set(xlabel="θ (deg)", ylabel="ξ", yscale="log")
    ax1.legend()
    fig.tight_layout()
    out.append((fig, "θ against time, and the separation ξ against θ"))

    fig = Figure(figsize=(9, 3.2))
    axes = fig.subplots(1, 2)
    for ax, col, name in zip(axes, ("phi1", "phi2"), ("heavy, φ1", "light, φ2"), strict=True):
        ax.plot(good[col].t, deg(good[col][col]), **meas)
        ax.plot(sim.t, deg(sim[col]), **simu)
        ax.set(xlabel="t (s)", ylabel=f"{name} (deg)")
    axes[0].legend()
    fig.tight_layout()
    out.append((fig, "Rotation angles of the heavy (φ1) and the light (φ2) sphere"))

    e = horizontal_axis(good["xi"])
    fig = Figure(figsize=(4.5, 4.5))
    ax = fig.add_subplot()
    ax.plot(*_in_plane(good["xi"], e, a1), **meas)
    ax.plot(*_in_plane(sim, e, a1), **simu)
    ax.set(xlabel="horizontal Δ / a1", ylabel="Δz / a1", aspect="equal")
    ax.legend()
    out.append(
        (
            fig,
            "The heavy sphere relative to the light one (r1 − r2), in radii a1: "
            f"horizontal along ({e[0]:.3f}, {e[1]:.3f}), the direction it moves "
            "most",
        )
    )

    fig = Figure(figsize=(9, 5))
    axes = fig.subplots(2, 2, sharex=True).ravel()
    for ax, (col, factor, name) in zip(
        axes,
        (
            ("theta", np.degrees(1.0), "θ (deg)"),
            ("xi", 1.0, "ξ"),
            ("phi1", np.degrees(1.0), "φ1 (deg)"),
            ("phi2", np.degrees(1.0), "φ2 (deg)"),
        ),
        strict=True,
    ):
        g = good["xi" if col in ("theta", "xi") else col]
        ax.plot(g.t, factor * (g[col] - np.interp(g.t, sim.t, sim[col])), ".", ms=3)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set(ylabel=f"Δ{name}")
    for ax in axes[2:]:
        ax.set(xlabel="t (s)")
    fig.tight_layout()
    out.append((fig, f"Residuals, measured − {label}, against time"))
    return out


@dataclass(frozen=True)
class ModelRun:
    """Parameters of one contact-model run (dimensionless, radians) and their file.

    ``c1``, ``c2`` are the angle offsets of fit (b): the model's φ plus them is the
    measured φ (the tracker zeroes each angle at its first frame, the model at contact).
    ``contact_xi`` is fit (b)'s first-contact threshold, which chose the rows it fitted
    (:func:`sedtrack.fits.contact_fits.first_contact`).
    """

    fixed: FixedContact
    beta0: float
    mu_f: float
    xi_L: float
    theta0: float
    c1: float
    c2: float
    contact_xi: float
    source: Path


#: The estimates of fit (b) a model run needs, as fits.json names them.
MODEL_ESTIMATES = ("beta0_deg", "mu_f", "xi_L", "theta0_deg", "c1_deg", "c2_deg")


def fitted_model(pair_path: Path, scales: PairScales) -> ModelRun:
    """Fit (b)'s parameters from the ``fits.json`` that ``sedtrack run`` wrote beside the
    pair table (its converged rotation fit and the [contact] and [rotations] settings it
    used, [contact] validated as :class:`sedtrack.fits.settings.ContactSettings`); λ, γ
    from ``scales``."""
    path = pair_path.parent / FITS_FILE
    why = (
        "--model runs the contact model with figure 14's fit (b): run `sedtrack run` "
        "with fit settings holding [contact] and [rotations] (sedtrack run --help)"
    )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        rot = data["fits"]["rotations"]
        settings = data["settings"]
        contact, contact_xi = settings["contact"], settings["rotations"]["contact_xi"]
    except FileNotFoundError:
        raise ValueError(f"{path}: no fit results; {why}") from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: no fit (b) settings and results in it ({err}); {why}") from None
    if rot.get("status") != "converged":
        raise ValueError(
            f"{path}: fit (b) is {rot.get('status')!r}, not converged: no "
            "parameters to run the model with"
        )
    try:
        est = {e["name"]: e["value"] for e in rot["estimates"]}
        values = [est[k] for k in MODEL_ESTIMATES]
    except (KeyError, TypeError) as err:
        raise ValueError(
            f"{path}: fit (b)'s estimates lack {err} (needed: {', '.join(MODEL_ESTIMATES)}); {why}"
        ) from None
    try:
        fixed = ContactSettings(**contact).fixed(scales.gamma, scales.lam)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path}: settings [contact]: {err}") from None
    beta0, mu_f, xi_L, theta0, c1, c2 = values
    rad = math.radians
    return ModelRun(fixed, rad(beta0), mu_f, xi_L, rad(theta0), rad(c1), rad(c2), contact_xi, path)


def contact_time(
    pair: pd.DataFrame, path: pd.DataFrame, time_scale_s: float, contact_xi: float
) -> float:
    """The lab time t_c of the model's contact, aligning the model with the track by θ.

    Fit (b) compares angles as functions of θ, not of time, so it fixes no clock.  The
    rows aligned are those fit (b) fitted (:func:`sedtrack.fits.contact_fits.first_contact`
    with its ``contact_xi``: from first contact on, not the approach, whose θ sweeps the
    same range before contact); each with θ inside the model's range gives
    t − T(θ)·a1/u1⁰ (T(θ) the model's time at that θ), and t_c is their median, robust
    to the rows held at θ0 before the motion starts and to outliers.  The time scale
    a1/u1⁰ is not fitted: a wrong viscosity shows as a trend in the θ(t) residuals.
    """
    th, T = path["theta"].to_numpy(), path["T"].to_numpy()
    if np.any(np.diff(th) < 0):
        raise ValueError(
            "the model's θ decreases during the contact: it cannot be aligned with the track by θ"
        )
    _, good = first_contact(pair, contact_xi)
    good = good[(good["theta"] >= th[0]) & (good["theta"] <= th[-1])]
    if good.empty:
        raise ValueError(
            f"no measured row in contact (fit (b)'s rows) has θ in the model's "
            f"range [{math.degrees(th[0]):.4g}°, {math.degrees(th[-1]):.4g}°]"
        )
    T_at = np.interp(good["theta"].to_numpy(), th, T)
    return float(np.median(good["t"].to_numpy() - T_at * time_scale_s))


def plane_direction(rows: pd.DataFrame) -> tuple[np.ndarray, str]:
    """The unit horizontal direction of r2 − r1 and how it was found: the mean over the
    rows with both horizontal components (a row without y, DEPTH, has none), else +x
    (no top view: the side view's plane)."""
    d = rows[["x2", "y2"]].to_numpy() - rows[["x1", "y1"]].to_numpy()
    d = d[np.all(np.isfinite(d), axis=1)]
    if len(d) == 0:
        return np.array([1.0, 0.0]), "along +x (no row with y: the side view's plane)"
    d_h = d.mean(axis=0)
    if np.hypot(*d_h) == 0:
        raise ValueError(
            "the measured r2 − r1 has no mean horizontal direction during the "
            "modelled contact: cannot place the plane of motion"
        )
    return d_h / np.hypot(*d_h), f"through the mean horizontal r2 − r1 of {len(d)} rows"


def model_reference(run: ModelRun, scales: PairScales, pair: pd.DataFrame) -> Reference:
    """The contact model (paper §2, :func:`sedtrack.model.contact.simulate.simulate`) as a pair
    table.

    From contact at θ0 to θ = 90°, on the lab clock t = t_c + T·a1/u1⁰ (u1⁰ from
    experiment.toml's viscosity, eq. 2.6; t_c aligned by θ, :func:`contact_time`), so
    θ(t) here tests that time scale.  The line of centres lies in the vertical plane
    through the measured mean horizontal direction of r2 − r1 over the contact
    (:func:`plane_direction`); φ1, φ2 carry the fit's offsets c1, c2.  Lengths are
    relative: sphere 2 sits at the origin.
    """
    b = fold_beta0(run.beta0, run.fixed.phi_L)
    path = simulate(run.fixed.params(run.mu_f, run.xi_L), run.theta0, b).path
    path = path.drop_duplicates("T", keep="last")  # a transition's instant appears twice
    t_c = contact_time(pair, path, scales.time_scale_s, run.contact_xi)
    t = t_c + scales.to_seconds(path["T"].to_numpy())
    during = pair[usable(pair, "xi") & (pair["t"] >= t_c) & (pair["t"] <= t[-1])]
    if during.empty:
        raise ValueError(
            "no usable measured row during the modelled contact: cannot place the plane of motion"
        )
    e, plane = plane_direction(during)
    theta, xi = path["theta"].to_numpy(), path["xi"].to_numpy()
    gap = scales.to_gap_m(xi)
    dist = scales.radius1_m + scales.radius2_m + gap
    d = np.column_stack(
        [dist * np.sin(theta) * e[0], dist * np.sin(theta) * e[1], -dist * np.cos(theta)]
    )  # r2 − r1, θ = atan2(d·e, −d_z)
    zero = np.zeros(len(t))
    table = PAIR.validate(
        pd.DataFrame(
            {
                "t": t,
                "x1": -d[:, 0],
                "y1": -d[:, 1],
                "z1": -d[:, 2],
                "x2": zero,
                "y2": zero,
                "z2": zero,
                "theta": theta,
                "gap": gap,
                "xi": xi,
                "phi1": path["phi1"].to_numpy() + run.c1,
                "phi2": path["phi2"].to_numpy() + run.c2,
                "quality": np.zeros(len(t), dtype=np.int64),
            }
        )
    )
    deg = math.degrees
    note = (
        f"the contact model with fit (b)'s parameters from {run.source}: β0 = "
        f"{deg(b):.4g}°, μf = {run.mu_f:.4g}, ξL = {run.xi_L:.4g}, θ0 = "
        f"{deg(run.theta0):.4g}° (measured), ξS = {run.fixed.xi_S:g}, ΦL = "
        f"{deg(run.fixed.phi_L):g}°, γ = {run.fixed.gamma:.4g}, λ = {run.fixed.lam:.4g}, "
        f"closure {run.fixed.closure!r}; contact at t_c = {t_c:.4g} s (aligned by θ on "
        f"fit (b)'s rows, contact_xi = {run.contact_xi:g}), a1/u1⁰ = "
        f"{scales.time_scale_s:.4g} s (not fitted); the plane of motion {plane}"
    )
    return Reference("contact model", table, run.source, note)


def write_compare_report(
    path: str | os.PathLike, inputs: Inputs, time_offset_s: float = 0.0, force: bool = False
) -> dict[str, pd.DataFrame]:
    """Compare, write the HTML report to ``path`` (atomically); return the residual table
    of each reference, by label.

    ``time_offset_s`` shifts the simulation (the model is anchored at the measured
    contact: an offset without a simulation is refused, :func:`check_request`).  An
    existing ``path`` is an error unless ``force`` (then it is replaced).
    """
    path = Path(path)
    check_request(
        path, force, any(r.label == "simulation" for r in inputs.references), time_offset_s
    )
    joined = []
    for ref in inputs.references:
        shift = time_offset_s if ref.label == "simulation" else 0.0
        pair, table = overlap(inputs.pair, ref.table, shift, ref.label)
        joined.append((ref, pair, table, shift))
    labels = " and ".join(ref.label for ref in inputs.references)
    rep = Report(f"{inputs.name}: experiment against {labels}")
    out = {}
    for ref, pair, table, shift in joined:
        stats = residual_table(pair, table)
        out[ref.label] = stats
        rep.section(f"Against the {ref.label}")
        rep.text(
            f"Measured {inputs.shown} ({len(inputs.pair)} rows) against {ref.note}"
            f"{f', shifted by {shift:g} s' if shift else ''}, interpolated at the "
            f"measured instants: {len(pair)} measured rows lie in its interval, "
            f"{len(inputs.pair) - len(pair)} outside it (not compared); rows whose "
            "quality flags spoil a quantity are left out of it."
        )
        rep.table(
            stats,
            f"Measured − {ref.label}: bias (mean), RMS, largest absolute value; "
            f"for {RELATIVE} the length of the 3D residual vector",
        )
        for w in _warnings(inputs.pair, pair):
            rep.warning(w)
        for fig, caption in figures(pair, table, inputs.radius_m, ref.label):
            rep.figure(fig, caption)
    rep.provenance(
        {
            inputs.shown: file_digest(inputs.pair_path),
            **{str(ref.source): file_digest(ref.source) for ref in inputs.references},
        },
        {"time offset of the simulation (s)": time_offset_s, "a1 (m)": inputs.radius_m},
    )
    rep.write(path)
    return out


def check_request(path: Path, force: bool, simulation: bool, time_offset_s: float) -> None:
    """Refuse, before anything is computed, a report that would replace ``path`` without
    ``force``, and a time offset with no simulation to shift (``simulation`` False)."""
    if path.exists() and not force:
        raise ValueError(f"{path} exists: give another path with -o, or --force to replace it")
    if time_offset_s and not simulation:
        raise ValueError(
            f"--time-offset {time_offset_s:g}: shifts a simulation (SIM) only; "
            "the model's clock is aligned with the track by θ"
        )


def _warnings(measured: pd.DataFrame, pair: pd.DataFrame) -> list[str]:
    out = []
    if unused := int((~usable(pair, "xi")).sum()):
        out.append(
            f"{unused} of {len(pair)} compared rows carry flags that spoil the centres "
            "(θ, ξ, the gap and r1 − r2 leave them out)"
        )
    if flat := no_3d_rows(pair):
        out.append(
            f"{flat} of {len(pair)} compared rows have no y (no top view: DEPTH) and "
            f"are left out of {RELATIVE}"
        )
    if len(pair) < len(measured):
        out.append(
            f"{len(measured) - len(pair)} measured rows lie outside the compared "
            "interval and are not compared"
        )
    return out
