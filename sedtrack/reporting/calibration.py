"""The report of one calibration: per camera its parameters with their 1σ, the residuals
of every corner as a map, the lens's distortion field, and the world axes drawn on the
view of the target in the vessel (``sedtrack calibrate`` writes it beside the camera file).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sedtrack.calibration import targets  # noqa: E402
from sedtrack.files import io  # noqa: E402
from sedtrack.files.calibration import CALIBRATION_TOML, read_calibration_setup  # noqa: E402
from sedtrack.reporting.html import Report  # noqa: E402

#: Length of the world axes drawn on the vessel view, in the target's pitches.
AXIS_PITCHES = 3
NAMES = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


def parameter_table(c) -> pd.DataFrame:
    """The intrinsics and distortion with their 1σ; terms the model holds at 0 left out."""
    intr = c.intrinsics
    values = [intr.K[0, 0], intr.K[1, 1], intr.K[0, 2], intr.K[1, 2], *intr.dist]
    rows = [
        (n, v, s)
        for n, v, s in zip(NAMES, values, intr.sigma, strict=True)
        if s > 0 or n in ("fx", "fy", "cx", "cy")
    ]
    return pd.DataFrame(rows, columns=["parameter", "value", "1σ"])


def _frame_axes(fig, ax, size, title):
    """Axes in image pixels, rows downwards, as the frame is seen."""
    w, h = size
    ax.set(xlim=(0, w), ylim=(h, 0), aspect="equal", xlabel="column (px)", ylabel="row (px)")
    ax.set_title(title)
    return fig


def residual_map(c):
    """Every corner's residual (image − reprojected) as an arrow at its place, ×200."""
    fig, ax = plt.subplots(figsize=(7, 5.2))
    w, h = c.intrinsics.image_size
    for det, res in zip(c.detections, c.intrinsics.residuals(c.detections), strict=True):
        p = det.image_points
        ax.quiver(
            p[:, 0],
            p[:, 1],
            res[:, 0],
            res[:, 1],
            np.hypot(*res.T),
            angles="xy",
            scale_units="xy",
            scale=1 / 200,
            cmap="viridis",
            width=0.002,
        )
    return _frame_axes(fig, ax, (w, h), f"residuals ×200 (RMS {c.intrinsics.rms_px:.3f} px)")


def distortion_field(c, n: int = 17):
    """Where the lens moves each point of an undistorted grid (px), arrows to scale."""
    import cv2

    intr = c.intrinsics
    w, h = intr.image_size
    cols, rows = np.meshgrid(np.linspace(0, w - 1, n), np.linspace(0, h - 1, n))
    ideal = np.column_stack([cols.ravel(), rows.ravel()])
    norm = (ideal - intr.K[[0, 1], [2, 2]]) / intr.K[[0, 1], [0, 1]]
    pts = np.column_stack([norm, np.ones(len(norm))])
    img, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), intr.K, intr.dist)
    move = img[:, 0, :] - ideal
    fig, ax = plt.subplots(figsize=(7, 5.2))
    ax.quiver(
        ideal[:, 0],
        ideal[:, 1],
        move[:, 0],
        move[:, 1],
        angles="xy",
        scale_units="xy",
        scale=1,
        width=0.002,
    )
    shift = np.hypot(*move.T).max()
    return _frame_axes(fig, ax, (w, h), f"distortion ({intr.model}): largest shift {shift:.1f} px")


def world_axes(c, image, length_m: float):
    """The vessel view with the world's x (red), y (green), z (blue) axes from the origin."""
    fig, ax = plt.subplots(figsize=(7, 5.2))
    ax.imshow(image, cmap="gray", vmin=0, vmax=255)
    ends = np.vstack([np.zeros(3), length_m * np.eye(3)])
    col, row = c.camera.project(ends)
    for k, colour in zip((1, 2, 3), ("red", "green", "blue"), strict=True):
        ax.plot([col[0], col[k]], [row[0], row[k]], color=colour, lw=2)
    ax.set(title=f"world axes, {length_m * 1e3:g} mm each (view RMS {c.world_rms_px:.3f} px)")
    return fig


def write_calibration_report(path: str | Path, folder: str | Path, done: dict) -> Path:
    """Write the report of ``done`` (camera name → :class:`sedtrack.calibration.folder.
    Calibrated`) for the calibration ``folder`` to ``path``; return the path."""
    folder = Path(folder)
    setup = read_calibration_setup(folder)
    rep = Report(f"Calibration: {folder.name}")
    for name, c in done.items():
        rep.section(f"Camera {name}")
        rep.text(
            f"{len(c.detections)} views, distortion model {c.intrinsics.model} (chosen by "
            f"BIC unless given), reprojection RMS {c.intrinsics.rms_px:.3f} px in air and "
            f"{c.world_rms_px:.3f} px in the vessel; camera centre "
            f"{np.array2string(c.camera.centre * 1e3, precision=3)} mm in the world."
        )
        for text in c.intrinsics.advice():
            rep.warning(text)
        rep.table(parameter_table(c), "Intrinsics (px) and distortion, with 1σ")
        for fig, caption in (
            (residual_map(c), "Residual of every corner of every view"),
            (distortion_field(c), "The lens's distortion field"),
        ):
            rep.figure(fig, caption)
            plt.close(fig)
        [(_, image)] = targets.read_images(folder, setup.camera(name).world)
        fig = world_axes(c, image, AXIS_PITCHES * setup.target.pitch_m)
        rep.figure(fig, "The world frame on the view of the target in the vessel")
        plt.close(fig)
    rep.provenance([folder / CALIBRATION_TOML])
    return io.write_text(Path(path), rep.html())
