"""The fields of ``experiment.toml`` that tracking needs, read without the renderer.

:func:`sedtrack.scene.read_experiment` reads the whole file, but :mod:`sedtrack.scene`
imports the renderer, which :mod:`sedtrack.tracking` must not (architecture.md: a
measurement must not lean on the code that drew its test frames).  This reader takes
the same file (written by :func:`sedtrack.scene.write_experiment`) and keeps what
tracking uses: the spheres' radii and marker kinds and each camera's file, scale,
centre, time offset, frame rate and field order.  Unknown keys are ignored here; the
full reader validates them.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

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
            raise ValueError(f"cameras.{self.view.name}.frame_rate_hz: must be > 0, got "
                             f"{self.frame_rate_hz}")
        if self.field_order not in (None, "top", "bottom"):
            raise ValueError(f"cameras.{self.view.name}.field_order: must be 'top', 'bottom' "
                             f"or absent, got {self.field_order!r}")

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


def _get(table: dict, key: str, where: str):
    try:
        return table[key]
    except (KeyError, TypeError):
        raise ValueError(f"{where}: missing key {key!r}") from None


def read_setup(folder: str | Path) -> TrackingSetup:
    """Read what tracking needs from ``folder/experiment.toml``; errors name file and key."""
    folder = Path(folder)
    path = folder / "experiment.toml"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{folder}: no experiment.toml (not an experiment folder)") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: not valid TOML: {err}") from None
    kind = _get(data, "kind", str(path))
    radii, markers = {}, {}
    for i, s in enumerate(_get(data, "spheres", str(path))):
        where = f"{path}: spheres[{i}]"
        sid = int(_get(s, "id", where))
        radii[sid] = float(_get(s, "radius_m", where))
        if not radii[sid] > 0:
            raise ValueError(f"{where}.radius_m: must be > 0 m, got {radii[sid]}")
        markers[sid] = tuple(s.get("markers", ()))
    cams = {}
    for name, c in _get(data, "cameras", str(path)).items():
        where = f"{path}: cameras.{name}"
        scale = _get(c, "scale_px_per_m", where)
        scale = (float(scale), float(scale)) if isinstance(scale, int | float) else tuple(
            float(v) for v in scale)
        view = View(name, tuple(int(v) for v in _get(c, "resolution", where)), scale,
                    tuple(float(v) for v in c.get("centre_m", (0.0, 0.0, 0.0))),
                    float(c.get("time_offset_s", 0.0)))
        cams[name] = TrackedCamera(view, folder / _get(c, "file", where),
                                   float(_get(c, "frame_rate_hz", where)),
                                   c.get("field_order"))
    return TrackingSetup(kind, radii, markers, cams)
