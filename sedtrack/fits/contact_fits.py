"""Fits (b) and (c) as ``sedtrack run`` makes them: what each takes from the tracked tables.

- Fit (b), figure 14, in each pair folder's step (:func:`rotation_fit`):
  :func:`sedtrack.fits.rotations.fit_rotations` on the tracked φ1, φ2 against θ, with ξS,
  ΦL and the closure from the settings (:mod:`sedtrack.fits.settings`) and γ, λ from
  experiment.toml.  The contact angle θ0 is measured on the track, not typed:
  :func:`first_contact`.
- θ at inversion of an inverted pair (:func:`theta_at_inversion`), which the
  inverted-pair step puts into its summary beside its ξ0 estimates (eq. (3.2) and the
  whole-track fits).
- Fit (c), figure 15, in the batch step (:func:`separation_fit`): the inverted-pair
  members' ξ0 (of ``SeparationSettings.estimator``) binned by their θ at inversion
  (:func:`sedtrack.fits.theta_bins.points_by_theta`), fitted by
  :func:`sedtrack.fits.separations.fit_separations` through the (5.1) distributions.
  With too few runs or bins it says how many it has and needs.

Angles are degrees in every record a person reads
(:func:`sedtrack.fits.records.fit_record`), radians in the fits; the figures are drawn
by :mod:`sedtrack.reporting.fit_figures`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from sedtrack.files.quality import describe, usable
from sedtrack.fits import theta_bins
from sedtrack.fits.engine import FitResult, FitSettings
from sedtrack.fits.settings import ContactSettings, RotationSettings, SeparationSettings

#: θ at inversion is the median θ of this many last usable rows at or before t0.
INVERSION_ROWS = 5
#: Summary key of an inverted pair's θ at inversion (degrees).
THETA_INVERSION = "theta at inversion (deg)"
#: Summary key of why it could not be measured.
THETA_INVERSION_STATUS = "theta at inversion status"
#: Summary key of the camera scale's stated 1σ (a fraction; absent or 0: not stated).
SCALE_SIGMA = "scale sigma (frac)"
#: θ grid of the model band in figure 15's plot (points).
BAND_POINTS = 24


# ----------------------------------------------------------------------------- fit (b)


def first_contact(pair: pd.DataFrame, contact_xi: float) -> tuple[float, pd.DataFrame]:
    """θ0 (rad) and the rows fit (b) uses, from a pair table (schema.PAIR).

    First contact is the first row, in time, whose θ, ξ, φ1, φ2 are usable
    (:func:`sedtrack.reporting.pair.usable`) and finite and whose ξ ≤ ``contact_xi``: the
    first frame in contact, so the measured θ0 is late by at most one frame's rotation
    of the line of centres.  The rows fitted are the usable ones from that instant
    until θ first reaches 90°, sorted by θ (the fit's abscissa; noise may swap
    neighbours), those below θ0 and repeated θ dropped.
    """
    cols = ["theta", "xi", "phi1", "phi2"]
    ok = usable(pair, "phi1") & np.isfinite(pair[cols].to_numpy(dtype=float)).all(axis=1)
    good = pair[ok].sort_values("t", kind="stable")
    if good.empty:
        flags = describe(int(np.bitwise_or.reduce(pair["quality"].to_numpy(), initial=0)))
        raise ValueError(
            f"none of the {len(pair)} rows has usable θ, ξ, φ1 and φ2 (flags "
            f"seen: {flags or 'none'})"
        )
    touching = (good["xi"] <= contact_xi).to_numpy()
    if not touching.any():
        raise ValueError(
            f"no usable row with xi <= contact_xi = {contact_xi:g} (smallest "
            f"usable xi: {good['xi'].min():.4g}): the track shows no contact"
        )
    start = int(np.argmax(touching))
    theta0 = float(good["theta"].iloc[start])
    after = good.iloc[start:]
    past = (after["theta"] >= math.pi / 2).to_numpy()
    if past.any():
        after = after.iloc[: int(np.argmax(past))]
    rows = after[after["theta"] >= theta0].sort_values("theta", kind="stable")
    return theta0, rows.drop_duplicates("theta")


def theta0_uncertainty(before: pd.DataFrame, rows: pd.DataFrame, theta0: float) -> float:
    """1σ of a first-contact angle θ0 (rad) read as the θ of the first row in contact.

    Two parts, in quadrature: contact began after the last of the rows ``before`` it in
    time, anywhere in the turn Δθ of the line of centres since (uniform: Δθ/√12; 0 when
    none is usable or the pair had not turned, as when it rested before contact); and
    θ's own tracking noise, from the fitted ``rows`` (the robust SD of their second
    differences over √6: white noise on a smooth θ)."""
    ordered = before.sort_values("t", kind="stable")
    theta = ordered["theta"].to_numpy(dtype=float)
    ok = np.asarray(usable(ordered, "theta")) & np.isfinite(theta)
    step = max(theta0 - theta[ok][-1], 0.0) if ok.any() else 0.0
    th = rows.sort_values("t", kind="stable")["theta"].to_numpy(dtype=float)
    second = np.diff(th[np.isfinite(th)], 2)
    noise = (
        float(np.median(np.abs(second - np.median(second)))) / 0.6745 / math.sqrt(6.0)
        if second.size >= 8
        else 0.0
    )
    return float(math.hypot(step / math.sqrt(12.0), noise))


def rotation_fit(
    pair: pd.DataFrame, contact: ContactSettings, rot: RotationSettings, lam: float, gamma: float
) -> tuple[FitResult, float, pd.DataFrame]:
    """Fit (b) on a pair table: the result, the measured θ0 (rad) and the rows fitted.

    Calls :func:`sedtrack.fits.rotations.fit_rotations` with θ0 fixed at the measured
    first contact (:func:`first_contact`; its uncertainty, :func:`theta0_uncertainty`,
    and the settings' angle scales (``angle_scale_sigmas``) are the systematic parts of the
    intervals) and the settings' noise, starts and number of β0 starts; raises
    ValueError with the reason when the track cannot be fitted.
    """
    from sedtrack.fits.rotations import fit_rotations

    theta0, rows = first_contact(pair, rot.contact_xi)
    before = pair[pair["t"] < rows["t"].min()] if len(rows) else pair.iloc[:0]
    res = fit_rotations(
        rows["theta"].to_numpy(),
        rows["phi1"].to_numpy(),
        rows["phi2"].to_numpy(),
        math.radians(rot.sigma_deg),
        contact.fixed(gamma, lam),
        theta0=theta0,
        mu_f=rot.mu_f_start,
        xi_L=rot.xi_L_start,
        beta0_starts=rot.beta0_starts,
        profiled=rot.profile,
        errors=rot.errors,
        angle_scale_sigma=rot.angle_scale_sigmas,
        theta0_sigma=theta0_uncertainty(before, rows, theta0),
    )
    note = (
        f"theta0 = {math.degrees(theta0):.4g}° measured (fixed): the θ of the first usable "
        f"row with xi <= {rot.contact_xi:g}; {len(rows)} rows from there to 90° fitted"
    )
    return replace(res, notes=res.notes + (note,)), theta0, rows


# ----------------------------------------------------------------------- θ at inversion


def theta_at_inversion(table: pd.DataFrame, t0: float) -> float:
    """θ (rad, in [0, π/2]) of an inverted pair when the vessel was turned, from its table.

    The median θ of the last :data:`INVERSION_ROWS` rows at or before ``t0`` whose θ is
    usable (no :data:`sedtrack.fits.theta_bins.XI_UNUSABLE` flag) and finite, as the acute
    angle between the line of centres and the vertical (figure 15's abscissa).  The
    median is robust to one bad row; over a few frames the line of centres turns by far
    less than a θ bin.  Each row is folded to the acute angle before the median, so
    with an even number of rows the two middle ones are the same branch (θ near ±π,
    the table's atan2 branch cut, folds to near 0).  The acute angle needs no sphere
    identities: while the pair rolls the heavy sphere is above the light one (θ ≤ 90°),
    and a track whose identities are swapped reads θ − 180° (tracking names the heavy
    sphere as the one that descends faster in the image, which fails when the cameras
    turn with the vessel and the fall runs upwards in their frame, as in the
    ``inverted_theta*`` samples: :mod:`sedtrack.scenes.motion`); the sign (which side of the
    vertical) is a mirror image, the same contact.  A pair straight above or below reads 0.  Raises
    ValueError when the track has no such row (recording began after the inversion).
    """
    th = table["theta"].to_numpy(dtype=float)
    ok = usable(table, "theta") & np.isfinite(th) & (table["t"].to_numpy() <= t0)
    before = table[ok].sort_values("t", kind="stable")
    if before.empty:
        raise ValueError(
            f"no usable row at or before the inversion instant t0 = {t0:g} s: "
            "the track does not show the pair before the inversion"
        )
    folded = np.abs(
        np.remainder(before["theta"].to_numpy()[-INVERSION_ROWS:] + math.pi, 2 * math.pi) - math.pi
    )  # |θ| in [0, π]
    return float(np.median(np.minimum(folded, math.pi - folded)))


# ----------------------------------------------------------------------------- fit (c)


def inversion_points(members: Sequence, estimator: str) -> tuple[pd.DataFrame, list[str]]:
    """(name, theta_deg, xi, lam, gamma) of each inverted-pair member usable by fit (c),
    and why each other inverted-pair member was left out.

    ``members`` are :class:`sedtrack.pipeline.batch.MemberResult`; ``xi`` is the summary's
    ``"xi0 <estimator>"`` (``paper``: eq. 3.2; ``exact``: the whole-track fit),
    ``sigma_xi`` its 1σ and ``scale_sigma`` the run's camera-scale uncertainty (0 when
    not stated).
    """
    rows, left_out = [], []
    for m in members:
        if m.kind != "inverted-pair":
            continue
        s = m.summary
        theta, xi = s.get(THETA_INVERSION), s.get(f"xi0 {estimator}")
        if not m.ok:
            why = f"failed: {m.reason}"
        elif not isinstance(theta, float | int):
            why = f"no θ at inversion ({s.get(THETA_INVERSION_STATUS, 'not measured')})"
        elif not 0 < theta <= 90:
            why = (
                f"θ at inversion {theta:.4g}°: the pair was not rolled before the "
                "inversion (straight above or below)"
            )
        elif not (isinstance(xi, float | int) and math.isfinite(xi) and xi > 0):
            why = f"no ξ0 from the {estimator!r} estimator"
        else:
            sigma = next(
                (v for k, v in s.items() if k.startswith(f"xi0 {estimator} sigma")), np.nan
            )
            rows.append(
                {
                    "name": m.name,
                    "theta_deg": float(theta),
                    "xi": float(xi),
                    "sigma_xi": float(sigma) if sigma is not None else np.nan,
                    "scale_sigma": float(s.get(SCALE_SIGMA) or 0.0),
                    "lam": s.get("lambda"),
                    "gamma": s.get("gamma"),
                }
            )
            continue
        left_out.append(f"{m.name}: {why}")
    cols = ["name", "theta_deg", "xi", "sigma_xi", "scale_sigma", "lam", "gamma"]
    return pd.DataFrame(rows, columns=cols), left_out


def _one_pair(points: pd.DataFrame) -> tuple[float, float]:
    """The λ, γ every member shares; ValueError when they differ or are unknown."""
    if points[["lam", "gamma"]].isna().to_numpy().any():
        raise ValueError(
            "λ or γ unknown for some runs (experiment.toml needs both spheres' radii and densities)"
        )
    lam, gamma = points["lam"].to_numpy(float), points["gamma"].to_numpy(float)
    if np.ptp(lam) > 1e-9 * lam.max() or np.ptp(gamma) > 1e-9 * np.abs(gamma).max():
        raise ValueError(
            f"the runs have different spheres (λ {lam.min():g}…{lam.max():g}, "
            f"γ {gamma.min():g}…{gamma.max():g}): fit (c) fits one pair"
        )
    return float(lam[0]), float(gamma[0])


@dataclass(frozen=True)
class SeparationOutcome:
    """Fit (c)'s inputs and result: the binned points, the fit (or why not) and warnings."""

    points: pd.DataFrame
    binned: pd.DataFrame | None
    result: FitResult | str
    warnings: tuple[str, ...]
    model: object | None = None  # the SeparationModel fitted, for the band
    values: Mapping[str, float] | None = None


def separation_fit(
    points: pd.DataFrame, contact: ContactSettings, sep: SeparationSettings
) -> SeparationOutcome:
    """Fit (c) on the inverted-pair points of :func:`inversion_points`.

    The points are binned by θ (:func:`sedtrack.fits.theta_bins.points_by_theta`, edges
    every ``sep.bin_width_deg``); runs, then bins, below the ensemble's first contact
    angle are left out (no first contact of eq. (5.1) precedes them), saying so.  The
    runs kept must share one pair of spheres (λ, γ).  Too few usable
    bins (≥ 2 runs and a spread each) for the free parameters is a reason, naming how
    many runs and bins it has and needs, not a fit.
    """
    from sedtrack.fits.separations import SeparationModel, fit_separations, measured_bins
    from sedtrack.model.encounter.ensemble import theta0_nodes

    need = len(sep.free) + 1
    first = math.degrees(float(theta0_nodes(sep.n_theta0)[0]))
    early = points["theta_deg"] < first
    warnings = [
        f"{r.name}: θ at inversion {r.theta_deg:.4g}° lies below the ensemble's first "
        f"contact angle {first:.3g}° (n_theta0 = {sep.n_theta0}): left out"
        for r in points[early].itertuples()
    ]
    points = points[~early].reset_index(drop=True)
    if points.empty:
        return SeparationOutcome(
            points,
            None,
            "no inverted-pair run with a θ at inversion "
            f"in ({first:.3g}°, 90°] and a ξ0: it needs runs in at least "
            f"{need} θ bins, two or more per bin",
            tuple(warnings),
        )
    try:
        lam, gamma = _one_pair(points)
    except ValueError as err:
        return SeparationOutcome(points, None, str(err), tuple(warnings))
    outside = theta_bins.outside_edges(points["theta_deg"], sep.edges_deg)
    if outside.any():
        warnings.append(
            f"{int(outside.sum())} run(s) with θ at inversion outside the bin "
            f"edges {sep.edges_deg[0]:g}°…{sep.edges_deg[-1]:g}°, left out: "
            f"{', '.join(points['name'][outside])}"
        )
    binned = theta_bins.points_by_theta(points, sep.edges_deg)
    below = binned["theta_mid"] < first
    if below.any():
        warnings.append(
            f"{int(below.sum())} θ bins below {first:.3g}°, the ensemble's first "
            f"contact angle (n_theta0 = {sep.n_theta0}), left out"
        )
    kept = binned[~below].reset_index(drop=True)
    usable_bins = len(measured_bins(kept)[0]) if len(kept) else 0
    if usable_bins < need:
        return SeparationOutcome(
            points,
            binned,
            (
                f"{len(points)} inverted-pair runs give {usable_bins} usable θ bin(s) (≥ 2 runs "
                f"and a spread each; {len(binned)} reached); {len(sep.free)} free "
                f"parameters ({', '.join(sep.free)}) need at least {need}"
            ),
            tuple(warnings),
        )
    model = SeparationModel(
        gamma=gamma, lam=lam, closure=contact.closure, n_theta0=sep.n_theta0, n_beta0=sep.n_beta0
    )
    values = {"xi_L": sep.xi_L, "xi_S": contact.xi_S, "mu_f": sep.mu_f, "phi_L": contact.phi_L}
    sig = theta_bins.points_by_theta(points.assign(xi=points["sigma_xi"]), sep.edges_deg)
    kept = kept.merge(
        sig[["theta_mid", "mean_xi"]].rename(columns={"mean_xi": "sigma_xi"}), on="theta_mid"
    )
    eps = float(points["scale_sigma"].max()) if len(points) else 0.0
    try:
        res = fit_separations(
            kept,
            model,
            values,
            free=sep.free,
            settings=FitSettings(scale_covar=False),
            spread=sep.spread,
            scale_sigma=eps,
        )
    except (ValueError, ArithmeticError, RuntimeError) as err:  # the bins or the model
        return SeparationOutcome(points, binned, str(err), tuple(warnings))
    fitted = {k: res[k].value for k in values}
    return SeparationOutcome(points, binned, res, tuple(warnings), model, fitted)
