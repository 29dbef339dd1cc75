"""``calibration.toml``: a calibration folder's target, views and vessel, in SI units.

A *calibration folder* holds ``calibration.toml`` and, per camera, images (or a short
video) of a target held in air in front of the camera (for the intrinsics and the lens
distortion) and one image of the target placed in the vessel at a known place (for the
camera's pose in the world frame, z up).  ``sedtrack calibrate FOLDER`` reads it
(:mod:`sedtrack.calibration`) and writes the calibration file that an experiment's
``experiment.toml`` names (key ``calibration``).  The vessel between each camera and the
spheres is described as the lab measured it: a flat wall or a free surface (planar
interfaces), or a glass cylinder.

File layout::

    schema_version = 1
    max_rms_px = 0.5                 # reprojection RMS above this is an error, not a file
    [target]                         # kind = chessboard | charuco | dots, size, pitch_m, …
    [cameras.side]                   # intrinsics = "side/*.png", world = "side/world.png",
                                     # world_origin_m, world_x_axis, world_y_axis, distortion
    [cameras.side.medium]            # kind = air | flat | cylinder, and its geometry
    [[cameras.side.world_views]]     # optional: image, origin_m of the target elsewhere
    [cameras.top] …

Every key is declared once (:func:`sedtrack.files.toml_schema.key`); docs/files.md lists them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import tomli_w

from sedtrack.files import io
from sedtrack.files.experiment import CAMERA_BASES, SCHEMA_VERSION, camera_tables
from sedtrack.files.names import CALIBRATION_TOML
from sedtrack.files.toml_schema import (
    Between,
    Finite,
    Integer,
    OneOf,
    Positive,
    Vector,
    build,
    check_keys,
    drop_none,
    key,
    list_of,
    load_toml,
)

TARGET_KINDS = ("chessboard", "charuco", "dots")
#: ``cv2.aruco`` dictionaries a ChArUco board may use.
ARUCO_DICTIONARIES = (
    "DICT_4X4_50",
    "DICT_4X4_100",
    "DICT_5X5_50",
    "DICT_5X5_100",
    "DICT_6X6_50",
    "DICT_6X6_250",
)
#: Distortion models, from the fewest terms (sedtrack.calibration.intrinsics); ``auto``
#: lets the views choose.
DISTORTION_MODELS = ("none", "k1", "k1k2", "k1k2p", "k1k2k3", "k1k2pk3")
MEDIUM_KINDS = ("air", "flat", "cylinder")
#: The target keys of one kind only.
KIND_KEYS = {"marker_m": "charuco", "dictionary": "charuco", "dot_diameter_m": "dots"}


@dataclass(frozen=True)
class Target:
    """A planar calibration target: its kind and geometry, as printed.

    The target's frame: origin at its first corner (chessboard, ChArUco) or dot, x along
    its first row, y down its first column, z into the target (OpenCV's object points).
    """

    kind: str = key("the kind of target", check=OneOf(TARGET_KINDS))
    size: tuple[int, int] = key(
        "chessboard: inner corners [per row, per column]; charuco: squares [across, down]; "
        "dots: dots [per row, per column]",
        check=Vector("[across, down]", Integer(2, 200), whole=True),
    )
    pitch_m: float = key(
        "side of a square (chessboard, charuco) or dot spacing (dots)", unit="m", check=Positive()
    )
    marker_m: float | None = key(
        "side of an ArUco marker (charuco only)", unit="m", check=Positive(), default=None
    )
    dictionary: str | None = key(
        "the ArUco dictionary (charuco only)", check=OneOf(ARUCO_DICTIONARIES), default=None
    )
    dot_diameter_m: float | None = key(
        "diameter of a dot (dots only)", unit="m", check=Positive(), default=None
    )
    margin_m: float | None = key(
        "white border around the pattern (default: one pitch)",
        unit="m",
        check=Positive(),
        default=None,
    )

    def __post_init__(self):
        check_keys(self, "target.")
        for name, kind in KIND_KEYS.items():
            given = getattr(self, name) is not None
            if kind == self.kind and not given:
                raise ValueError(f"target.{name}: required for kind {kind!r}")
            if kind != self.kind and given:
                raise ValueError(f"target.{name}: only for kind {kind!r}")
        if self.kind == "charuco" and not self.marker_m < self.pitch_m:
            raise ValueError(
                f"target.marker_m = {self.marker_m!r}: must be < pitch_m = {self.pitch_m!r} m"
            )
        if self.kind == "dots" and not self.dot_diameter_m < self.pitch_m:
            raise ValueError(
                f"target.dot_diameter_m = {self.dot_diameter_m!r}: must be < pitch_m = "
                f"{self.pitch_m!r} m"
            )

    @property
    def margin(self) -> float:
        """The border around the pattern (m)."""
        return self.pitch_m if self.margin_m is None else self.margin_m

    def charuco_board(self):
        """The ``cv2.aruco.CharucoBoard`` of a ChArUco target (OpenCV loaded on call)."""
        import cv2

        if self.kind != "charuco":
            raise ValueError(f"target.kind = {self.kind!r}: not a ChArUco board")
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(tuple(self.size), self.pitch_m, self.marker_m, dictionary)


@dataclass(frozen=True)
class Medium:
    """What lies between a camera and the spheres (air: nothing to refract).

    ``flat``: planar interfaces (Maas's multimedia model, as OpenPTV uses it): air, then
    glass of thickness ``glass_m`` (0: a free surface), then the liquid; the first interface
    passes through ``point_m`` with ``normal`` pointing away from the camera.
    ``cylinder``: a glass tube of inner radius ``inner_radius_m`` and wall ``glass_m``
    about the line through ``point_m`` along ``normal`` (its axis), filled with liquid.
    The ``*_sigma`` keys are the lab's uncertainty of each value (1σ), carried into the
    positions' error bars.
    """

    kind: str = key("air, flat or cylinder", check=OneOf(MEDIUM_KINDS), default="air")
    point_m: tuple[float, float, float] | None = key(
        "flat: a point of the first (air) interface; cylinder: a point of the axis",
        unit="m",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    normal: tuple[float, float, float] | None = key(
        "flat: the interfaces' normal, away from the camera; cylinder: the axis direction",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    glass_m: float = key(
        "thickness of the glass (flat: 0 for a free surface)",
        unit="m",
        check=Between(0, 1),
        default=0.0,
    )
    inner_radius_m: float | None = key(
        "inner radius of the glass (cylinder only)", unit="m", check=Positive(), default=None
    )
    glass_index: float = key("refractive index of the glass", check=Between(1, 3), default=1.52)
    liquid_index: float = key("refractive index of the liquid", check=Between(1, 3), default=1.0)
    point_sigma_m: float = key(
        "1σ of the interface's (flat) or axis's (cylinder) position along its normal or "
        "towards the camera",
        unit="m",
        check=Between(0, 1),
        default=0.0,
    )
    glass_sigma_m: float = key("1σ of glass_m", unit="m", check=Between(0, 1), default=0.0)
    glass_index_sigma: float = key("1σ of glass_index", check=Between(0, 1), default=0.0)
    liquid_index_sigma: float = key("1σ of liquid_index", check=Between(0, 1), default=0.0)

    def __post_init__(self):
        check_keys(self, "medium.")
        if self.kind == "air":
            return
        for name in ("point_m", "normal"):
            if getattr(self, name) is None:
                raise ValueError(f"medium.{name}: required for kind {self.kind!r}")
        if not math.hypot(*self.normal) > 0:
            raise ValueError(f"medium.normal = {self.normal!r}: must be a non-zero 3-vector")
        if self.kind == "cylinder":
            if self.inner_radius_m is None:
                raise ValueError("medium.inner_radius_m: required for kind 'cylinder'")
            if not self.glass_m > 0:
                raise ValueError("medium.glass_m: a cylinder's wall must be > 0 m")
        elif self.inner_radius_m is not None:
            raise ValueError("medium.inner_radius_m: only for kind 'cylinder'")


@dataclass(frozen=True)
class WorldView:
    """A further view of the target in the vessel at another known place
    (``[[cameras.NAME.world_views]]``); its axes default to the camera's ``world_x_axis``
    and ``world_y_axis``."""

    image: str = key("the image of the target there (relative path)")
    origin_m: tuple[float, float, float] = key(
        "world position of the target's origin in this view",
        unit="m",
        check=Vector("[x, y, z]", Finite()),
    )
    x_axis: tuple[float, float, float] | None = key(
        "world direction of the target's x axis (default: the camera's world_x_axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    y_axis: tuple[float, float, float] | None = key(
        "world direction of the target's y axis (default: the camera's world_y_axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )

    def __post_init__(self):
        check_keys(self, "world_views[].")


def unit_axes(x, y, where: str):
    """(x, y) made unit vectors; ValueError naming ``where`` when either is zero or they are
    not at right angles within 6 degrees."""
    out = []
    for v, name in ((x, "x"), (y, "y")):
        norm = math.sqrt(sum(c * c for c in v))
        if not norm > 0:
            raise ValueError(f"{where}: the {name} axis must not be zero")
        out.append(tuple(c / norm for c in v))
    if abs(sum(a * b for a, b in zip(*out, strict=True))) > 0.1:
        raise ValueError(
            f"{where}: the x axis {tuple(x)!r} and the y axis {tuple(y)!r} must be at right "
            "angles (within 6 degrees)"
        )
    return tuple(out)


@dataclass(frozen=True)
class CalibrationCamera:
    """One camera's views of the target (``[cameras.NAME]``) and its medium.

    ``world_x_axis`` and ``world_y_axis`` are the world directions of the target's x and y
    axes where it lies in the vessel (made orthonormal, y kept in the plane of the two);
    they default to the camera's nominal image axes (docs/architecture.md: side column = +x,
    row = −z; top column = +x, row = −y), the target facing the camera.
    """

    name: str = key("'side' or 'top' (the table's name)", check=OneOf(tuple(CAMERA_BASES)))
    intrinsics: str = key(
        "images of the target held in air (a glob such as 'side/*.png') or a video file, "
        "relative to the calibration folder"
    )
    world: str = key("an image of the target placed in the vessel (relative path)")
    world_origin_m: tuple[float, float, float] = key(
        "world position of the target's origin where it lies in the vessel",
        unit="m",
        check=Vector("[x, y, z]", Finite()),
        default=(0.0, 0.0, 0.0),
    )
    world_x_axis: tuple[float, float, float] | None = key(
        "world direction of the target's x axis (default: the camera's column axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    world_y_axis: tuple[float, float, float] | None = key(
        "world direction of the target's y axis (default: the camera's row axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    distortion: str = key(
        "the distortion model: 'auto' (the views choose, docs/calibration.md) or one of "
        + ", ".join(DISTORTION_MODELS),
        check=OneOf(("auto", *DISTORTION_MODELS)),
        default="auto",
    )
    video_step: int = key(
        "with a video: every video_step-th frame is a view", check=Integer(1), default=10
    )
    medium: Medium = key(
        "[cameras.NAME.medium]: between the camera and the spheres", default=Medium()
    )
    world_views: tuple[WorldView, ...] = key(
        "[[cameras.NAME.world_views]]: further views of the target in the vessel, each at "
        "a known place; at other depths they fix the camera's tilt, which one flat view "
        "leaves loose (docs/calibration.md)",
        default=(),
    )

    def __post_init__(self):
        if self.name not in CAMERA_BASES:
            raise ValueError(f"camera name = {self.name!r}: must be one of {sorted(CAMERA_BASES)}")
        check_keys(self, f"cameras.{self.name}.")
        self.placements()

    def target_axes(self):
        """The target's (x, y) axes in the world, unit vectors, as given or by default."""
        col, row, _ = CAMERA_BASES[self.name]
        x = col if self.world_x_axis is None else self.world_x_axis
        y = row if self.world_y_axis is None else self.world_y_axis
        return unit_axes(x, y, f"cameras.{self.name}: world_x_axis, world_y_axis")

    def placements(self):
        """Every view of the target in the vessel: (image, origin, x axis, y axis), ``world``
        first, then ``world_views``."""
        x, y = self.target_axes()
        out = [(self.world, tuple(self.world_origin_m), x, y)]
        for k, v in enumerate(self.world_views):
            axes = unit_axes(
                x if v.x_axis is None else v.x_axis,
                y if v.y_axis is None else v.y_axis,
                f"cameras.{self.name}.world_views[{k}]",
            )
            out.append((v.image, tuple(v.origin_m), *axes))
        return out


@dataclass(frozen=True)
class CalibrationSetup:
    """The contents of ``calibration.toml``."""

    schema_version: int = key(f"the file format's version: {SCHEMA_VERSION}")
    target: Target = key("[target]: the calibration target")
    cameras: tuple[CalibrationCamera, ...] = key("[cameras.side], [cameras.top]: the views")
    max_rms_px: float = key(
        "the largest reprojection RMS accepted (in air and in the vessel); above it "
        "calibrate fails",
        unit="px",
        check=Positive(),
        default=0.5,
    )

    def __post_init__(self):
        if self.schema_version != SCHEMA_VERSION:
            raise ValueError(
                f"schema_version = {self.schema_version!r}: this sedtrack reads version "
                f"{SCHEMA_VERSION}"
            )
        check_keys(self)
        if not self.cameras:
            raise ValueError("cameras: name at least one camera ('side' or 'top')")

    def camera(self, name: str) -> CalibrationCamera:
        """The camera called ``name``."""
        for cam in self.cameras:
            if cam.name == name:
                return cam
        raise ValueError(
            f"calibration has no camera {name!r} (has {[c.name for c in self.cameras]})"
        )


def calibration_toml(setup: CalibrationSetup) -> str:
    """The text of ``calibration.toml`` (absent values left out)."""
    data = drop_none(asdict(setup))
    data["cameras"] = {c.pop("name"): c for c in data["cameras"]}
    return "# sedtrack calibration folder: target, views and vessel (SI units).\n" + tomli_w.dumps(
        data
    )


def write_calibration_setup(folder: str | Path, setup: CalibrationSetup) -> Path:
    """Write ``folder/calibration.toml`` atomically; return its path."""
    return io.write_text(Path(folder) / CALIBRATION_TOML, calibration_toml(setup))


def read_calibration_setup(folder: str | Path) -> CalibrationSetup:
    """Read ``folder/calibration.toml`` (layout: module docstring); errors name the file
    and the key."""
    path = Path(folder) / CALIBRATION_TOML
    data = load_toml(path, f"{folder}: no {CALIBRATION_TOML} (not a calibration folder)")

    return build(
        CalibrationSetup,
        data,
        str(path),
        nested={
            "target": lambda v, w: build(Target, v, w),
            "cameras": camera_tables(
                CalibrationCamera,
                {
                    "medium": lambda m, w: build(Medium, m, w),
                    "world_views": list_of(lambda v, w: build(WorldView, v, w)),
                },
            ),
        },
    )


# --------------------------------------------------------------------------- the camera file

#: The parameters of a calibrated camera, in the order of its covariance: intrinsics (px),
#: distortion, the pose (rotation vector, rad; translation, m), and the medium's four
#: uncertain values (shift of its interface or axis, m; glass thickness, m; indices).
PARAMS = (
    "fx",
    "fy",
    "cx",
    "cy",
    "k1",
    "k2",
    "p1",
    "p2",
    "k3",
    "rx",
    "ry",
    "rz",
    "tx",
    "ty",
    "tz",
    "medium_shift_m",
    "glass_m",
    "glass_index",
    "liquid_index",
)


@dataclass(frozen=True)
class CameraRecord:
    """One calibrated camera as :data:`sedtrack.files.names.CAMERAS_FILE` stores it.

    ``params`` holds the values of :data:`PARAMS` (the medium's: the shift of its interface
    or axis from ``medium.point_m``, then ``medium``'s thickness and indices) and
    ``covariance`` their 19 × 19 covariance;
    ``rms_px`` the reprojection RMS of the views in air, ``world_rms_px`` of the views in
    the vessel; ``model`` the distortion model.  The pose maps world to camera,
    x_cam = R(r) x_world + t (OpenCV's).
    """

    name: str
    image_size: tuple[int, int]
    model: str
    params: tuple[float, ...]
    covariance: tuple[tuple[float, ...], ...]
    rms_px: float
    world_rms_px: float
    views: int
    medium: Medium

    def __post_init__(self):
        n = len(PARAMS)
        if (
            len(self.params) != n
            or len(self.covariance) != n
            or any(len(r) != n for r in self.covariance)
        ):
            raise ValueError(
                f"camera {self.name}: params and covariance must have {n} values "
                f"({', '.join(PARAMS)})"
            )
        if not all(math.isfinite(v) for v in self.params):
            raise ValueError(f"camera {self.name}: params must be finite, got {self.params}")


def cameras_toml(records) -> str:
    """The text of the camera file: one table per camera (:class:`CameraRecord`)."""
    data = {"schema_version": SCHEMA_VERSION, "parameters": list(PARAMS)}
    for r in records:
        d = drop_none(asdict(r))
        d.pop("name")
        data[r.name] = d
    return "# sedtrack calibration: cameras (written by sedtrack calibrate).\n" + tomli_w.dumps(
        data
    )


def write_cameras(path: str | Path, records) -> Path:
    """Write the camera file atomically; return its path."""
    return io.write_text(Path(path), cameras_toml(records))


def read_cameras(path: str | Path) -> dict[str, CameraRecord]:
    """The cameras of a camera file, by name; errors name the file and what is wrong."""
    path = Path(path)
    data = load_toml(path, f"{path}: no such camera file (run sedtrack calibrate {path.parent})")
    if data.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(f"{path}: schema_version must be {SCHEMA_VERSION}")
    if tuple(data.get("parameters", ())) != PARAMS:
        raise ValueError(f"{path}: parameters must be {list(PARAMS)}")
    out = {}
    for name in sorted(set(data) - {"schema_version", "parameters"}):
        if name not in CAMERA_BASES:
            raise ValueError(f"{path}: unknown camera {name!r}; valid: {sorted(CAMERA_BASES)}")
        d = dict(data[name])
        try:
            medium = build(Medium, d.pop("medium", {}), f"{path}: {name}.medium")
            d["image_size"] = tuple(d["image_size"])
            d["params"] = tuple(float(v) for v in d["params"])
            d["covariance"] = tuple(tuple(float(v) for v in row) for row in d["covariance"])
            out[name] = CameraRecord(name=name, medium=medium, **d)
        except (KeyError, TypeError) as err:
            raise ValueError(f"{path}: camera {name}: {err}") from err
    if not out:
        raise ValueError(f"{path}: no camera in the file")
    return out
