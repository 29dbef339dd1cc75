"""Whether a camera's tracks are measurements, and what the folder's report must say.

* :func:`check_clip`: the decoded video against ``experiment.toml`` (resolution after
  the container's rotation, frame rate): a mismatch is a failure naming both values;
* :func:`require_spheres`: a sphere found (a usable row)
  in fewer than :data:`MOST` of a view's frames is a failure, as is a view that found
  no sphere at all (for the side view and a single view, every sphere must be found in
  most frames; a top view may lose the sphere hidden under the other);
* :func:`timing_note`: frame times that are not regular (a phone's variable frame
  rate) are said, with their range;
* :func:`radius_note`: a fitted radius off the hint blames ``experiment.toml`` only
  when the fits are steady (the detection is then not the cause).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sedtrack.files.failures import ExperimentFailure
from sedtrack.files.quality import Quality
from sedtrack.tracking.video import Clip

#: A sphere usable in fewer than this fraction of a view's frames was not tracked.
MOST = 0.5
#: Rows that are no position: no disc, hidden, a failed fit.
UNUSABLE = int(Quality.MISSING | Quality.OCCLUDED | Quality.FIT)
#: The declared frame rate may differ from the container's by this fraction (29.97
#: written as 30 is 0.1 % off; the times come from the container anyway).
RATE_TOLERANCE = 0.01
#: Frame intervals spread by more than this fraction of their median are irregular.
IRREGULAR = 0.1
#: A radius that varies by less than this fraction (robust SD over the usable rows) is a
#: steady fit: its departure from the hint is then the hint's, not the detection's.
STEADY = 0.02


def check_clip(clip: Clip, camera: str, file, resolution, frame_rate_hz) -> None:
    """Raise :class:`ExperimentFailure` ('file') when the decoded video contradicts
    experiment.toml's ``resolution`` (width, height) or ``frame_rate_hz`` (None: not
    stated)."""
    where = f"cameras.{camera} ({file})"
    if resolution is not None and tuple(resolution) != tuple(clip.size):
        raise ExperimentFailure(
            "file",
            f"experiment.toml says resolution = [{resolution[0]}, {resolution[1]}] px but "
            f"the video decodes as {clip.size[0]} x {clip.size[1]} px (width x height, "
            "after the container's rotation): correct resolution in experiment.toml, or "
            "the file",
            where,
        )
    if frame_rate_hz is not None and clip.fps > 0:
        if abs(clip.fps / frame_rate_hz - 1.0) > RATE_TOLERANCE:
            raise ExperimentFailure(
                "file",
                f"experiment.toml says frame_rate_hz = {frame_rate_hz:g} but the container "
                f"says {clip.fps:g} frames/s (allowed difference {RATE_TOLERANCE:.0%})",
                where,
            )


def usable(tracks: pd.DataFrame) -> np.ndarray:
    """Rows with a position: finite centre, none of :data:`UNUSABLE`."""
    return np.isfinite(tracks.x_px.to_numpy()) & ((tracks.quality.to_numpy() & UNUSABLE) == 0)


def require_spheres(tracks: pd.DataFrame, camera: str, every: bool, key: str = "sphere") -> dict:
    """Each sphere's (``key``'s) fraction of the view's frames with a usable row
    (:func:`usable`); raise ExperimentFailure
    ('detection') when no sphere was found, or, with ``every``, when one was found in
    fewer than :data:`MOST` of the frames."""
    frames = tracks.frame.nunique()
    ok = tracks[usable(tracks)]
    fractions = {int(k): 0.0 for k in tracks[key].unique()}
    for k, g in ok.groupby(key):
        fractions[int(k)] = float(g.frame.nunique() / max(frames, 1))
    if not len(ok):
        reasons = tracks.get("reason", pd.Series(dtype=object))
        common = reasons[reasons.astype(str) != ""].value_counts()
        why = f"; most often: {common.index[0]}" if len(common) else ""
        raise ExperimentFailure(
            "detection", f"no sphere found in any of the {frames} frames{why}", f"{camera} view"
        )
    if every:
        lost = {k: f for k, f in fractions.items() if f < MOST}
        if lost:
            k, f = min(lost.items(), key=lambda kv: kv[1])
            raise ExperimentFailure(
                "detection",
                f"sphere {k} found in {f:.0%} of the {frames} frames (fewer than "
                f"{MOST:.0%}): not tracked",
                f"{camera} view",
            )
    return fractions


def timing_note(tracks: pd.DataFrame, camera: str) -> str | None:
    """A note when the frame times are not regular, else None."""
    t = np.unique(tracks.t.to_numpy())
    if len(t) < 3:
        return None
    dt = np.diff(t)
    med = float(np.median(dt))
    if med <= 0 or (dt.max() - dt.min()) <= IRREGULAR * med:
        return None
    return (
        f"{camera} view: frame intervals range from {dt.min() * 1e3:.1f} to "
        f"{dt.max() * 1e3:.1f} ms (median {med * 1e3:.1f} ms): a variable frame rate; every "
        "position is at its frame's own time from the container"
    )


def radius_note(check: dict, tracks: pd.DataFrame, camera: str) -> str:
    """The warning for a radius check that failed (:func:`run._radius_check`)."""
    good = tracks[usable(tracks)]
    r = good.r_px.to_numpy()
    spread = 1.4826 * np.median(np.abs(r - np.median(r))) / np.median(r) if len(r) else np.inf
    fitted, hint = check["fitted_px"], check["hint_px"]
    if np.isfinite(fitted) and spread < STEADY:
        # the fitted radius is steady (within STEADY): the file's radius or scale is off
        return (
            f"{camera} view: radius hint {hint:.2f} px (radius_m × scale) but fitted "
            f"{fitted:.2f} px: check experiment.toml"
        )
    return (
        f"{camera} view: the fitted radius ({fitted:.2f} px, varying by {spread:.0%}) is off "
        f"the {hint:.2f} px that radius_m x scale_px_per_m gives: the detection may have "
        "followed something else than the spheres in some frames"
    )
