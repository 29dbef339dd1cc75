"""What tracking needs from ``experiment.toml`` (:mod:`sedtrack.files.experiment`).

The file is read and validated by :func:`sedtrack.files.experiment.read_experiment` (errors name
the file and the key); :func:`read_setup` keeps what tracking uses: the spheres'
radii and marker kinds, and each camera's file, scale, centre, time offset, frame
rate and field order.  :mod:`sedtrack.files.experiment` imports neither the renderer nor
the model (tests/tracking/test_isolation.py checks that importing tracking pulls in
neither).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sedtrack.files.experiment import camera_file, read_experiment
from sedtrack.tracking.fuse import View


@dataclass(frozen=True)
class TrackedCamera:
    """One camera as tracking reads it: geometry, file, frame rate, field order."""

    view: View
    file: Path
    frame_rate_hz: float
    field_order: str | None = None

    def __post_init__(self):
        if not self.frame_rate_hz > 0:
            raise ValueError(
                f"cameras.{self.view.name}.frame_rate_hz: must be > 0, got {self.frame_rate_hz}"
            )
        if self.field_order not in (None, "top", "bottom"):
            raise ValueError(
                f"cameras.{self.view.name}.field_order: must be 'top', 'bottom' "
                f"or absent, got {self.field_order!r}"
            )

    @property
    def pixel_height(self) -> float:
        """Pixel height over width: column scale over row scale."""
        sx, sy = self.view.scale_px_per_m
        return sx / sy


@dataclass(frozen=True)
class TrackingSetup:
    """Kind, sphere radii (m) and marker kinds by id (1 heavy, 2 light), cameras by name."""

    kind: str
    radii_m: dict[int, float]
    markers: dict[int, tuple[str, ...]]
    cameras: dict[str, TrackedCamera]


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
    cams = {
        c.name: TrackedCamera(
            View(
                c.name,
                tuple(int(v) for v in c.resolution),
                tuple(float(v) for v in c.scale_px_per_m),
                tuple(float(v) for v in c.centre_m),
                float(c.time_offset_s),
                c.time_offset_sigma_s,
            ),
            camera_file(folder, c, allow_outside),
            float(c.frame_rate_hz),
            c.field_order,
        )
        for c in exp.cameras
    }
    return TrackingSetup(
        exp.kind,
        {s.id: float(s.radius_m) for s in exp.spheres},
        {s.id: tuple(s.markers) for s in exp.spheres},
        cams,
    )
