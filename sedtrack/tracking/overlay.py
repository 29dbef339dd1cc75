"""An annotated copy of a camera's video: what was measured, drawn on what was seen.

Each sphere's fitted circle (green when its row is clean or only CONTACT, orange when
otherwise flagged, red at the last good place when its position is NaN), its number
(1 heavy, 2 light), its marker's direction, and the names of the flags set, frame by
frame.  For interlaced
video the first field's measurements are drawn on each frame.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sedtrack.files.io import atomic_path
from sedtrack.files.quality import Quality, describe
from sedtrack.tracking.video import read_frames

SHIFT = 4  # sub-pixel drawing: coordinates in 1/16 px


def _pt(x, y):
    return int(round(x * (1 << SHIFT))), int(round(y * (1 << SHIFT)))


def write_overlay(
    video, tracks: pd.DataFrame, out: str | Path, fps: float, fields: str | None = None
) -> Path:
    """Write ``out`` (an .mp4 in mp4v, or any suffix OpenCV writes) from ``video``."""
    out = Path(out)
    by_frame = {f: g for f, g in tracks.groupby("frame")}
    step = 2 if fields else 1
    writer = None
    last = {}
    with atomic_path(out) as tmp:
        try:
            for fr in read_frames(video, fps, None):
                img = cv2.cvtColor(fr.image, cv2.COLOR_GRAY2BGR)
                if writer is None:
                    writer = cv2.VideoWriter(
                        str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), fps, (img.shape[1], img.shape[0])
                    )
                g = by_frame.get(fr.index * step)
                for _, row in g.iterrows() if g is not None else ():
                    _draw(img, row, last)
                writer.write(img)
        finally:
            if writer is not None:
                writer.release()
    return out


def _draw(img, row, last):
    sphere = int(row.get("sphere", row.get("track", 0)))
    # only a valid row is drawn where it is: finite centre and radius > 0
    ok = bool(np.isfinite([row.x_px, row.y_px, row.r_px]).all() and row.r_px > 0)
    if ok:
        last[sphere] = (row.x_px, row.y_px, row.r_px)
    if sphere not in last:
        return
    x, y, r = last[sphere]
    clean = not int(row.quality) & ~int(Quality.CONTACT)  # touching is measured well
    colour = (0, 0, 255) if not ok else ((0, 200, 0) if clean else (0, 160, 255))
    cv2.circle(img, _pt(x, y), int(round(r * (1 << SHIFT))), colour, 1, cv2.LINE_AA, SHIFT)
    cv2.putText(
        img,
        str(sphere),
        (int(x) - 4, int(y) + 4),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.4,
        colour,
        1,
        cv2.LINE_AA,
    )
    if ok and np.isfinite(row.angle):
        c, s = np.cos(row.angle), np.sin(row.angle)
        cv2.line(
            img,
            _pt(x - 0.8 * r * c, y - 0.8 * r * s),
            _pt(x + 0.8 * r * c, y + 0.8 * r * s),
            colour,
            1,
            cv2.LINE_AA,
            SHIFT,
        )
    if row.quality:
        cv2.putText(
            img,
            describe(int(row.quality)),
            (int(x - r), int(y + r) + 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            colour,
            1,
            cv2.LINE_AA,
        )
