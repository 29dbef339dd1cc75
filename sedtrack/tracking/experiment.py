"""What tracking needs from ``experiment.toml`` (:mod:`sedtrack.files.experiment`).

The file is read and validated by :func:`sedtrack.files.experiment.read_experiment` (errors name
the file and the key); :func:`read_setup` keeps what tracking uses: the spheres'
radii and marker kinds, and each camera's file, geometry (scale, centre, time offset;
absent for a camera of kind ``single`` that has no scale), frame rate, field order and
how to track it (region of interest, polarity, background, registration, image aspect,
colour channels).  :mod:`sedtrack.files.experiment` imports neither the renderer nor
the model (tests/tracking/test_isolation.py checks that importing tracking pulls in
neither).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from sedtrack.files.experiment import (
    ExperimentCamera,
    camera_file,
    read_experiment,
    region_corners,
)
from sedtrack.tracking.fuse import View


@dataclass(frozen=True)
class TrackedCamera:
    """One camera as tracking reads it.

    ``view`` places its pixels in the world (None without a scale, centre and
    resolution: kind ``single``, tracked in pixels); ``frame_rate_hz`` the nominal rate
    (None: the container's); ``resolution`` the expected decoded (width, height) (None:
    not stated); ``options`` the camera's tracking keys
    (:class:`~sedtrack.files.experiment.ExperimentCamera`).
    """

    name: str
    file: Path
    view: View | None
    frame_rate_hz: float | None
    field_order: str | None = None
    resolution: tuple[int, int] | None = None
    scale_px_per_m: tuple[float, float] | None = None
    options: ExperimentCamera | None = None

    def __post_init__(self):
        if self.frame_rate_hz is not None and not self.frame_rate_hz > 0:
            raise ValueError(
                f"cameras.{self.name}.frame_rate_hz: must be > 0, got {self.frame_rate_hz}"
            )
        if self.field_order not in (None, "top", "bottom"):
            raise ValueError(
                f"cameras.{self.name}.field_order: must be 'top', 'bottom' "
                f"or absent, got {self.field_order!r}"
            )

    @property
    def pixel_height(self) -> float:
        """Pixel height over width: column scale over row scale (1 without a scale)."""
        if self.scale_px_per_m is None:
            return 1.0
        sx, sy = self.scale_px_per_m
        return sx / sy

    @property
    def region(self):
        """The region of interest's corners (x, y) px, or None for the whole frame."""
        if self.options is None or self.options.region_px is None:
            return None
        return region_corners(self.options.region_px, f"cameras.{self.name}.region_px")


@dataclass(frozen=True)
class TrackingSetup:
    """Kind, sphere radii (m, where known) and marker kinds by id (1 heavy, 2 light),
    the number of spheres, cameras by name."""

    kind: str
    radii_m: dict[int, float]
    markers: dict[int, tuple[str, ...]]
    cameras: dict[str, TrackedCamera]
    n_spheres: int = 2


def read_setup(folder: str | Path, allow_outside: bool = False) -> TrackingSetup:
    """Read what tracking needs from ``folder/experiment.toml``.

    Camera files must lie inside ``folder`` unless ``allow_outside``, and be regular files
    or folders of frames (:func:`sedtrack.files.experiment.camera_file`)."""
    folder = Path(folder)
    exp = read_experiment(folder)
    for c in exp.cameras:
        if c.pinhole_distance_m is not None:
            raise ValueError(
                f"{folder / 'experiment.toml'}: cameras.{c.name}.pinhole_distance_m is set, "
                "but tracking converts pixels to metres for orthographic cameras only; "
                "a pinhole view would be measured as if orthographic"
            )
    cams = {}
    for c in exp.cameras:
        placed = None not in (c.resolution, c.scale_px_per_m, c.centre_m)
        view = (
            View(
                c.name,
                tuple(int(v) for v in c.resolution),
                tuple(float(v) for v in c.scale_px_per_m),
                tuple(float(v) for v in c.centre_m),
                float(c.time_offset_s),
                c.time_offset_sigma_s,
            )
            if placed
            else None
        )
        cams[c.name] = TrackedCamera(
            c.name,
            camera_file(folder, c, allow_outside),
            view,
            None if c.frame_rate_hz is None else float(c.frame_rate_hz),
            c.field_order,
            None if c.resolution is None else tuple(int(v) for v in c.resolution),
            None if c.scale_px_per_m is None else tuple(float(v) for v in c.scale_px_per_m),
            c,
        )
    n = 1 if exp.kind in ("plane", "single") or len(exp.spheres) == 1 else 2
    return TrackingSetup(
        exp.kind,
        {s.id: float(s.radius_m) for s in exp.spheres if s.radius_m is not None},
        {s.id: tuple(s.markers) for s in exp.spheres},
        cams,
        n,
    )


def with_background(setup: TrackingSetup, background: str | None) -> TrackingSetup:
    """``setup`` with every camera's ``background`` option replaced by ``background``
    (``"auto"``, ``"temporal"`` or ``"level"``, :class:`~sedtrack.files.experiment.
    ExperimentCamera`); None: ``setup`` as it is."""
    if background is None:
        return setup
    cams = {
        name: replace(
            cam,
            options=replace(cam.options, background=background)
            if cam.options is not None
            else ExperimentCamera(name=cam.name, file=str(cam.file), background=background),
        )
        for name, cam in setup.cameras.items()
    }
    return replace(setup, cameras=cams)
