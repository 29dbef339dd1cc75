"""One camera's video to its tracks table: locate, refine, link, measure markers.

The first frame, and any frame where refinement from the predicted circles fails, is
searched whole (:func:`~sedtrack.tracking.locate.locate`); otherwise each frame's
discs are re-fitted from the circles the tracks predict
(:func:`~sedtrack.tracking.locate.refine`), the fast path, shaded spheres with the
previous frame's shading vectors held and its blur re-fitted (held too where the
discs overlap, see :func:`~sedtrack.tracking.edgefit.fit_discs`).  Identities are kept by
:class:`~sedtrack.tracking.identity.Linker`, and after the last frame the heavy sphere
is named by :func:`~sedtrack.tracking.identity.heavy_first` (side view; the top view
takes its names from the side view in :mod:`~sedtrack.tracking.fuse`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import cv2
import numpy as np
import pandas as pd

from sedtrack.files.quality import Quality
from sedtrack.tracking import background as bgm
from sedtrack.tracking import detect, identity, registration, rotation
from sedtrack.tracking.background import ViewBackground
from sedtrack.tracking.locate import (
    MISSING_ROW,
    RADIUS_TOLERANCE,
    find_discs,
    hints,
    overlapping,
    refine_discs,
)
from sedtrack.tracking.video import Frame

#: A refined disc that moved more than this fraction of its radius from the prediction
#: (or failed) sends the frame back to a whole-frame search.
MAX_JUMP = 0.25


@dataclass(frozen=True)
class ViewSettings:
    """How to track one camera's frames.

    ``radius_px`` is the expected radius in column pixels, or a tuple of one per
    sphere when they differ (None: estimate it);
    ``n`` the number of spheres; ``marker`` the marker kind ("stripe", "dot" or None
    for no rotation); ``pixel_height`` the pixel height over width of a whole frame.
    A per-pixel background model is passed to :func:`track_view` as an array.
    """

    radius_px: float | tuple[float, ...] | None = None
    n: int = 2
    marker: str | None = "stripe"
    pixel_height: float = 1.0

    def __post_init__(self):
        hints(self.radius_px)  # each > 0
        if self.n < 1:
            raise ValueError(f"n: must be >= 1, got {self.n}")
        if self.marker not in (None, "stripe", "dot"):
            raise ValueError(f"marker: must be 'stripe', 'dot' or None, got {self.marker!r}")
        if not 0.1 <= self.pixel_height <= 10:
            raise ValueError(f"pixel_height: must be in [0.1, 10], got {self.pixel_height}")


class _Backgrounds:
    """The camera's background for each frame: a
    :class:`~sedtrack.tracking.background.ViewBackground` in the frame's rows (a field's
    for interlaced video), registered to the frame where the camera shakes; None when
    ``background`` is not one."""

    def __init__(self, background):
        self.model = background if isinstance(background, ViewBackground) else None
        self.registrars: dict[tuple[int, int], registration.Registrar] = {}

    def at(self, fr: Frame) -> ViewBackground | None:
        if self.model is None:
            return None
        view = self.model.rows(fr.parity, fr.row_step)
        if not view.per_pixel:
            return view
        if not view.register:
            gain = bgm.exposure(fr.image, view.level)
            return replace(view, level=view.level * gain) if gain != 1.0 else view
        key = (fr.parity, fr.row_step)
        if key not in self.registrars:
            self.registrars[key] = registration.Registrar(view.level)
        dx, dy = self.registrars[key].shift(fr.image)
        # what the moved background does not cover (its border) is no place for a sphere
        inside = registration.move(
            np.ones(view.level.shape, np.uint8) if view.region is None else view.region,
            -dx,
            -dy,
            0,
        )
        region = cv2.erode(inside, np.ones((5, 5), np.uint8))
        level = registration.move(view.level, -dx, -dy)
        return ViewBackground(
            level * bgm.exposure(fr.image, level),
            registration.move(view.noise, -dx, -dy),
            region,
            view.polarity,
            True,
        )


#: A shading held while the discs part by this fraction of a radius more is fitted afresh.
REFRESH = 0.25


def _depth(circles: np.ndarray, spacing: float) -> float:
    """How far (px) the images of the first two ``circles`` overlap (0: apart, or one)."""
    if len(circles) < 2:
        return 0.0
    p = np.asarray(circles, dtype=float)
    dist = math.hypot(p[0, 0] - p[1, 0], (p[0, 1] - p[1, 1]) * spacing)
    return max(p[0, 2] + p[1, 2] - dist, 0.0)


def _usable(rows: list[dict], circles: np.ndarray, bg: float) -> bool:
    """Refinement succeeded: converged, visible, near its prediction, as large and as
    contrasted as in the previous frame."""
    bad = int(Quality.FIT | Quality.OCCLUDED | Quality.MISSING)
    for row, c in zip(rows, circles, strict=True):
        jump = math.hypot(row["x"] - c[0], row["y"] - c[1])
        if row["quality"] & bad or not jump < MAX_JUMP * c[2]:
            return False
        if not abs(row["r"] - c[2]) <= RADIUS_TOLERANCE * c[2]:
            return False  # a sphere's image does not change size from frame to frame
        if abs(row["level"] - row["background"]) < 0.5 * abs(c[3] - bg):
            return False  # the fit slid off the sphere onto background
    return True


def track_view(
    frames: Iterable[Frame],
    settings: ViewSettings,
    camera: str = "side",
    background: np.ndarray | ViewBackground | None = None,
) -> pd.DataFrame:
    """Track the spheres through ``frames`` (from :func:`video.read_frames`).

    ``background`` is None (a constant level fitted around each blob), a per-pixel
    model of the whole frame (:func:`detect.median_background`), or the camera's
    :class:`~sedtrack.tracking.background.ViewBackground` (:func:`survey.survey`: a
    per-pixel level and noise, registered to each frame where the camera shakes, a
    region of interest and the spheres' polarity).

    Returns the tracks of one camera: ``frame, t, camera, track, x_px, y_px, r_px,
    angle, quality`` plus ``level, rim, rms, x_sigma_px, y_sigma_px`` and ``reason``
    (why a row is no measurement, "" when it is one), one row per frame and track, with
    ``y_px`` and ``y_sigma_px`` in whole-frame rows even for fields. ``angle`` is the
    marker's image angle (radians), unwrapped; ``track`` the linker's id, not yet a
    sphere number.
    """
    s = settings
    linker = identity.Linker(s.n)
    rows = []
    last = None  # (k, 4) circles of the previous frame, in this stream's rows
    held = None  # their shading vectors and blur, when fitted shaded
    lit_depth = 0.0  # how deep (px) the discs overlapped where that shading was fitted
    front = None  # which of them was in front, when fitted together and overlapping
    noise = bg_level = None
    shaded = None  # decided by the first whole-frame search that finds the spheres
    blur = None  # the camera's blur (px), from the last frame whose discs were fitted
    views = _Backgrounds(background)
    for fr in frames:
        h = s.pixel_height
        img = fr.image
        model = views.at(fr)
        bg = (
            model.level
            if model is not None
            else (background[fr.parity :: fr.row_step] if background is not None else None)
        )
        if noise is None:
            noise = (
                float(np.median(model.noise))
                if model is not None and model.per_pixel
                else detect.levels(img, bg).noise
            )
        dets = None
        if last is not None:
            predicted = np.column_stack([linker.predict(fr.index), last[:, 2]])
            predicted[:, 1] = (predicted[:, 1] - fr.parity) / fr.row_step
        else:
            predicted = linker.last_seen(fr.parity, fr.row_step)
        # against a per-pixel background every frame is searched, its candidates scored
        # by the prediction (locate.find_discs); else the last discs are re-fitted
        refit = last is not None and not (model is not None and model.per_pixel)
        if refit:  # the linker works in whole-frame rows, the fit in this image's
            pred = linker.predict(fr.index)
            pred[:, 1] = (pred[:, 1] - fr.parity) / fr.row_step
            circles = np.column_stack([pred, last[:, 2:4]])
            if held is not None and _depth(circles, h * fr.row_step) < lit_depth - REFRESH * min(
                circles[:, 2]
            ):
                # a shading fitted where the discs overlapped is biased by the disc behind
                # (pair_camcorder's top view: 0.1-0.3 px in x); each disc's shading is
                # fitted afresh as they part
                held = None
            dets = refine_discs(
                img,
                circles,
                s.radius_px,
                bg,
                h,
                fr.row_step,
                noise,
                bg_level,
                near=linker.moving(),
                shaded=bool(shaded),
                held=held,
                front=front,
                blur=blur or 0.0,
            )
            if not _usable(dets, circles, bg_level):
                dets = None
        if dets is None:
            dets = find_discs(
                img, s.radius_px, s.n, bg, h, fr.row_step, shaded, blur, model, predicted
            )
            if shaded is None and all(np.isfinite(d["x"]) for d in dets):
                shaded = any(d["shade"] is not None for d in dets)
        ids, ambiguous = linker.assign(
            fr.index, [d | {"y": d["y"] * fr.row_step + fr.parity} for d in dets]
        )
        known = sorted((i, d) for i, d in zip(ids, dets, strict=True) if i >= 0)
        ok = len(known) == s.n and all(np.isfinite(d["x"]) and d["r"] > 0 for _, d in known)
        last = np.array([[d["x"], d["y"], d["r"], d["level"]] for _, d in known]) if ok else None
        # fitted together and overlapping, they keep their depth order (locate._fit_blob);
        # apart, the order fitted is only the default, and the next frame tries both
        front = (
            np.array([d["front"] for _, d in known])
            if ok
            and len(known) == 2
            and len({d["blob"] for _, d in known}) == 1
            and overlapping(last, h * fr.row_step)
            else None
        )
        # a shaded fit's light and blur carry over to the next frame's re-fit
        fresh = held is None or any(
            d["shade"] is not None and not np.array_equal(d["shade"], v)
            for (_, d), v in zip(known, held[0], strict=False)
        )
        if ok and fresh:
            lit_depth = _depth(last, h * fr.row_step)
        held = (
            (
                np.array([d["shade"] for _, d in known]),
                float(np.mean([d["blur"] for _, d in known])),
            )
            if ok and all(d["shade"] is not None for _, d in known)
            else None
        )
        bg_level = known[0][1]["background"] if ok else None
        if ok and not any(np.isnan(d["blur"]) for _, d in known):
            blur = float(np.mean([d["blur"] for _, d in known]))
        claimed = {int(t): d for t, d in zip(ids, dets, strict=True) if t >= 0}
        hidden = [
            d for t, d in zip(ids, dets, strict=True) if t < 0 and not np.isfinite(d["x"])
        ]  # occluded or missing discs
        for tid in range(s.n):
            row = claimed.get(tid) or (hidden.pop(0) if hidden else dict(MISSING_ROW))
            q = identity.flag_ambiguous(int(row["quality"]), ambiguous)
            if not np.isfinite(row["x"]) and not q & int(Quality.OCCLUDED):
                q |= int(Quality.MISSING)
            ang = np.nan
            if s.marker and np.isfinite(row["x"]):
                hide = [
                    (o["x"], o["y"], o["r"])
                    for o in dets
                    if o["blob"] == row["blob"] and o["front"] and not row["front"]
                ]
                ang = rotation.marker_angle(
                    img,
                    row["x"],
                    row["y"],
                    row["r"],
                    row["level"],
                    s.marker,
                    noise,
                    hide,
                    h * fr.row_step,
                    row["shade"],
                )
                if not np.isfinite(ang):
                    q |= int(Quality.MARKER)
            rows.append(
                (
                    fr.index,
                    fr.t,
                    camera,
                    tid,
                    row["x"],
                    row["y"] * fr.row_step + fr.parity,
                    row["r"],
                    ang,
                    q,
                    row["level"],
                    row["rim"],
                    row["rms"],
                    row["x_sigma"],
                    row["y_sigma"] * fr.row_step,
                    row.get("reason", ""),
                )
            )
    out = pd.DataFrame(
        rows,
        columns=[
            "frame",
            "t",
            "camera",
            "track",
            "x_px",
            "y_px",
            "r_px",
            "angle",
            "quality",
            "level",
            "rim",
            "rms",
            "x_sigma_px",
            "y_sigma_px",
            "reason",
        ],
    )
    if out.empty:
        return out
    for _, g in out.groupby("track"):
        out.loc[g.index, "angle"] = rotation.unwrap_angles(g.angle.to_numpy(), s.marker or "stripe")
    if views.model is not None and views.model.per_pixel:
        out = _off_size(out)
    return out.sort_values(["frame", "track"]).reset_index(drop=True)


#: Against a per-pixel background, a row whose radius is off its track's median by more
#: than this fraction is something else the search found (a hand, a cable's end, a
#: reflection), not the sphere: a sphere's image does not change size so.
OFF_SIZE = 0.3


def _off_size(out: pd.DataFrame) -> pd.DataFrame:
    """Rows of a sphere of the wrong size made MISSING, with the reason (:data:`OFF_SIZE`)."""
    bad = int(Quality.MISSING | Quality.FIT | Quality.OCCLUDED)
    for _, g in out.groupby("track"):
        good = g[np.isfinite(g.r_px) & ((g.quality & bad) == 0)]
        if len(good) < 3:
            continue
        med = float(np.median(good.r_px))
        off = good.index[np.abs(good.r_px / med - 1.0) > OFF_SIZE]
        out.loc[off, "reason"] = [
            f"detection: radius {r:.2f} px, the track's median {med:.2f} px" for r in out.r_px[off]
        ]
        out.loc[off, ["x_px", "y_px", "r_px"]] = np.nan
        out.loc[off, "quality"] = out.quality[off] | int(Quality.MISSING)
    return out
