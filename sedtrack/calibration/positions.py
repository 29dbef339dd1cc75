"""Tracking's image centres → spheres' centres in the world, with their 1σ.

The tracks table (:data:`sedtrack.files.schema.TRACKS`) holds each sphere's fitted image
centre per camera and frame.  Through the calibrated cameras
(:mod:`sedtrack.calibration.camera`), the side view's rows are paired with the top view's
of the same sphere at the same instant (the top clock's offset ``time_offset_s`` from
``track.json`` added; the nearest top row within half a top frame), and each pair of
rays gives the centre by least squares (:func:`sedtrack.calibration.spheres.triangulate`),
its covariance from the centre fits' ``pixel_sigma`` and the calibration's.  A side row
without a top partner is placed where its ray meets the plane through the world origin
square to the side camera's nominal axis (y = 0), as the hand scale does; its y is NaN.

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


def positions(
    tracks: pd.DataFrame,
    cameras: dict[str, Camera],
    pixel_sigma: float,
    time_offset_s: float = 0.0,
) -> pd.DataFrame:
    """The positions table (:data:`sedtrack.files.schema.POSITIONS`, module doc)."""
    if "side" not in cameras:
        raise ValueError("positions: the calibration has no side camera")
    side = tracks[tracks.camera == "side"].sort_values(["sphere", "t"])
    top = tracks[tracks.camera == "top"]
    out = []
    for sphere, s in side.groupby("sphere"):
        x = np.full((len(s), 3), np.nan)
        cov = np.full((len(s), 3, 3), np.nan)
        partner = np.full(len(s), -1)
        tp = top[top.sphere == sphere].sort_values("t")
        if "top" in cameras and len(tp):
            t_top = tp.t.to_numpy() + (0.0 if not np.isfinite(time_offset_s) else time_offset_s)
            half = 0.5 * np.median(np.diff(t_top)) if len(t_top) > 1 else np.inf
            k = np.clip(np.searchsorted(t_top, s.t.to_numpy()), 0, len(t_top) - 1)
            k = np.where(
                np.abs(t_top[np.maximum(k - 1, 0)] - s.t.to_numpy())
                < np.abs(t_top[k] - s.t.to_numpy()),
                np.maximum(k - 1, 0),
                k,
            )
            partner = np.where(np.abs(t_top[k] - s.t.to_numpy()) <= half, k, -1)
        both = partner >= 0
        both &= np.isfinite(s.x_px.to_numpy()) & np.isfinite(s.y_px.to_numpy())
        if both.any():
            tpk = tp.iloc[partner[both]]
            cols = np.array([s.x_px.to_numpy()[both], tpk.x_px.to_numpy()])
            rows = np.array([s.y_px.to_numpy()[both], tpk.y_px.to_numpy()])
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
                    "t_s": s.t.to_numpy(),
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


def folder_positions(folder, calibration: str, tracks: pd.DataFrame, time_offset_s) -> pd.DataFrame:
    """The positions of an experiment folder's tracks through the camera file
    ``calibration`` (experiment.toml's key, relative to ``folder``)."""
    from pathlib import Path

    from sedtrack.files.calibration import read_cameras

    path = Path(folder) / calibration
    cams = {name: Camera.from_record(r) for name, r in read_cameras(path).items()}
    offset = 0.0 if time_offset_s is None else float(time_offset_s)
    return positions(tracks, cams, CENTRE_SIGMA_PX, offset)
