"""Tracking's image centres → spheres' centres in the world, with their 1σ.

The tracks table (:data:`sedtrack.files.schema.TRACKS`) holds each sphere's fitted image
centre per camera and frame.  Through the calibrated cameras
(:mod:`sedtrack.calibration.camera`), each side row is paired with the top view's image
centre of the same sphere at the same instant (both on the experiment's clock: each
camera's ``time_offset_s`` and tracking's fitted top offset added; interpolated linearly
between the two top rows around it, at most :data:`MAX_GAP` top frames apart), and the
two rays give the centre by least squares
(:func:`sedtrack.calibration.spheres.triangulate`), its covariance from the centre fits'
standard errors (the tracks' ``x_sigma_px``, ``y_sigma_px``; ``pixel_sigma`` where a row
has none) and the calibration's.  A side row without a top partner is placed where
its ray meets the plane through the world origin square to the side camera's nominal
axis (y = 0), as the hand scale does; its y is NaN.

The image centre of a sphere is the image of its centre only to first order (perspective
and refraction shift it by about (a/Z)² of its distance from the axis: ~1 µm at a = 3 mm,
Z = 0.25 m, 8 mm off axis); :func:`sedtrack.calibration.spheres.sphere_from_rim` is exact
where rim points are at hand.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.spheres import triangulate
from sedtrack.files.calibration import read_cameras
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import read_experiment
from sedtrack.files.io import write_csv
from sedtrack.files.names import POSITIONS_TABLE, TRACK_SUMMARY, TRACKS_TABLE
from sedtrack.files.schema import PAIR, POSITIONS

#: A top centre is interpolated between two top rows at most this many top frame periods
#: apart (one missing row is bridged).
MAX_GAP = 2.5


@dataclass(frozen=True)
class Located:
    """One sphere's centres through the cameras, per side row (module doc): experiment
    time ``t`` (n,), centres ``x`` (n, 3) and covariances ``cov`` (n, 3, 3) (m, m²),
    ``g`` = ∂x/∂θ (n, 3, m) over the calibration's uncertain parameters (NaN where the
    centre is not from two views), ``views`` (n,) and the side rows' ``quality``."""

    t: np.ndarray
    x: np.ndarray
    cov: np.ndarray
    g: np.ndarray
    views: np.ndarray
    quality: np.ndarray


def locate(tracks, cameras, pixel_sigma, time_offsets_s=None):
    """({sphere: :class:`Located`}, C_θ): every sphere's centres (module doc), the
    calibration's covariance C_θ over the θ of every ``g``."""
    offsets = {"side": 0.0, "top": 0.0} | dict(time_offsets_s or {})
    if "side" not in cameras:
        raise ValueError("positions: the calibration has no side camera")
    pair_cams = [cameras["side"], cameras["top"]] if "top" in cameras else None
    side = tracks[tracks.camera == "side"].sort_values(["sphere", "t"])
    top = tracks[tracks.camera == "top"]
    out, c_theta = {}, None
    for sphere, s in side.groupby("sphere"):
        x = np.full((len(s), 3), np.nan)
        cov = np.full((len(s), 3, 3), np.nan)
        g = None
        ts, cs, rs = (s[k].to_numpy() for k in ("t", "x_px", "y_px"))
        ts = ts + offsets["side"]
        both = np.zeros(len(s), bool)
        tp = top[(top.sphere == sphere) & np.isfinite(top.x_px) & np.isfinite(top.y_px)]
        if pair_cams is not None and len(tp) > 1:
            tp = tp.sort_values("t")
            t_top = tp.t.to_numpy() + offsets["top"]
            ct, rt = (np.interp(ts, t_top, tp[k].to_numpy()) for k in ("x_px", "y_px"))
            k = np.clip(np.searchsorted(t_top, ts), 1, len(t_top) - 1)
            bracket = t_top[k] - t_top[k - 1]
            both = (
                (ts >= t_top[0])
                & (ts <= t_top[-1])
                & (bracket <= MAX_GAP * np.median(np.diff(t_top)))
            )
            both &= np.isfinite(cs) & np.isfinite(rs)
        if both.any():
            cols = np.array([cs[both], ct[both]])
            rows = np.array([rs[both], rt[both]])
            sigma = np.broadcast_to(pixel_sigma, len(s))[both]
            if {"x_sigma_px", "y_sigma_px"} <= set(tracks.columns):  # the rows' own σ
                own = [s[c].to_numpy()[both] for c in ("x_sigma_px", "y_sigma_px")]
                own += [
                    np.interp(ts[both], t_top, tp[c].to_numpy())
                    for c in ("x_sigma_px", "y_sigma_px")
                ]
                own = np.array(own)  # side col, row, top col, row: (4, n)
                sigma = np.where(np.isfinite(own), own, sigma)
            x[both], cov[both], g_both, c_theta = triangulate(pair_cams, cols, rows, sigma)
            g = np.full((len(s), 3, g_both.shape[-1]), np.nan)
            g[both] = g_both
        one = ~both & np.isfinite(cs)
        if one.any():
            cam = cameras["side"]
            px, pz = cam.world(cs[one], rs[one])
            c2 = cam.world_covariance(cs[one], rs[one])
            x[one] = np.column_stack([px, np.full(one.sum(), np.nan), pz])
            sub = np.full((one.sum(), 3, 3), np.nan)
            sub[:, 0, 0], sub[:, 2, 2], sub[:, 0, 2], sub[:, 2, 0] = (
                c2[:, 0, 0],
                c2[:, 1, 1],
                c2[:, 0, 1],
                c2[:, 1, 0],
            )
            cov[one] = sub
        views = np.where(both, 2, np.where(one, 1, 0))
        g = np.full((len(s), 3, 0), np.nan) if g is None else g
        out[int(sphere)] = Located(ts, x, cov, g, views, s.quality.to_numpy())
    return out, c_theta


def positions(
    tracks: pd.DataFrame,
    cameras: dict[str, Camera],
    pixel_sigma,
    time_offsets_s: dict[str, float] | None = None,
) -> pd.DataFrame:
    """The positions table (:data:`sedtrack.files.schema.POSITIONS`, module doc).

    ``pixel_sigma``: the 1σ of an image centre's coordinates (px), a number or one per
    side row in the order of the side rows sorted by sphere and time: the fallback where
    the tracks carry no ``x_sigma_px``, ``y_sigma_px`` (the edge fit's standard errors),
    or a row's are NaN; where they do, each centre's coordinates take their own (the
    top's interpolated as its centre is): the fit's noise alone, not its model's bias.
    ``time_offsets_s``: per camera, what to add to its tracks' ``t`` for the experiment's
    time (experiment.toml's ``time_offset_s``, and for the top view tracking's fitted
    offset too); the table's ``t_s`` is the side's experiment time, as in the pair table.
    """
    return positions_table(locate(tracks, cameras, pixel_sigma, time_offsets_s)[0])


def positions_table(located) -> pd.DataFrame:
    """The positions table (:func:`positions`) of :func:`locate`'s ``located``."""
    out = []
    for sphere, loc in located.items():
        sig = np.sqrt(np.diagonal(loc.cov, axis1=1, axis2=2))
        out.append(
            pd.DataFrame(
                {
                    "t_s": loc.t,
                    "sphere": sphere,
                    "x_m": loc.x[:, 0],
                    "y_m": loc.x[:, 1],
                    "z_m": loc.x[:, 2],
                    "x_sigma_m": sig[:, 0],
                    "y_sigma_m": sig[:, 1],
                    "z_sigma_m": sig[:, 2],
                    "views": loc.views,
                    "quality": loc.quality,
                }
            )
        )
    table = pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=POSITIONS.names)
    return POSITIONS.validate(table)


def calibrated_pair(pair, located, c_theta, radii) -> pd.DataFrame:
    """The pair table ``pair`` (:data:`sedtrack.files.schema.PAIR`) with its centres, and
    the geometry derived from them (theta, gap, xi; as :mod:`sedtrack.tracking.fuse`
    defines them), from the calibrated cameras (:func:`locate`'s ``located`` and
    ``c_theta``), and the 1σ columns ``x1_sigma`` … ``z2_sigma`` and ``gap_sigma`` (m).

    A row is calibrated where both spheres have a centre from both views at its instant;
    elsewhere its centres, theta, gap, xi and σ's are NaN (its DEPTH flag, set by tracking
    for a row without both top centres, says why).  The gap's σ keeps the calibration's
    correlation between the two centres (G1 C_θ G2ᵀ): a scale error moves both.
    ``radii`` = (a1, a2) in metres.
    """
    t = pair.t.to_numpy()
    n = len(t)
    x = np.full((2, n, 3), np.nan)
    cov = np.full((2, n, 3, 3), np.nan)
    c_theta = np.zeros((0, 0)) if c_theta is None else c_theta
    g = np.full((2, n, 3, len(c_theta)), np.nan)
    for k, sphere in enumerate((1, 2)):
        loc = located.get(sphere)
        two = np.zeros(0, bool) if loc is None else loc.views == 2
        if not two.any():
            continue
        at = np.clip(np.searchsorted(loc.t[two], t), 0, two.sum() - 1)
        hit = np.abs(loc.t[two][at] - t) <= TIME_MATCH_S
        x[k, hit] = loc.x[two][at[hit]]
        cov[k, hit] = loc.cov[two][at[hit]]
        g[k, hit] = loc.g[two][at[hit]]
    d = x[1] - x[0]
    dist = np.linalg.norm(d, axis=1)
    u = d / dist[:, None]
    a = float(radii[0] + radii[1])
    cross = np.einsum("nim,mk,njk->nij", np.nan_to_num(g[0]), c_theta, np.nan_to_num(g[1]))
    c_d = cov[0] + cov[1] - cross - np.swapaxes(cross, 1, 2)
    gap = dist - a
    wide = np.hypot(d[:, 0], d[:, 1]) > 0.1 * a
    h = np.nanmedian(d[wide, :2], axis=0) if wide.any() else np.array([1.0, 0.0])
    h = h / np.hypot(*h)
    out = pair.copy()
    for k in (0, 1):
        sig = np.sqrt(np.diagonal(cov[k], axis1=1, axis2=2))
        for i, ax in enumerate("xyz"):
            out[f"{ax}{k + 1}"] = x[k, :, i]
            out[f"{ax}{k + 1}_sigma"] = sig[:, i]
    out["theta"] = np.arctan2(d[:, :2] @ h, -d[:, 2])
    out["gap"] = gap
    out["xi"] = 2 * gap / a
    out["gap_sigma"] = np.sqrt(np.einsum("ni,nij,nj->n", u, c_d, u))
    return PAIR.validate(out)


#: A pair row and a side row are the same instant when their times differ by at most this
#: (s): both are the side's time on the experiment's clock.
TIME_MATCH_S = 1e-6


#: Fallback 1σ of a fitted image centre per coordinate (px) for the centres' covariance,
#: where a tracks row carries no ``x_sigma_px``, ``y_sigma_px`` (a tracks file written
#: before tracking reported them, or a centre not from an edge fit): tracking's centres on
#: the rendered samples are within 0.03 px RMS where the images do not overlap deeply
#: (sedtrack.tracking.fuse, DEEP_OVERLAP); rounded up.
CENTRE_SIGMA_PX = 0.05


def _folder_cameras(folder, fitted_offset_s):
    """(the experiment, its calibrated cameras by name, each camera's time offset) of an
    experiment folder whose experiment.toml names a camera file (key ``calibration``);
    ``fitted_offset_s`` tracking's top clock offset (None or NaN: none)."""
    exp = read_experiment(folder)
    if exp.calibration is None:
        raise ValueError(f"{folder}: experiment.toml names no calibration")
    cams = {
        n: Camera.from_record(r) for n, r in read_cameras(Path(folder) / exp.calibration).items()
    }
    offsets = {c.name: float(c.time_offset_s) for c in exp.cameras}
    if "top" in offsets and fitted_offset_s is not None and np.isfinite(fitted_offset_s):
        offsets["top"] += float(fitted_offset_s)
    return exp, cams, offsets


def folder_positions(folder, tracks: pd.DataFrame, fitted_offset_s) -> pd.DataFrame:
    """The positions of an experiment folder's tracks through the camera file its
    experiment.toml names (key ``calibration``); ``fitted_offset_s`` tracking's top clock
    offset (``track.json``'s ``time_offset_s``; None or NaN: none)."""
    _, cams, offsets = _folder_cameras(folder, fitted_offset_s)
    return positions(tracks, cams, CENTRE_SIGMA_PX, offsets)


class FolderCalibration:
    """Tracking's pair hook (:func:`sedtrack.tracking.run.track_into`'s ``pair_hook``) for
    experiment folders, and the writer of their positions.csv (:meth:`write_positions`).

    The hook returns tracking's pair table calibrated (:func:`calibrated_pair`) when the
    folder's experiment.toml names a camera file with both cameras, else as it is (one
    calibrated view cannot triangulate).  It keeps the centres it located
    (:func:`locate`) for that folder, so that :meth:`write_positions` called next for the
    same folder writes them without locating them again; a folder the hook did not see
    (tracking skipped as current, one sphere so no pair table) is located from the
    ``tracks.csv`` and ``track.json`` tracking left.
    """

    def __init__(self):
        self._kept: tuple[Path, dict] | None = None

    def __call__(self, folder, tracks: pd.DataFrame, pair: pd.DataFrame, fitted_offset_s):
        """The pair table (class doc); ``fitted_offset_s`` tracking's top clock offset."""
        self._kept = None
        if read_experiment(folder).calibration is None:
            return pair
        exp, cams, offsets = _folder_cameras(folder, fitted_offset_s)
        located, c_theta = locate(tracks, cams, CENTRE_SIGMA_PX, offsets)
        self._kept = (Path(folder).resolve(), located)
        if "top" not in cams:
            return pair
        radii = {s.id: s.radius_m for s in exp.spheres}
        return calibrated_pair(pair, located, c_theta, (radii[1], radii[2]))

    def write_positions(self, folder, outdir, path=None):
        """Write ``outdir/positions.csv`` (or ``path``) when ``folder``'s experiment.toml
        names a calibration (class doc); return its path, else None."""
        kept, self._kept = self._kept, None
        if read_experiment(folder).calibration is None:
            return None
        outdir = Path(outdir)
        if kept is not None and kept[0] == Path(folder).resolve():
            table = positions_table(kept[1])
        else:
            summary = json.loads((outdir / TRACK_SUMMARY).read_text(encoding="utf-8"))
            table = folder_positions(
                folder, read_table(outdir / TRACKS_TABLE), summary.get("time_offset_s")
            )
        return write_csv(Path(path) if path is not None else outdir / POSITIONS_TABLE, table)
