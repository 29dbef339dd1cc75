"""Tracking's image centres → spheres' centres in the world, with their 1σ.

The tracks table (:data:`sedtrack.files.schema.TRACKS`) holds each sphere's fitted image
centre per camera and frame.  Through the calibrated cameras
(:mod:`sedtrack.calibration.camera`), each side row is paired with the top view's image
centre of the same sphere at the same instant (both on the experiment's clock: each
camera's ``time_offset_s`` and tracking's fitted top offset added; interpolated linearly
between the two top rows around it, at most :data:`MAX_GAP` top frames apart), and the
two rays give the centre by least squares
(:func:`sedtrack.calibration.spheres.triangulate`), its covariance from the centre fits'
``pixel_sigma`` and the calibration's.  A side row without a top partner is placed where
its ray meets the plane through the world origin square to the side camera's nominal
axis (y = 0), as the hand scale does; its y is NaN.

The image centre of a sphere is the image of its centre only to first order (perspective
and refraction shift it by about (a/Z)² of its distance from the axis: ~1 µm at a = 3 mm,
Z = 0.25 m, 8 mm off axis); :func:`sedtrack.calibration.spheres.sphere_from_rim` is exact
where rim points are at hand.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.spheres import triangulate
from sedtrack.files.schema import POSITIONS

#: A top centre is interpolated between two top rows at most this many top frame periods
#: apart (one missing row is bridged).
MAX_GAP = 2.5


def positions(
    tracks: pd.DataFrame,
    cameras: dict[str, Camera],
    pixel_sigma: float,
    time_offsets_s: dict[str, float] | None = None,
) -> pd.DataFrame:
    """The positions table (:data:`sedtrack.files.schema.POSITIONS`, module doc).

    ``time_offsets_s``: per camera, what to add to its tracks' ``t`` for the experiment's
    time (experiment.toml's ``time_offset_s``, and for the top view tracking's fitted
    offset too); the table's ``t_s`` is the side's experiment time, as in the pair table.
    """
    offsets = {"side": 0.0, "top": 0.0} | dict(time_offsets_s or {})
    if "side" not in cameras:
        raise ValueError("positions: the calibration has no side camera")
    side = tracks[tracks.camera == "side"].sort_values(["sphere", "t"])
    top = tracks[tracks.camera == "top"]
    out = []
    for sphere, s in side.groupby("sphere"):
        x = np.full((len(s), 3), np.nan)
        cov = np.full((len(s), 3, 3), np.nan)
        ts, cs, rs = (s[k].to_numpy() for k in ("t", "x_px", "y_px"))
        ts = ts + offsets["side"]
        both = np.zeros(len(s), bool)
        tp = top[(top.sphere == sphere) & np.isfinite(top.x_px) & np.isfinite(top.y_px)]
        if "top" in cameras and len(tp) > 1:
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
            x[both], cov[both] = triangulate(
                [cameras["side"], cameras["top"]], cols, rows, pixel_sigma
            )
        one = ~both & np.isfinite(s.x_px.to_numpy())
        if one.any():
            cam = cameras["side"]
            px, pz = cam.world(s.x_px.to_numpy()[one], s.y_px.to_numpy()[one])
            c2 = cam.world_covariance(s.x_px.to_numpy()[one], s.y_px.to_numpy()[one])
            x[one] = np.column_stack([px, np.full(one.sum(), np.nan), pz])
            sub = np.full((one.sum(), 3, 3), np.nan)
            sub[:, 0, 0], sub[:, 2, 2], sub[:, 0, 2], sub[:, 2, 0] = (
                c2[:, 0, 0],
                c2[:, 1, 1],
                c2[:, 0, 1],
                c2[:, 1, 0],
            )
            cov[one] = sub
        sig = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
        out.append(
            pd.DataFrame(
                {
                    "t_s": ts,
                    "sphere": int(sphere),
                    "x_m": x[:, 0],
                    "y_m": x[:, 1],
                    "z_m": x[:, 2],
                    "x_sigma_m": sig[:, 0],
                    "y_sigma_m": sig[:, 1],
                    "z_sigma_m": sig[:, 2],
                    "views": np.where(both, 2, np.where(one, 1, 0)),
                    "quality": s.quality.to_numpy(),
                }
            )
        )
    table = pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=POSITIONS.names)
    return POSITIONS.validate(table)


#: 1σ of a fitted image centre per coordinate (px) taken for the centres' covariance:
#: tracking's centres on the rendered samples are within 0.03 px RMS where the images do
#: not overlap deeply (sedtrack.tracking.fuse, DEEP_OVERLAP); rounded up, as tracking does
#: not yet report a per-row σ.
CENTRE_SIGMA_PX = 0.05


def folder_positions(folder, tracks: pd.DataFrame, fitted_offset_s) -> pd.DataFrame:
    """The positions of an experiment folder's tracks through the camera file its
    experiment.toml names (key ``calibration``); ``fitted_offset_s`` tracking's top clock
    offset (``track.json``'s ``time_offset_s``; None or NaN: none)."""
    from pathlib import Path

    from sedtrack.files.calibration import read_cameras
    from sedtrack.files.experiment import read_experiment

    exp = read_experiment(folder)
    if exp.calibration is None:
        raise ValueError(f"{folder}: experiment.toml names no calibration")
    cams = {
        n: Camera.from_record(r) for n, r in read_cameras(Path(folder) / exp.calibration).items()
    }
    offsets = {c.name: float(c.time_offset_s) for c in exp.cameras}
    if "top" in offsets and fitted_offset_s is not None and np.isfinite(fitted_offset_s):
        offsets["top"] += float(fitted_offset_s)
    return positions(tracks, cams, CENTRE_SIGMA_PX, offsets)


def write_folder_positions(folder, outdir, path=None):
    """Write ``outdir/positions.csv`` (or ``path``) from tracking's ``tracks.csv`` and
    ``track.json`` in ``outdir`` when ``folder``'s experiment.toml names a calibration;
    return its path, else None."""
    import json
    from pathlib import Path

    from sedtrack.files.columns import read_table
    from sedtrack.files.experiment import read_experiment
    from sedtrack.files.io import write_csv
    from sedtrack.files.names import POSITIONS_TABLE, TRACK_SUMMARY, TRACKS_TABLE

    if read_experiment(folder).calibration is None:
        return None
    outdir = Path(outdir)
    summary = json.loads((outdir / TRACK_SUMMARY).read_text(encoding="utf-8"))
    table = folder_positions(
        folder, read_table(outdir / TRACKS_TABLE), summary.get("time_offset_s")
    )
    return write_csv(Path(path) if path is not None else outdir / POSITIONS_TABLE, table)
