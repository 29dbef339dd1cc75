"""The truth of data_samples/pair_camcorder joined to its top-view tracks.

truth.csv holds both spheres' positions at every frame's true instant and
truth_frames.csv the true instant of every frame in the file (dropped frames: -1), so
a top-view row is compared at the instant it was taken, not at its container time.
Used by tests/tracking/test_camcorder_sample.py and tests/benchmarks/tracking_report.py.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.files.columns import read_table

SAMPLE = Path(__file__).resolve().parents[2] / "data_samples" / "pair_camcorder"
#: The top camera of the sample's experiment.toml: width, height, px/m, centre x (m).
TOP_W, TOP_H, TOP_SCALE, TOP_X0 = 256, 192, 6000.0, -3.2e-3
#: experiment.toml's time_offset_s of the top camera.
TOP_OFFSET_S = 0.02


def top_truth(tracks: pd.DataFrame) -> pd.DataFrame:
    """Top rows of ``tracks`` with ``t_true`` and both spheres' true pixels
    (``col1, row1, col2, row2``)."""
    truth = read_table(SAMPLE / "truth.csv").drop_duplicates("t").sort_values("t")
    frames = read_table(SAMPLE / "truth_frames.csv")
    frames = frames[(frames.camera == "top") & (frames.frame >= 0)]
    top = tracks[tracks.camera == "top"].merge(
        frames[["frame", "t"]], on="frame", suffixes=("", "_true")
    )
    # truth.csv holds every frame's instant; mkv/mp4 times are ms-rounded: nearest row
    i = np.abs(truth.t.to_numpy()[None, :] - top.t_true.to_numpy()[:, None]).argmin(axis=1)
    at = truth.iloc[i].reset_index(drop=True)
    for k in (1, 2):
        top[f"col{k}"] = (at[f"x{k}"].to_numpy() - TOP_X0) * TOP_SCALE + (TOP_W - 1) / 2
        top[f"row{k}"] = -at[f"y{k}"].to_numpy() * TOP_SCALE + (TOP_H - 1) / 2
    return top


def true_offset(top: pd.DataFrame) -> float:
    """The top clock's true offset beyond experiment.toml's, from :func:`top_truth`'s
    rows: the median over frames of true instant minus container time minus the file's
    offset (a dropped frame, which constant-rate timestamps hide, shifts the frames after
    it by one period)."""
    return float(np.median(top.t_true - top.t - TOP_OFFSET_S))


def misnamed(top: pd.DataFrame) -> pd.Series:
    """Located top rows named the sphere they are further from (booleans)."""
    d1 = np.hypot(top.x_px - top.col1, top.y_px - top.row1)
    d2 = np.hypot(top.x_px - top.col2, top.y_px - top.row2)
    return np.isfinite(top.x_px) & np.where(top.sphere == 1, d1 >= d2, d2 >= d1)
