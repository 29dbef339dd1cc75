"""``experiment.toml``: what a lab knows of one experiment, in SI units (docs/architecture.md).

An *experiment folder* holds ``experiment.toml`` and one video per camera.  The file
records only what a lab would (never a model parameter such as β0, μf, ξL or an offset):
the kind of experiment, the fluid, the spheres as measured and the cameras.  A recorded
folder and one made by ``sedtrack simulate`` (:func:`sedtrack.scenes.scene.experiment_from_scene`)
read the same way, with :func:`read_experiment`.  This module imports neither the scene
machinery, nor the renderer, nor the model, so tracking may read a lab's folder without
them (tests/scenes/test_scene.py checks it).

File layout::

    schema_version = 1
    kind = "plane"                # pair | plane | inverted-pair | single
    inversion_s = 0.5             # kinds plane and inverted-pair only
    plane_z_m = 0.004             # kind plane only
    calibration = "calibration/cameras.toml"   # optional: sedtrack calibrate's file
    [fluid]                       # density_kg_m3, viscosity_Pa_s, temperature_C
    [[spheres]]                   # id (1 heavy, 2 light), radius_m, density_kg_m3, markers
    [cameras.side]  [cameras.top] # file, resolution, frame_rate_hz, scale_px_per_m =
                                  # [col, row], centre_m, time_offset_s,
                                  # time_offset_sigma_s, scale_sigma_frac,
                                  # field_order, pinhole_distance_m; how to track it:
                                  # region_px, polarity, background, registration,
                                  # image_aspect, fit_image_aspect, channels
                                  # (ExperimentCamera)

Kind ``single`` is one sphere seen by one camera (or more), tracked in pixels: the
fluid, the sphere's size and density, a camera's scale, centre and resolution may all
be absent (a recording from elsewhere, whose lab's numbers are not known), and what
needs them is left out of the results with a note, never computed from assumed values.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import tomli_w

from sedtrack.files import io
from sedtrack.files.names import EXPERIMENT_FILE, OUTPUT_NAME
from sedtrack.files.toml_schema import (
    Between,
    Integer,
    OneOf,
    Vector,
    build,
    check_keys,
    drop_none,
    key,
    list_of,
    load_toml,
)
from sedtrack.files.units import PairScales

SCHEMA_VERSION = 1
#: The kinds of experiment a scene file can make (:mod:`sedtrack.scenes.scene`).
SCENE_KINDS = ("pair", "plane", "inverted-pair")
#: The kinds of experiment folder: the scenes' and ``single``, one sphere tracked in pixels.
KINDS = (*SCENE_KINDS, "single")
#: The kinds that record an inversion instant.
INVERTED = ("plane", "inverted-pair")
#: Kinds of mark painted on a sphere (:class:`sedtrack.scenes.scene.Marker` draws them).
MARKER_KINDS = ("stripe", "dot")

#: What a lab's densities may be (kg/m³): up to five times osmium's.
DENSITY = Between(0.0, 1e5, "(]")
#: What a lab's positions may be (m): within a kilometre of the origin.
POSITION = Between(-1e3, 1e3)
#: What a lab's instants may be (s): within 1e9 s (32 years) of zero, where a double still
#: resolves 1e-7 s, far below a frame.
TIME = Between(-1e9, 1e9)

#: The views an experiment records: unit vectors (column axis, row axis, towards the
#: camera) in the world frame, z up (docs/architecture.md, "Frames, signs and units").
CAMERA_BASES = {
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, -1.0, 0.0)),
    "top": ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
}


def check_header(schema_version, kind, kinds: tuple[str, ...] = KINDS) -> None:
    """The two top-level keys a scene file and an experiment.toml share."""
    if schema_version != SCHEMA_VERSION:
        raise ValueError(
            f"schema_version = {schema_version!r}: this sedtrack reads version {SCHEMA_VERSION}"
        )
    if kind not in kinds:
        raise ValueError(f"kind = {kind!r}: must be one of {kinds}")


@dataclass(frozen=True)
class ExperimentFluid:
    """What the lab knows of the liquid: temperature, density, the table's viscosity."""

    density_kg_m3: float = key("density of the liquid", unit="kg/m³", check=DENSITY)
    viscosity_Pa_s: float = key(
        "dynamic viscosity at the experiment's temperature",
        unit="Pa s",
        check=Between(1e-6, 1e8),
    )
    temperature_C: float | None = key(
        "temperature of the liquid", unit="°C", check=Between(-273.15, 1000.0), default=None
    )

    def __post_init__(self):
        check_keys(self, "fluid.")


@dataclass(frozen=True)
class ExperimentSphere:
    """A sphere as the lab measured it; ``id`` 1 = heavy, 2 = light (schema.TRACKS).

    ``radius_m`` and ``density_kg_m3`` may be absent only for kind ``single``
    (:class:`Experiment` checks it)."""

    id: int = key(
        "1 for the heavy sphere (the larger Stokes velocity), 2 for the light one",
        check=OneOf((1, 2), "1 (heavy) or 2 (light)"),
    )
    radius_m: float | None = key(
        "radius (may be absent for kind single)", unit="m", check=Between(1e-9, 1.0), default=None
    )
    density_kg_m3: float | None = key(
        "density (may be absent for kind single)", unit="kg/m³", check=DENSITY, default=None
    )
    markers: tuple[str, ...] = key(
        f"kinds of the marks painted on the sphere, each one of {', '.join(MARKER_KINDS)}",
        default=(),
    )

    def __post_init__(self):
        if self.id not in (1, 2):
            check_keys(self, "spheres.")  # no id to name the sphere by
        check_keys(self, f"spheres[{self.id}].")
        bad = [m for m in self.markers if m not in MARKER_KINDS]
        if bad:
            raise ValueError(
                f"spheres[{self.id}].markers = {self.markers!r}: kinds must be in {MARKER_KINDS}"
            )


@dataclass(frozen=True)
class ExperimentCamera:
    """A recorded view and how to track it (its table is ``[cameras.NAME]``, NAME one of
    :data:`CAMERA_BASES`).  Resolution, frame rate, scale and centre may be absent for
    kind ``single`` only; the keys that say how to track the view are all optional."""

    name: str = key("'side' or 'top' (the table's name)", check=OneOf(tuple(CAMERA_BASES)))
    file: str = key("the video file or folder of frames, relative to the experiment folder")
    resolution: tuple[int, int] | None = key(
        "frame size [width, height] as decoded (after the container's rotation), checked "
        "against the video",
        unit="px",
        check=Vector("[width, height]", Integer(1, 65536), whole=True),
        default=None,
    )
    frame_rate_hz: float | None = key(
        "nominal frame rate, checked against the container's",
        unit="Hz",
        check=Between(1e-3, 1e7),
        default=None,
    )
    scale_px_per_m: tuple[float, float] | None = key(
        "scale [column, row]; unequal when pixels are not square",
        unit="px/m",
        check=Vector("[column, row]", Between(1.0, 1e10)),
        default=None,
    )
    centre_m: tuple[float, float, float] | None = key(
        "the world point imaged at the frame centre ((w − 1)/2, (h − 1)/2)",
        unit="m",
        check=Vector("[x, y, z]", POSITION),
        default=None,
    )
    time_offset_s: float = key("experiment time of frame 0", unit="s", check=TIME, default=0.0)
    field_order: str | None = key(
        "'top' or 'bottom' for interlaced video; absent for progressive video",
        check=OneOf(("top", "bottom"), "'top', 'bottom' or absent"),
        default=None,
    )
    pinhole_distance_m: float | None = key(
        "distance of a pinhole camera's optical centre from centre_m (absent: orthographic)",
        unit="m",
        check=Between(0.0, 1e3, "(]"),
        default=None,
    )
    time_offset_sigma_s: float | None = key(
        "the 1σ uncertainty of time_offset_s (absent: half a frame); tracking keeps the "
        "recorded offset unless the x coordinates both cameras see contradict it by more "
        "than this (sedtrack.tracking.fuse.offset_used)",
        unit="s",
        check=Between(0.0, 1e9),
        default=None,
    )
    scale_sigma_frac: float | None = key(
        "the 1σ relative uncertainty of scale_px_per_m (absent: not stated, and left out of "
        "the fits' intervals, which say so).  A gap is a small difference of centre distance "
        "and radii, so a scale off by ε moves ξ by ε(2 + ξ): 0.1 % is 0.002 in ξ",
        unit="fraction",
        check=Between(0.0, 0.5, "[)"),
        default=None,
    )
    region_px: tuple | None = key(
        "where the spheres can be: a rectangle [x0, y0, x1, y1] or a polygon [[x, y], ...] "
        "of three or more corners (columns, rows); absent: the whole frame",
        unit="px",
        check=None,
        default=None,
    )
    polarity: str = key(
        "'dark' or 'bright' spheres against the background, or 'measured' from their "
        "contrast against it",
        check=OneOf(("measured", "dark", "bright")),
        default="measured",
    )
    background: str = key(
        "'temporal' (per pixel over the clip), 'level' (one level fitted around each "
        "sphere) or 'auto' (temporal where the background shows structure beyond its noise)",
        check=OneOf(("auto", "temporal", "level")),
        default="auto",
    )
    registration: str = key(
        "'translation' (each frame registered to the background: a shaking camera), "
        "'none', or 'auto' (registered when that steadies the background)",
        check=OneOf(("auto", "none", "translation")),
        default="auto",
    )
    image_aspect: float = key(
        "a sphere's image width over its height (1.26 seen through a cylinder that "
        "magnifies 1.26 times across its axis)",
        check=Between(0.2, 5.0),
        default=1.0,
    )
    fit_image_aspect: bool = key(
        "fit image_aspect from the video instead", check=OneOf((False, True)), default=False
    )
    channels: str = key(
        "'auto' (the colour channels combined for the best contrast against the noise) "
        "or 'grey' (the video's luma)",
        check=OneOf(("auto", "grey")),
        default="auto",
    )

    def __post_init__(self):
        if self.name not in CAMERA_BASES:
            raise ValueError(f"camera name = {self.name!r}: must be one of {sorted(CAMERA_BASES)}")
        check_keys(self, f"cameras.{self.name}.")
        if self.region_px is not None:
            region_corners(self.region_px, f"cameras.{self.name}.region_px")
        if not isinstance(self.fit_image_aspect, bool):
            raise ValueError(
                f"cameras.{self.name}.fit_image_aspect = {self.fit_image_aspect!r}: true or false"
            )


#: A camera's keys that say how to track it (:class:`ExperimentCamera`); left out of a
#: written experiment.toml where they hold their defaults.
TRACKING_KEYS = (
    "region_px",
    "polarity",
    "background",
    "registration",
    "image_aspect",
    "fit_image_aspect",
    "channels",
)


def region_corners(region, where: str = "region_px") -> tuple[tuple[float, float], ...]:
    """The corners (x, y) of a region of interest: a rectangle ``[x0, y0, x1, y1]``
    (x0 < x1, y0 < y1) or a polygon ``[[x, y], ...]`` of three or more corners, pixels."""
    bad = ValueError(
        f"{where} = {region!r}: must be [x0, y0, x1, y1] (x0 < x1, y0 < y1) or "
        "[[x, y], [x, y], [x, y], ...] (three or more corners), finite, in pixels"
    )
    if not isinstance(region, list | tuple) or not region:
        raise bad
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in region):
        if len(region) != 4 or not all(math.isfinite(v) for v in region):
            raise bad
        x0, y0, x1, y1 = (float(v) for v in region)
        if not (x0 < x1 and y0 < y1):
            raise bad
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
    corners = []
    for c in region:
        if not (
            isinstance(c, list | tuple)
            and len(c) == 2
            and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in c
            )
        ):
            raise bad
        corners.append((float(c[0]), float(c[1])))
    if len(corners) < 3:
        raise bad
    return tuple(corners)


@dataclass(frozen=True)
class Experiment:
    """The contents of ``experiment.toml``: only what a lab knows.

    ``inversion_s`` is the inversion instant t0 for kinds plane and inverted-pair (None
    for pair): when the vessel starts to turn, which is when the fall starts for an
    instantaneous inversion (a scene's finite ``inversion_duration_s`` τ delays the
    start to t0 + τ/2, :mod:`sedtrack.scenes.motion`); ``plane_z_m`` is the height of the
    plane's face for kind plane.  Kind ``single`` may leave out the fluid, the sphere
    (or its size and density) and each camera's resolution, frame rate, scale and
    centre; the other kinds need them all.
    """

    schema_version: int = key(f"the file format's version: {SCHEMA_VERSION}")
    kind: str = key("the kind of experiment", check=OneOf(KINDS))
    fluid: ExperimentFluid | None = key(
        "[fluid]: the liquid (may be absent for kind single)", default=None
    )
    spheres: tuple[ExperimentSphere, ...] = key(
        "[[spheres]]: one table per sphere (none for kind single: its size unknown)", default=()
    )
    cameras: tuple[ExperimentCamera, ...] = key(
        "[cameras.side], [cameras.top]: the views", default=()
    )
    inversion_s: float | None = key(
        "the inversion instant t0 (kinds plane and inverted-pair only)",
        unit="s",
        check=TIME,
        default=None,
    )
    plane_z_m: float | None = key(
        "height of the plane's face (kind plane only)", unit="m", check=POSITION, default=None
    )
    calibration: str | None = key(
        "the camera file `sedtrack calibrate` wrote (cameras.toml), relative to this folder "
        "and inside it (so part of its stamp); tracking's centres are then also given in the "
        "world through it (positions.csv). Absent: the hand scale scale_px_per_m is the "
        "camera model",
        default=None,
    )

    def __post_init__(self):
        check_header(self.schema_version, self.kind)
        single = self.kind == "single"
        if (self.inversion_s is None) != (self.kind not in INVERTED):
            raise ValueError(
                f"inversion_s: {'required' if self.kind in INVERTED else 'not allowed'}"
                f" for kind {self.kind!r}"
            )
        check_keys(self)
        if self.calibration is not None and (
            Path(self.calibration).is_absolute() or ".." in Path(self.calibration).parts
        ):
            raise ValueError(
                f"calibration = {self.calibration!r}: must be a path inside the experiment "
                "folder (relative, no '..')"
            )
        ids = [sp.id for sp in self.spheres]
        if len(set(ids)) != len(ids):
            raise ValueError(f"spheres.id = {ids!r}: each id (1 heavy, 2 light) at most once")
        if self.kind in ("pair", "inverted-pair") and len(ids) != 2:
            raise ValueError(
                f"spheres: {len(ids)} sphere(s) for kind {self.kind!r}: must be "
                "exactly 2 (ids 1 and 2)"
            )
        if self.kind in ("plane", "single") and ids not in ([1], [] if single else [1]):
            raise ValueError(
                f"spheres: ids {ids!r} for kind {self.kind!r}: must be one sphere, id 1"
                + (" (or none: its size unknown)" if single else "")
            )
        if not self.cameras:
            raise ValueError("cameras: at least one camera ([cameras.side] or [cameras.top])")
        if single:
            return
        if self.fluid is None:
            raise ValueError(f"fluid: required for kind {self.kind!r} ([fluid] table)")
        for sp in self.spheres:
            for name in ("radius_m", "density_kg_m3"):
                if getattr(sp, name) is None:
                    raise ValueError(
                        f"spheres[{sp.id}].{name}: required for kind {self.kind!r}"
                        " (only kind 'single' may leave it out)"
                    )
        for cam in self.cameras:
            for name in ("resolution", "frame_rate_hz", "scale_px_per_m", "centre_m"):
                if getattr(cam, name) is None:
                    raise ValueError(
                        f"cameras.{cam.name}.{name}: required for kind {self.kind!r}"
                        " (only kind 'single' may leave it out)"
                    )
        if len(ids) == 2:
            self.pair_scales()  # sphere 1 settles, and faster than sphere 2 (λ²γ < 1)
        elif self.spheres and self.spheres[0].density_kg_m3 <= self.fluid.density_kg_m3:
            raise ValueError(
                f"spheres[{ids[0]}].density_kg_m3 = {self.spheres[0].density_kg_m3!r} must "
                f"exceed fluid.density_kg_m3 = {self.fluid.density_kg_m3!r} (the sphere "
                "must settle)"
            )
        for cam in self.cameras:
            for sp in self.spheres:
                r_px = sp.radius_m * cam.scale_px_per_m[0]
                if r_px > max(cam.resolution):
                    raise ValueError(
                        f"spheres[{sp.id}].radius_m = {sp.radius_m!r} m at cameras.{cam.name}."
                        f"scale_px_per_m = {cam.scale_px_per_m[0]!r} px/m is a radius of "
                        f"{r_px:.6g} px, larger than the {cam.resolution[0]} × "
                        f"{cam.resolution[1]} px frame: check radius_m and scale_px_per_m"
                    )

    def camera(self, name: str) -> ExperimentCamera:
        """The camera called ``name``."""
        for cam in self.cameras:
            if cam.name == name:
                return cam
        have = [c.name for c in self.cameras]
        raise ValueError(f"experiment has no camera {name!r} (has {have})")

    def sphere(self, sphere_id: int) -> ExperimentSphere:
        """Sphere 1 (heavy) or 2 (light)."""
        for s in self.spheres:
            if s.id == sphere_id:
                return s
        raise ValueError(f"experiment has no sphere {sphere_id!r}")

    def pair_scales(self) -> PairScales:
        """λ, γ, u1⁰ and the unit conversions of the pair (kinds pair, inverted-pair)."""
        heavy, light = self.sphere(1), self.sphere(2)
        return PairScales(
            heavy.radius_m,
            light.radius_m,
            heavy.density_kg_m3,
            light.density_kg_m3,
            self.fluid.density_kg_m3,
            self.fluid.viscosity_Pa_s,
        )


def experiment_toml(exp: Experiment) -> str:
    """The text of ``experiment.toml`` (absent values are left out)."""
    data = drop_none(asdict(exp))
    defaults = {f.name: f.default for f in fields(ExperimentCamera) if f.name in TRACKING_KEYS}
    data["cameras"] = {
        c.pop("name"): {k: v for k, v in c.items() if not (k in defaults and v == defaults[k])}
        for c in data["cameras"]
    }
    return (
        "# sedtrack experiment folder: what the lab recorded (SI units, seconds).\n"
        + tomli_w.dumps(data)
    )


def write_experiment(folder: str | Path, exp: Experiment) -> Path:
    """Write ``folder/experiment.toml`` atomically; return its path."""
    return io.write_text(Path(folder) / "experiment.toml", experiment_toml(exp))


def camera_file(folder: str | Path, camera: ExperimentCamera, allow_outside: bool = False) -> Path:
    """Where ``camera``'s video (or folder of frames) is: ``folder / camera.file``, checked.

    The file must resolve inside ``folder`` (links followed) and not inside its
    ``sedtrack/`` output folder, unless ``allow_outside`` (``--allow-outside`` on the
    command line); it may be missing (tracking says so), but when present it must be a
    regular file or a folder: a device or a pipe is refused, reading one may never end.
    A path inside the folder is returned relative to ``folder``, one outside resolved.
    """
    folder = Path(folder)
    key = f"{folder / EXPERIMENT_FILE}: cameras.{camera.name}.file = {camera.file!r}"
    base = folder.resolve()
    real = (folder / camera.file).resolve()
    inside = real.is_relative_to(base) and not real.is_relative_to(base / OUTPUT_NAME)
    if not inside and not allow_outside:
        where = "sedtrack's output folder" if real.is_relative_to(base) else "outside the folder"
        raise ValueError(
            f"{key} is {real}, {where}: a camera file must lie inside its experiment folder "
            "(give --allow-outside to read one outside it)"
        )
    if os.path.lexists(real) and not (real.is_file() or real.is_dir()):
        raise ValueError(
            f"{key} is {real}: not a regular file or folder (a device, pipe or socket); "
            "give the video file or the folder of frames"
        )
    return folder / real.relative_to(base) if inside else real


def camera_files(folder: str | Path, allow_outside: bool = False) -> list[Path]:
    """The video of every camera of ``folder/experiment.toml`` (:func:`camera_file`)."""
    return [camera_file(folder, c, allow_outside) for c in read_experiment(folder).cameras]


def camera_tables(cls, nested: dict | None = None):
    """A parser of ``[…cameras.side]``, ``[…cameras.top]`` tables into a tuple of ``cls``
    (each given its table's name; unknown cameras refused)."""

    def run(table, where):
        if not isinstance(table, dict) or not table:
            raise ValueError(f"{where}: a table of cameras, e.g. [cameras.side]")
        unknown = sorted(set(table) - set(CAMERA_BASES))
        if unknown:
            raise ValueError(f"{where}: unknown camera(s) {unknown}; valid: {sorted(CAMERA_BASES)}")
        return tuple(
            build(cls, v, f"{where}.{k}", nested=nested, extra={"name": k})
            for k, v in table.items()
        )

    return run


def read_experiment(folder: str | Path) -> Experiment:
    """Read ``folder/experiment.toml`` into an :class:`Experiment` (layout: module
    docstring).  Errors name the file and the key."""
    path = Path(folder) / "experiment.toml"
    data = load_toml(path, f"{folder}: no experiment.toml (not an experiment folder)")

    def cameras(table, where):
        if not isinstance(table, dict):
            raise ValueError(f"{where}: must be a table of cameras")
        return tuple(
            build(ExperimentCamera, v, f"{where}.{k}", extra={"name": k}) for k, v in table.items()
        )

    return build(
        Experiment,
        data,
        str(path),
        nested={
            "fluid": lambda v, w: build(ExperimentFluid, v, w),
            "spheres": list_of(lambda v, w: build(ExperimentSphere, v, w)),
            "cameras": cameras,
        },
    )


@dataclass(frozen=True)
class Known:
    """Values a lab knows, gathered from experiment.toml and the command line (SI)."""

    kind: str | None
    radius1_m: float | None
    radius2_m: float | None
    t0_s: float | None
    sigma_t0_s: float | None
    lam: float | None
    gamma: float | None
    scale_sigma_frac: float | None = None


def known_values(folder: Path | None) -> Known:
    """Known values from ``folder/experiment.toml`` (all None without a folder).

    λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ) are :class:`sedtrack.files.units.PairScales`'s (a pair
    only; a plane fall has no sphere 2).
    """
    if folder is None:
        return Known(None, None, None, None, None, None, None)
    exp = read_experiment(folder)
    heavy = next((s for s in exp.spheres if s.id == 1), None)
    light = next((s for s in exp.spheres if s.id == 2), None)
    frame = scale_sigma = None
    for cam in exp.cameras:
        if cam.name == "side" and cam.frame_rate_hz is not None:
            frame = 1.0 / cam.frame_rate_hz
            scale_sigma = cam.scale_sigma_frac
    lam = gamma = None
    if light is not None:
        scales = exp.pair_scales()
        lam, gamma = scales.lam, scales.gamma
    return Known(
        exp.kind,
        heavy.radius_m if heavy else None,
        light.radius_m if light else None,
        exp.inversion_s,
        frame,
        lam,
        gamma,
        scale_sigma,
    )


def pick(name: str, given, known, option: str) -> float:
    """The command-line value if given, else the experiment's, else a ValueError."""
    value = given if given is not None else known
    if value is None:
        raise ValueError(f"{name} is not in experiment.toml: give it with {option}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be finite ({option})")
    return v
