"""Track one experiment folder: both cameras, the fusion, the tables, the overlay.

Outputs go to ``<folder>/sedtrack/`` or ``OUT/<folder name>/`` (docs/architecture.md,
"Folders"): ``tracks.csv`` (schema.TRACKS plus ``level, rim, rms, x_sigma_px,
y_sigma_px, reason``), ``pair.csv`` (schema.PAIR, for two spheres), ``track.json`` (time
offset, identities, radius check, flag counts, each view's background and share of
frames with each sphere, notes) and, on request, ``overlay_<camera>.mp4``. Every file is
written atomically, under the output folder's lock and through its manifest
(:mod:`sedtrack.files.outputs`), and a stamp (``track.stamp``) of the inputs, settings
and outputs lets a rerun skip a current folder.

Each camera is surveyed first (:mod:`~sedtrack.tracking.survey`: its background, shake,
polarity, colour channels) and its decoded size and frame rate checked against
``experiment.toml``; a view whose spheres were not found in most frames, or a video
that contradicts the file, fails the folder
(:class:`~sedtrack.files.failures.ExperimentFailure`, :mod:`~sedtrack.tracking.outcome`).
Kind ``single`` is tracked in pixels: one sphere, any camera, no pair table.
"""

from __future__ import annotations

import json
from dataclasses import replace
from itertools import combinations, permutations
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.files import io, outputs
from sedtrack.files.columns import to_disk
from sedtrack.files.experiment import read_experiment
from sedtrack.files.failures import ExperimentFailure
from sedtrack.files.names import (
    EXPERIMENT_FILE,
    PAIR_TABLE,
    TRACK_STAMP,
    TRACK_SUMMARY,
    TRACKS_TABLE,
    overlay_video,
)
from sedtrack.files.progress import iterate
from sedtrack.files.quality import Quality, describe
from sedtrack.files.schema import TRACKS
from sedtrack.tracking import identity
from sedtrack.tracking.experiment import (
    TrackedCamera,
    TrackingSetup,
    read_setup,
    with_background,
)
from sedtrack.tracking.fuse import (
    MAX_AZIMUTH_SPREAD_DEG,
    View,
    azimuth_spread_deg,
    pair_table,
    scale_from_radius,
)
from sedtrack.tracking.locate import RADIUS_TOLERANCE
from sedtrack.tracking.outcome import check_clip, radius_note, require_spheres, timing_note
from sedtrack.tracking.overlay import write_overlay
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.survey import Survey, survey
from sedtrack.tracking.video import frame_count, read_frames


def _settings(setup: TrackingSetup, cam: TrackedCamera, aspect: float = 1.0) -> ViewSettings:
    """How to track ``cam``: the radius hints where the radii and the scale are known,
    the marker (side view, kinds with markers), the pixel height times the sphere
    image's ``aspect`` (width over height: the ellipse fitted as a circle in rows
    scaled by it)."""
    kinds = [k for s in sorted(setup.markers) for k in setup.markers[s]]
    radii = _hints(setup, cam)
    # markers turn about the plane's normal, seen face-on by the side camera only
    marker = kinds[0] if kinds and cam.name == "side" else None
    return ViewSettings(
        radius_px=tuple(sorted(set(radii.values()))) or None,
        n=setup.n_spheres,
        marker=marker,
        pixel_height=cam.pixel_height * aspect,
    )


def _hints(setup: TrackingSetup, cam: TrackedCamera) -> dict[int, float]:
    """Each sphere's radius in ``cam``'s column pixels (radius_m x scale), where known."""
    if cam.scale_px_per_m is None:
        return {}
    return {k: a * cam.scale_px_per_m[0] for k, a in sorted(setup.radii_m.items())}


def track_camera(
    cam: TrackedCamera, setup: TrackingSetup, progress: bool | None
) -> tuple[pd.DataFrame, Survey, ViewSettings]:
    """Survey, then track one camera, showing progress through its frames
    (:func:`sedtrack.files.progress.iterate`; ``None``: inside an outer display): its
    tracks, the survey and the settings used."""
    opts = cam.options
    base = _settings(setup, cam)
    found = survey(
        cam.file,
        base.n,
        base.radius_px,
        background=opts.background if opts else "auto",
        registration_mode=opts.registration if opts else "auto",
        polarity=opts.polarity if opts else "measured",
        channels=opts.channels if opts else "auto",
        region=cam.region,
        pixel_height=cam.pixel_height,
        fps=cam.frame_rate_hz,
        aspect=(None if opts and opts.fit_image_aspect else (opts.image_aspect if opts else 1.0)),
    )
    check_clip(found.clip, cam.name, cam.file, cam.resolution, cam.frame_rate_hz)
    settings = _settings(setup, cam, found.aspect)
    total = (found.clip.count or frame_count(cam.file)) * (2 if cam.field_order else 1)
    frames = read_frames(cam.file, cam.frame_rate_hz, cam.field_order, weights=found.weights)
    bar = iterate(
        frames,
        total or None,
        f"{cam.file.parent.name}/{cam.name}",
        "frame",
        show=progress is not False,
        nested=progress is None,
    )
    with np.errstate(all="ignore"):  # every row's numbers are checked (locate.problem)
        tracks = track_view(bar, settings, cam.name, found.background)
    return tracks, found, settings


def _radius_check(tracks: pd.DataFrame, expected: dict[int, float]) -> dict:
    """Each sphere's median fitted radius against its own hint (``expected``, px).

    ``spheres`` holds one check per sphere; a sphere the view never located (the one
    hidden behind the other in the top view of a vertical pair: DEPTH rows) has
    ``seen`` False and is no evidence about the hint.  ``hint_px``, ``fitted_px`` are
    those of the seen sphere furthest from its hint; ``ok`` is whether every seen
    sphere is within RADIUS_TOLERANCE of its own (False when none was seen)."""
    checks = {}
    for k, hint in expected.items():
        r = tracks.r_px[tracks.sphere == k]
        fitted = float(np.nanmedian(r)) if np.isfinite(r).any() else np.nan
        ok = bool(np.isfinite(fitted) and abs(fitted / hint - 1) <= RADIUS_TOLERANCE)
        checks[str(k)] = {
            "hint_px": hint,
            "fitted_px": fitted,
            "ok": ok,
            "seen": bool(np.isfinite(fitted)),
        }
    seen = [c for c in checks.values() if c["seen"]]
    if not seen:
        return {
            "hint_px": next(iter(checks.values()))["hint_px"],
            "fitted_px": np.nan,
            "ok": False,
            "spheres": checks,
        }
    worst = max(seen, key=lambda c: abs(c["fitted_px"] / c["hint_px"] - 1))
    return {
        "hint_px": worst["hint_px"],
        "fitted_px": worst["fitted_px"],
        "ok": all(c["ok"] for c in seen),
        "spheres": checks,
    }


def track_into(
    folder: str | Path,
    dest: str | Path,
    overlay: bool = False,
    progress: bool | None = False,
    scale_from_radius: bool = False,
    allow_outside: bool = False,
    setup: TrackingSetup | None = None,
    pair_hook=None,
    background: str | None = None,
) -> dict:
    """Track an experiment folder into the folder ``dest`` (no stamp, no lock); returns the
    summary written to ``track.json``, with its ``warnings`` (:func:`radius_warnings`).

    With ``scale_from_radius`` each camera's scale is calibrated from the fitted radii and
    the known ones instead of read from the file (the pixel aspect, column over row scale,
    is kept).  Camera files outside ``folder`` are refused unless ``allow_outside``;
    ``setup`` is the folder's :func:`read_setup` when the caller has read it;
    ``background`` replaces every camera's ``background`` option
    (:func:`~sedtrack.tracking.experiment.with_background`; None: experiment.toml's).
    ``pair_hook(folder, tracks, pair, time_offset_s)``, when given, returns the pair table
    to write in place of tracking's (the calibrated cameras' centres,
    :class:`sedtrack.calibration.positions.FolderCalibration`).
    ``progress``: True shows the frames (:func:`sedtrack.files.progress.iterate`), None
    only off a terminal (inside an outer display), False nothing.
    """
    folder = Path(folder)
    setup = _checked_setup(folder, allow_outside) if setup is None else setup
    setup = with_background(setup, background)
    summary = _track(folder, setup, Path(dest), overlay, progress, scale_from_radius, pair_hook)
    return {**summary, "warnings": radius_warnings(summary)}


def radius_warnings(summary: dict) -> list[str]:
    """One line per view whose fitted radius is not the hint radius_m × scale (a wrong
    radius or scale in experiment.toml), from tracking's summary (its ``warnings``,
    :func:`sedtrack.tracking.outcome.radius_note`, where it has them)."""
    if "warnings" in summary:
        return list(summary["warnings"])
    return [
        f"{cam} view: radius hint {r['hint_px']:.2f} px (radius_m × scale) but fitted "
        f"{r['fitted_px']:.2f} px: check experiment.toml"
        for cam, r in summary.get("radius", {}).items()
        if not r["ok"]
    ]


def _record_failure(folder: Path, dest: Path, err: Exception) -> None:
    """Write why the folder failed into its ``track.json`` (``failed``, ``stage``,
    ``reason``), saying which outputs of an earlier run are left beside it."""
    stage = err.stage if isinstance(err, ExperimentFailure) else None
    if stage is None:
        stage = "file" if isinstance(err, (OSError, ValueError)) else "internal error"
    earlier = sorted(p.name for p in (dest / TRACKS_TABLE, dest / PAIR_TABLE) if p.exists())
    record = {
        "folder": str(folder),
        "failed": True,
        "stage": stage,
        "reason": str(err) if stage != "internal error" else f"{type(err).__name__}: {err}",
    }
    if earlier:
        record["notes"] = [
            f"{', '.join(earlier)} left from an earlier run: not results of these inputs"
        ]
    try:  # through the folder's manifest, as every output of sedtrack's
        with outputs.folder_lock(dest):
            outputs.write_owned(dest, TRACK_SUMMARY, lambda path: io.write_json(path, record))
    except Exception:  # the failure itself may be the output folder (unwritable, busy)
        pass


def _checked_setup(folder: Path, allow_outside: bool) -> TrackingSetup:
    setup = read_setup(folder, allow_outside)
    if "side" not in setup.cameras and setup.kind != "single":
        raise ValueError(f"{folder}: experiment.toml names no side camera")
    for name, cam in setup.cameras.items():
        if not cam.file.exists():
            raise ValueError(
                f"{cam.file}: frame 0: no such file or folder "
                f"(cameras.{name}.file in experiment.toml)"
            )
    return setup


def track_folder(
    folder: str | Path,
    out: str | Path | None = None,
    overlay: bool = False,
    progress: bool | None = None,
    force: bool = False,
    scale_from_radius: bool = False,
    allow_outside: bool = False,
    dest: str | Path | None = None,
    pair_hook=None,
    background: str | None = None,
) -> dict:
    """Track an experiment folder into ``dest`` (default :func:`sedtrack.files.io.
    output_folder` of ``folder`` and ``out``); returns the summary written to ``track.json``.

    Refuses a ``dest`` among the folder's inputs (:func:`sedtrack.files.outputs.
    check_outputs`), holds the output folder's lock and skips the folder when its stamp
    is current (unless ``force``) and its outputs are in place
    (:func:`sedtrack.files.outputs.run_step`); ``kept`` in the summary lists the earlier
    outputs left because someone changed them.  The other arguments are
    :func:`track_into`'s.
    """
    folder = Path(folder)
    dest = io.output_folder(folder, out) if dest is None else Path(dest)
    try:
        return _track_folder(
            folder,
            dest,
            overlay,
            progress,
            force,
            scale_from_radius,
            allow_outside,
            pair_hook,
            background,
        )
    except Exception as err:
        _record_failure(folder, dest, err)
        raise


def _track_folder(
    folder, dest, overlay, progress, force, scale_from_radius, allow_outside, pair_hook, background
):
    """:func:`track_folder` (its docstring), the failure left to the caller."""
    setup = _checked_setup(folder, allow_outside)
    inputs = [folder / EXPERIMENT_FILE] + [c.file for c in setup.cameras.values()]
    settings = {"overlay": overlay, "step": "track", "scale_from_radius": scale_from_radius}
    calibration = read_experiment(folder).calibration
    if pair_hook is not None and calibration is not None:  # the pair table depends on it
        if (folder / calibration).is_file():  # else the hook says it is missing
            inputs.append(folder / calibration)
        settings["pair"] = "calibrated"
    if background is not None:  # in the stamp only when set: earlier stamps stay current
        settings["background"] = background

    def step(staging: Path) -> dict:
        return track_into(
            folder,
            staging,
            overlay,
            progress,
            scale_from_radius,
            setup=setup,
            pair_hook=pair_hook,
            background=background,
        )

    outputs.check_outputs({folder: dest})
    with outputs.folder_lock(dest):
        run = outputs.run_step(dest, TRACK_STAMP, inputs, settings, step, force)
    if run.ran:
        return {**run.result, "kept": list(run.kept)}
    summary = json.loads((dest / TRACK_SUMMARY).read_text())
    return {**summary, "warnings": radius_warnings(summary), "skipped": True}


def _calibrated(view: View, tracks: pd.DataFrame, radii: dict[int, float]) -> View:
    """``view`` with its scale from the fitted and known radii, aspect kept.

    Tracks without ``sphere`` (the top view, named only after the scale is known) are
    matched to the spheres by size (:func:`_match_by_size`); tracks never fitted
    (a sphere the view never located) are left out."""
    if "sphere" not in tracks:
        size = tracks.groupby("track").r_px.median()
        size = size[size > 0]  # NaN: never fitted
        named = _match_by_size(size.to_dict(), radii, view.scale_px_per_m[0])
        tracks = tracks.assign(sphere=tracks.track.map(named))
    sx = scale_from_radius(tracks, radii)
    aspect = view.scale_px_per_m[0] / view.scale_px_per_m[1]
    return replace(view, scale_px_per_m=(sx, sx / aspect))


def _match_by_size(size_px: dict, radii: dict[int, float], scale: float) -> dict:
    """{track: sphere}, one to one, matching each track's median fitted radius
    (``size_px``, column pixels) to a sphere's radius at the file's ``scale``.

    The match minimises the sum of the squared logarithms of fitted over expected
    radius.  With every sphere seen that is the match by rank (the rearrangement
    inequality), whatever the error of the file's scale; with one track it is the
    sphere whose radius is nearest.  Extra tracks get no sphere; for equal spheres
    every match calibrates alike.
    """
    tracks, spheres = sorted(size_px), sorted(radii)
    n = min(len(tracks), len(spheres))
    if n == 0:
        return {}
    log_r = {t: np.log(size_px[t]) for t in tracks}
    log_a = {k: np.log(radii[k] * scale) for k in spheres}

    def cost(pairs):
        return sum((log_r[t] - log_a[k]) ** 2 for t, k in pairs)

    best = min(
        (
            list(zip(ts, ks, strict=True))
            for ts in combinations(tracks, n)
            for ks in permutations(spheres, n)
        ),
        key=cost,
    )
    return dict(best)


def _track(
    folder: Path,
    setup: TrackingSetup,
    dest: Path,
    overlay: bool,
    progress: bool | None,
    from_radius: bool = False,
    pair_hook=None,
):
    views, all_tracks = {}, []
    summary: dict = {"folder": str(folder), "radius": {}, "views": {}, "notes": [], "warnings": []}
    for name in ("side", "top"):
        cam = setup.cameras.get(name)
        if cam is None:
            continue
        tracks, found, settings = track_camera(cam, setup, progress)
        if tracks.empty:
            raise ExperimentFailure("file", "no frame decoded", f"cameras.{name} ({cam.file})")
        views[name] = (cam, settings, tracks, found)
        summary["notes"] += [f"{name} view: {note}" for note in found.notes]
        summary["views"][name] = _view_summary(found)
    if setup.n_spheres == 2:
        side_cam, _, side, _ = views["side"]
        side = side.assign(sphere=side.track.map(identity.heavy_first(side)))
        top = views["top"][2] if "top" in views else None
    else:  # one sphere: the linker's only track
        side = views["side"][2].assign(sphere=1) if "side" in views else None
        top = views["top"][2].assign(sphere=1) if "top" in views else None
    for name, tr in (("side", side), ("top", top)):
        if tr is not None:
            # the side view (or a single view) sees every sphere; a top view may lose
            # the one hidden under the other
            every = name == "side" or setup.kind == "single"
            summary["views"][name]["found"] = {
                str(k): v
                for k, v in require_spheres(
                    tr, name, every, "sphere" if "sphere" in tr else "track"
                ).items()
            }
    pair, info = None, {}
    if setup.n_spheres == 2:
        radii = tuple(setup.radii_m.get(k, np.nan) for k in (1, 2))
        side_view = side_cam.view
        top_view = views["top"][0].view if top is not None else None
        if from_radius:
            side_view = _calibrated(side_view, side, setup.radii_m)
            if top is not None:
                top_view = _calibrated(top_view, top, setup.radii_m)
            summary["scale_px_per_m"] = {"side": list(side_view.scale_px_per_m)} | (
                {"top": list(top_view.scale_px_per_m)} if top_view is not None else {}
            )
        pair, info = pair_table(side, side_view, radii, top, top_view)
        if top is not None:
            top = info["top_named"]
        _check_views(folder, pair, radii)
    for name, tr in (("side", side), ("top", top)):
        if tr is None:
            continue
        hints = _hints(setup, views[name][0])  # the file's scale
        if hints:
            check = _radius_check(tr, hints)
            summary["radius"][name] = check
            if not check["ok"]:
                summary["warnings"].append(radius_note(check, tr, name))
        note = timing_note(tr, name)
        if note:
            summary["notes"].append(note)
        all_tracks.append(tr)
    summary["notes"] += _omitted(setup)
    tracks = pd.concat(all_tracks, ignore_index=True)
    tracks = TRACKS.validate(tracks.drop(columns=["track"]).astype({"quality": "int64"}))
    io.write_csv(dest / TRACKS_TABLE, to_disk(tracks))
    if pair is not None:
        if pair_hook is not None:
            pair = pair_hook(folder, tracks, pair, info.get("time_offset_s"))
        io.write_csv(dest / PAIR_TABLE, to_disk(pair))
    flags = {
        describe(int(f)): int(np.sum(tracks.quality.to_numpy() & int(f) > 0))
        for f in Quality
        if np.any(tracks.quality.to_numpy() & int(f))
    }
    summary.update(
        time_offset_s=_num(info.get("time_offset_s")),
        time_offset_source=info.get("time_offset_source"),
        time_offset_fit_s=_num(info.get("time_offset_fit_s")),
        time_offset_fit_sigma_s=_num(info.get("time_offset_fit_sigma_s")),
        time_offset_recorded_s=_num(info.get("time_offset_recorded_s")),
        time_offset_recorded_sigma_s=_num(info.get("time_offset_recorded_sigma_s")),
        sync_rms_m=_num(info.get("sync_rms_m")),
        top_spheres={str(k): int(v) for k, v in info.get("top_spheres", {}).items()},
        frames={n: int(v[2].frame.nunique()) for n, v in views.items()},
        flags=flags,
    )
    if overlay:
        for name, (cam, _, _, _) in views.items():
            tr = tracks[tracks.camera == name]
            write_overlay(
                cam.file, tr, dest / overlay_video(name), cam.frame_rate_hz, cam.field_order
            )
    io.write_json(dest / TRACK_SUMMARY, summary)
    return summary


def _view_summary(found: Survey) -> dict:
    """What track.json says of a view's survey."""
    bg = found.background
    return {
        "background": "per pixel over the clip" if bg.per_pixel else "one level around each disc",
        "registered": bool(bg.register),
        "polarity": {-1: "dark", 1: "bright", 0: "measured each frame"}[bg.polarity],
        "channels": "luma" if found.weights is None else [round(w, 4) for w in found.weights],
        "image_aspect": found.aspect,
        "survey_s": {k: round(v, 4) for k, v in found.seconds.items()},
    }


def _omitted(setup: TrackingSetup) -> list[str]:
    """Notes on what a folder of kind single cannot give, for what it lacks."""
    if setup.kind != "single":
        return []
    notes = []
    if any(c.view is None for c in setup.cameras.values()):
        notes.append(
            "positions are in pixels only: experiment.toml gives no scale_px_per_m, "
            "centre_m and resolution for a camera, so nothing is converted to metres"
        )
    if not setup.radii_m:
        notes.append(
            "the sphere's size is not given: its radius is measured in pixels and no "
            "radius hint is checked"
        )
    notes.append(
        "kind single: no settling velocity, drag or viscosity is estimated (they need the "
        "fluid, the sphere's size and density, and the scale)"
    )
    return notes


def _check_views(folder: Path, pair: pd.DataFrame, radii: tuple[float, float]) -> None:
    """Refuse a pair table whose geometry contradicts the views (:func:`sedtrack.tracking.
    fuse.azimuth_spread_deg`): the tracking of such a folder fails, saying why."""
    spread = azimuth_spread_deg(pair, radii)
    if spread is not None and spread > MAX_AZIMUTH_SPREAD_DEG:
        raise ValueError(
            f"{folder}: the line of centres turns {spread:.0f}° about the vertical over the "
            "record, but two settling spheres move relative to each other only in the "
            f"vertical plane through their centres (≤ {MAX_AZIMUTH_SPREAD_DEG:g}° expected): "
            "the views contradict the geometry; are the side and top videos swapped "
            "(cameras.side.file, cameras.top.file in experiment.toml), or a camera's axes wrong?"
        )


def _num(v):
    return None if v is None or not np.isfinite(v) else float(v)
