"""Scene files: what to simulate, in SI units.

A *scene* (``scene.toml``) describes a synthetic experiment completely: fluid, the
heavy and the light sphere, how they move (:mod:`sedtrack.scenes.motion`), the cameras and
the effects each camera shows (defined here, applied by :mod:`sedtrack.scenes.render`, which
this module does not import).  ``sedtrack simulate`` turns it into an *experiment
folder*, whose ``experiment.toml`` holds only what a lab would record
(:func:`experiment_from_scene`; the file itself is :mod:`sedtrack.files.experiment`).

Scene file (complete examples: ``data_samples/*.toml``)::

    schema_version = 1
    kind = "pair"                 # pair | plane | inverted-pair
    seed = 1                      # seeds every effect's own random stream
    duration_s = 2.0
    video = "ffv1"                # lossless: "ffv1" (.mkv) or "png" (a folder of frames)
    [fluid]                       # density and a viscosity, or a table against temperature
    [heavy]  [light]              # radius, density, grey level, markers, roughness, friction
    [motion]                      # pair: PrescribedPath (knots), ContactPath with
                                  # model = "contact" or EncounterPath with
                                  # model = "encounter"; plane: PlaneFall; inverted-pair:
                                  # InvertedPairFall (sedtrack.scenes.motion; keys = fields)
    [background]                  # grey level (and the plane's, for kind = "plane")
    [cameras.side]  [cameras.top] # resolution, frame rate, scale, centre, offset, effects
                                  # = [{ kind = "noise", sigma = 3 }, ...] (EFFECTS)

Every table is checked on reading: an unknown key is refused with the list of valid
keys, a missing key or a bad value is refused with the key, the value and the allowed
range, and physically impossible scenes (overlapping spheres, λ²γ ≥ 1, sizes ≤ 0, a
sphere lighter than the fluid) are refused with the reason.

Frames (docs/architecture.md): world z up, gravity −z.  ``side`` looks along +y (column =
+x, row = −z); ``top`` looks down −z (column = +x, row = −y).  Both are orthographic,
column = (w − 1)/2 + sx·(p − centre)·col_axis, row = (h − 1)/2 + sy·(p − centre)·row_axis,
unless a camera names ``pinhole_distance_m`` (:class:`CameraSpec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sedtrack.files import units
from sedtrack.files.experiment import (
    CAMERA_BASES,
    MARKER_KINDS,
    SCENE_KINDS,
    SCHEMA_VERSION,
    Experiment,
    ExperimentCamera,
    ExperimentFluid,
    ExperimentSphere,
    camera_tables,
    check_header,
)
from sedtrack.files.names import CALIBRATION_FOLDER, CAMERAS_FILE
from sedtrack.files.toml_schema import (
    Between,
    Finite,
    Integer,
    OneOf,
    Positive,
    Vector,
    build,
    check_keys,
    in_range,
    key,
    list_of,
    load_toml,
    positive,
)
from sedtrack.scenes import optics
from sedtrack.scenes.motion import (
    ContactPath,
    EncounterPath,
    InvertedPairFall,
    PlaneFall,
    PrescribedPath,
    Trajectory,
)
from sedtrack.scenes.target_views import CalibrationViews, calibration_views_from_dict

VIDEO_FORMATS = ("ffv1", "png")

# --------------------------------------------------------------------------- parts


@dataclass(frozen=True)
class ViscosityTable:
    """Dynamic viscosity against temperature, interpolated linearly in ln μ."""

    temperature_C: tuple[float, ...] = key("temperatures, increasing", unit="°C")
    viscosity_Pa_s: tuple[float, ...] = key(
        "dynamic viscosity at each temperature, > 0", unit="Pa s"
    )

    def __post_init__(self):
        t, mu = self.temperature_C, self.viscosity_Pa_s
        if len(t) < 2 or len(t) != len(mu):
            raise ValueError(
                "viscosity_table: temperature_C and viscosity_Pa_s need the same "
                f"length ≥ 2, got {len(t)} and {len(mu)}"
            )
        if any(b <= a for a, b in zip(t, t[1:], strict=False)):
            raise ValueError(f"viscosity_table.temperature_C = {t!r}: must be increasing")
        for m in mu:
            positive("viscosity_table.viscosity_Pa_s entry", m, "Pa s")

    def at(self, temperature_C: float) -> float:
        """μ at ``temperature_C`` (inside the table's range); at a node, the node's value
        exactly (exp of the interpolated ln μ would round it in the last digit)."""
        in_range(
            "fluid.temperature_C",
            temperature_C,
            self.temperature_C[0],
            self.temperature_C[-1],
            "°C (the viscosity table's range)",
        )
        if temperature_C in self.temperature_C:
            return float(self.viscosity_Pa_s[self.temperature_C.index(temperature_C)])
        return float(
            np.exp(np.interp(temperature_C, self.temperature_C, np.log(self.viscosity_Pa_s)))
        )


@dataclass(frozen=True)
class Fluid:
    """The liquid: density, temperature, and a viscosity or a table against temperature."""

    density_kg_m3: float = key("density of the liquid", unit="kg/m³", check=Positive())
    temperature_C: float | None = key(
        "temperature (needed with a viscosity_table)",
        unit="°C",
        check=Between(-50, 300),
        default=None,
    )
    viscosity_Pa_s: float | None = key(
        "dynamic viscosity (give it or a viscosity_table)",
        unit="Pa s",
        check=Positive(),
        default=None,
    )
    viscosity_table: ViscosityTable | None = key(
        "{ temperature_C = [...], viscosity_Pa_s = [...] }: viscosity against temperature, "
        "interpolated linearly in ln μ",
        default=None,
    )

    def __post_init__(self):
        check_keys(self, "fluid.")
        if (self.viscosity_Pa_s is None) == (self.viscosity_table is None):
            raise ValueError("fluid: give exactly one of viscosity_Pa_s and viscosity_table")
        if self.viscosity_table is not None:
            if self.temperature_C is None:
                raise ValueError("fluid: a viscosity_table needs temperature_C")
            self.viscosity_table.at(self.temperature_C)

    @property
    def viscosity(self) -> float:
        """Dynamic viscosity μ at the fluid's temperature (Pa s)."""
        if self.viscosity_Pa_s is not None:
            return float(self.viscosity_Pa_s)
        return self.viscosity_table.at(self.temperature_C)


@dataclass(frozen=True)
class Roughness:
    """Bump heights (m) and the angle between neighbouring large bumps (degrees).

    Used by the contact model (:class:`sedtrack.scenes.motion.ContactPath` and
    :class:`sedtrack.scenes.motion.EncounterPath`, on the heavy sphere, which carries the bumps
    in the paper's model); other motions ignore it.
    """

    small_m: float = key("height δS of the small bumps", unit="m", check=Positive())
    large_m: float | None = key(
        "height δL of the large bumps (> small_m; with spacing_deg)", unit="m", default=None
    )
    spacing_deg: float | None = key(
        "angle ΦL between neighbouring large bumps",
        unit="degrees",
        check=Between(1e-3, 180),
        default=None,
    )

    def __post_init__(self):
        check_keys(self, "roughness.")
        if (self.large_m is None) != (self.spacing_deg is None):
            raise ValueError("roughness: large_m and spacing_deg go together")
        if self.large_m is not None and not self.large_m > self.small_m:
            raise ValueError(
                f"roughness.large_m = {self.large_m!r}: must be > small_m = {self.small_m!r}"
            )


@dataclass(frozen=True)
class Marker:
    """A mark painted on a sphere; it turns with the sphere's rotation angle φ.

    Directions on the sphere are measured in the plane of motion: angle α from up (+z),
    positive in the sense of positive rotation (about n, towards −e, e the plane's
    horizontal direction), so a mark at α shows at α + φ.

    ``stripe``: the great circle through the rotation axis n and the direction α, of full
    angular width ``width_deg``.  ``dot``: a cap of angular radius ``radius_deg`` centred
    at α, lifted ``elevation_deg`` out of the plane of motion towards n.  ``level``
    multiplies the sphere's grey level where the mark is painted.
    """

    kind: str = key("the kind of mark", check=OneOf(MARKER_KINDS))
    angle_deg: float = key(
        "direction α of the mark from up, in the plane of motion", unit="degrees", default=0.0
    )
    width_deg: float = key(
        "full angular width of a stripe", unit="degrees", check=Between(0.1, 90), default=12.0
    )
    radius_deg: float = key(
        "angular radius of a dot", unit="degrees", check=Between(0.1, 90), default=12.0
    )
    elevation_deg: float = key(
        "a dot's lift out of the plane of motion towards its normal",
        unit="degrees",
        check=Between(-90, 90),
        default=0.0,
    )
    level: float = key(
        "factor on the sphere's grey level where the mark is painted",
        check=Between(0, 10),
        default=0.3,
    )

    def __post_init__(self):
        if self.kind not in MARKER_KINDS:
            raise ValueError(f"marker kind = {self.kind!r}: must be one of {MARKER_KINDS}")
        check_keys(self, "marker.")


@dataclass(frozen=True)
class Sphere:
    """One sphere: size, density, grey level, markers, and (for the model) roughness."""

    radius_m: float = key("radius", unit="m", check=Positive())
    density_kg_m3: float = key("density", unit="kg/m³", check=Positive())
    grey: float = key(
        "grey level of the sphere", unit="grey levels", check=Between(0, 255), default=220.0
    )
    markers: tuple[Marker, ...] = key("[[heavy.markers]]: marks painted on it", default=())
    roughness: Roughness | None = key(
        "{ small_m, large_m, spacing_deg }: its bumps (the heavy sphere's, for the contact model)",
        default=None,
    )
    friction: float | None = key(
        "Coulomb friction coefficient μf of its contacts (the heavy sphere's, for the contact "
        "model)",
        check=Between(0, 10),
        default=None,
    )

    def __post_init__(self):
        check_keys(self)


@dataclass(frozen=True)
class Background:
    """Grey levels of the background and, in the side view of kind ``plane``, the plane."""

    grey: float = key(
        "grey level of the background", unit="grey levels", check=Between(0, 255), default=20.0
    )
    plane_grey: float = key(
        "grey level of the plane (side view of kind plane)",
        unit="grey levels",
        check=Between(0, 255),
        default=120.0,
    )

    def __post_init__(self):
        check_keys(self, "background.")


# --------------------------------------------------------------------------- effects
# What each camera may show (sedtrack.scenes.render applies them), named in a scene file.

#: Lossy FourCCs this OpenCV build writes, and the file suffix each goes in.
LOSSY_CODECS = {"mp4v": ".mp4", "MJPG": ".avi"}


@dataclass(frozen=True)
class Shading:
    """Lambertian shading of the spheres: ambient + (1 − ambient)·max(n·l, 0).

    ``light`` is the direction towards the light in the world frame (z up).
    """

    light: tuple[float, float, float] = key(
        "direction towards the light in the world frame (z up), not zero",
        check=Vector("[x, y, z]", Finite()),
        default=(0.0, -1.0, 1.0),
    )
    ambient: float = key("ambient fraction of the light", check=Between(0.0, 1.0), default=0.4)

    def __post_init__(self):
        check_keys(self, "shading.")
        if not float(np.linalg.norm(self.light)) > 0:
            raise ValueError(f"shading.light = {self.light!r}: must be a non-zero 3-vector")


@dataclass(frozen=True)
class Noise:
    """Additive Gaussian sensor noise of standard deviation ``sigma`` grey levels."""

    sigma: float = key("standard deviation", unit="grey levels", check=Positive(), default=2.0)

    def __post_init__(self):
        check_keys(self, "noise.")


@dataclass(frozen=True)
class Blur:
    """Gaussian optical blur of standard deviation ``sigma_px`` pixels."""

    sigma_px: float = key("standard deviation", unit="px", check=Between(0, 20, "(]"), default=1.0)

    def __post_init__(self):
        check_keys(self, "blur.")


@dataclass(frozen=True)
class Vignetting:
    """Brightness falling off as 1 − strength·(ρ/ρ_corner)², ρ the distance from the centre."""

    strength: float = key("fall-off at the corners", check=Between(0, 1, "()"), default=0.3)

    def __post_init__(self):
        check_keys(self, "vignetting.")


@dataclass(frozen=True)
class Interlacing:
    """Two fields a half frame period apart; ``field_order`` 'top' puts even rows first."""

    field_order: str = key(
        "which field comes first",
        check=OneOf(("top", "bottom"), "'top' or 'bottom'"),
        default="top",
    )

    def __post_init__(self):
        check_keys(self, "interlacing.")


@dataclass(frozen=True)
class PixelAspect:
    """Non-square pixels: the column scale is ``ratio`` times the row scale."""

    ratio: float = key("column scale over row scale", check=Between(0.25, 4), default=0.9)

    def __post_init__(self):
        check_keys(self, "pixel_aspect.")


@dataclass(frozen=True)
class LossyCodec:
    """Write the video with a lossy codec (FourCC ``codec``) instead of lossless FFV1."""

    codec: str = key("FourCC of the codec", check=OneOf(tuple(LOSSY_CODECS)), default="mp4v")
    bitrate_kbps: float | None = key(
        "the encoder's target bit rate (None: the codec's default)",
        unit="kbit/s",
        check=Positive(),
        default=None,
    )

    def __post_init__(self):
        check_keys(self, "lossy_codec.")


@dataclass(frozen=True)
class DroppedFrames:
    """Each frame is lost, independently, with ``probability``."""

    probability: float = key("chance that a frame is lost", check=Between(0, 1, "()"), default=0.02)

    def __post_init__(self):
        check_keys(self, "dropped_frames.")


@dataclass(frozen=True)
class Gradient:
    """Uneven backlight: brightness times 1 + strength·u, u running from −1 to 1 across
    the frame along the direction ``angle_deg`` (0: left to right, 90: top to bottom)."""

    strength: float = key(
        "brightness change from the centre to the edge", check=Between(0, 1, "()"), default=0.3
    )
    angle_deg: float = key(
        "direction of the increase", unit="degrees", check=Between(-360, 360), default=0.0
    )

    def __post_init__(self):
        check_keys(self, "gradient.")


@dataclass(frozen=True)
class Clutter:
    """Static marks in front of the spheres (a vessel's graduation lines): horizontal
    bars ``width_px`` high every ``spacing_px`` rows from row ``first_px``, over the left
    ``length`` fraction of the columns, of grey level ``grey``, drawn with exact row
    coverage before the blur."""

    spacing_px: float = key(
        "rows between marks", unit="px", check=Between(2, 10000, "(]"), default=40.0
    )
    width_px: float = key("height of a mark", unit="px", check=Between(0, 100, "(]"), default=1.5)
    grey: float = key(
        "grey level of the marks", unit="grey levels", check=Between(0, 255), default=60.0
    )
    first_px: float = key(
        "row of the first mark's top edge", unit="px", check=Between(0, 10000), default=10.0
    )
    length: float = key(
        "fraction of the columns the marks span", check=Between(0, 1, "(]"), default=0.6
    )

    def __post_init__(self):
        check_keys(self, "clutter.")


@dataclass(frozen=True)
class Highlight:
    """A specular highlight on each sphere: a Gaussian spot of ``strength`` grey levels
    (added, then clipped at 255) and standard deviation ``size`` radii, centred
    ``offset`` radii up and left of the image's centre."""

    strength: float = key(
        "peak brightness added", unit="grey levels", check=Between(0, 255, "(]"), default=80.0
    )
    size: float = key(
        "spot standard deviation over the radius", check=Between(0, 1, "(]"), default=0.12
    )
    offset: float = key(
        "distance of the spot from the centre over the radius", check=Between(0, 1), default=0.4
    )

    def __post_init__(self):
        check_keys(self, "highlight.")


@dataclass(frozen=True)
class Shake:
    """Camera shake: each frame's whole image moved by (dx, dy), a random walk of
    Gaussian steps of ``sigma_px`` per frame in each direction, pulled back towards the
    start by ``return_rate`` of its offset each frame (a hand drifts but stays aimed).
    The offsets go to truth_frames.csv (``shake_dx_px``, ``shake_dy_px``)."""

    sigma_px: float = key(
        "standard deviation of a frame's step", unit="px", check=Between(0, 50, "(]"), default=1.0
    )
    return_rate: float = key(
        "fraction of the offset taken back each frame", check=Between(0, 1), default=0.05
    )

    def __post_init__(self):
        check_keys(self, "shake.")


@dataclass(frozen=True)
class Cylinder:
    """Seen through a liquid-filled cylindrical vessel whose axis is vertical in the
    image at column ``axis_px`` (None: the middle column): the spheres' images are
    magnified ``magnification`` times across the axis (their centres' distance from the
    axis and their width), not along it: the image a tracker sees, in one number.
    Orthographic cameras only; a pinhole camera's ``glass_cylinder`` (the optics
    effects, where present) traces the refraction itself."""

    magnification: float = key(
        "magnification across the axis", check=Between(0.25, 4), default=1.26
    )
    axis_px: float | None = key("the axis's image column", unit="px", check=Finite(), default=None)

    def __post_init__(self):
        check_keys(self, "cylinder.")


#: Effect name in a scene file → its class.
EFFECTS = {
    "shading": Shading,
    "noise": Noise,
    "blur": Blur,
    "vignetting": Vignetting,
    "interlacing": Interlacing,
    "pixel_aspect": PixelAspect,
    "lossy_codec": LossyCodec,
    "dropped_frames": DroppedFrames,
    "gradient": Gradient,
    "clutter": Clutter,
    "highlight": Highlight,
    "shake": Shake,
    "cylinder": Cylinder,
    **optics.EFFECTS,  # a real camera: distortion, tilt, the vessel (sedtrack.scenes.optics)
}


def effect_name(effect) -> str:
    """The scene-file name of an effect instance."""
    return next(k for k, v in EFFECTS.items() if isinstance(effect, v))


# --------------------------------------------------------------------------- cameras


@dataclass(frozen=True)
class CameraSpec:
    """One camera: ``side`` or ``top``, orthographic unless ``pinhole_distance_m`` is given
    (then the focal length in pixels is scale × distance).  Its keys: docs/files.md."""

    name: str = key("'side' or 'top' (the table's name)", check=OneOf(tuple(CAMERA_BASES)))
    resolution: tuple[int, int] = key(
        "frame size [width, height]",
        unit="px",
        check=Vector("[width, height]", Integer(8, 8192), whole=True),
    )
    frame_rate_hz: float = key(
        "frames per second (29.97 allowed)", unit="Hz", check=Between(0.1, 1e5)
    )
    scale_px_per_m: float = key(
        "pixels per metre along rows; columns get pixel_aspect's ratio times more",
        unit="px/m",
        check=Positive(),
    )
    centre_m: tuple[float, float, float] = key(
        "the world point imaged at the frame centre ((w − 1)/2, (h − 1)/2)",
        unit="m",
        check=Vector("[x, y, z]", Finite()),
        default=(0.0, 0.0, 0.0),
    )
    time_offset_s: float = key(
        "scene time of the camera's frame 0", unit="s", check=Finite(), default=0.0
    )
    effects: tuple = key(
        "the effects this camera shows, only those: [{ kind = NAME, … }, …] (the tables below)",
        default=(),
    )
    pinhole_distance_m: float | None = key(
        "a pinhole camera whose optical centre sits this far from centre_m along the view axis; "
        "scale_px_per_m is then the magnification in the plane through centre_m (absent: "
        "orthographic)",
        unit="m",
        check=Positive(),
        default=None,
    )

    def __post_init__(self):
        if self.name not in CAMERA_BASES:
            raise ValueError(f"camera name = {self.name!r}: must be one of {sorted(CAMERA_BASES)}")
        check_keys(self, f"cameras.{self.name}.")
        names = [effect_name(e) for e in self.effects]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"cameras.{self.name}.effects: {dup} named more than once")
        optics.check_camera(self)

    def effect(self, cls):
        """The effect of class ``cls`` if named, else None."""
        return next((e for e in self.effects if isinstance(e, cls)), None)

    @property
    def scale_xy(self) -> tuple[float, float]:
        """(column, row) scale in px/m, with the pixel aspect applied."""
        pa = self.effect(PixelAspect)
        return (self.scale_px_per_m * (pa.ratio if pa else 1.0), float(self.scale_px_per_m))

    def camera_frame(self, points: np.ndarray) -> np.ndarray:
        """World points (…, 3) in camera coordinates (column axis, row axis, view axis),
        relative to ``centre_m`` (orthographic) or to the optical centre (pinhole)."""
        col_ax, row_ax, toward = (np.asarray(b) for b in CAMERA_BASES[self.name])
        d = np.asarray(points, dtype=float) - np.asarray(self.centre_m)
        q = np.stack([d @ col_ax, d @ row_ax, -(d @ toward)], axis=-1)
        if self.pinhole_distance_m is not None:
            q[..., 2] += self.pinhole_distance_m
        return q

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(column, row, depth) of world points (…, 3); depth grows away from the camera.

        Pinhole: the point's own perspective image (a sphere's image centre differs).
        """
        q = self.camera_frame(points)
        sx, sy = self.scale_xy
        w, h = self.resolution
        lateral = 1.0
        if self.pinhole_distance_m is not None:
            lateral = self.pinhole_distance_m / q[..., 2]
        return (
            (w - 1) / 2 + sx * q[..., 0] * lateral,
            (h - 1) / 2 + sy * q[..., 1] * lateral,
            q[..., 2],
        )

    def frame_times(self, duration_s: float) -> np.ndarray:
        """Scene times offset + k/fps of frames k = 0 … ⌊duration·fps⌋ (s)."""
        n = int(math.floor(duration_s * self.frame_rate_hz + 1e-9)) + 1
        return self.time_offset_s + np.arange(n) / self.frame_rate_hz

    def field_times(self, duration_s: float) -> np.ndarray:
        """(n_frames, n_fields) scene times of the fields: interlacing adds t + 1/(2 fps)."""
        t = self.frame_times(duration_s)[:, None]
        if self.effect(Interlacing) is None:
            return t
        return np.hstack([t, t + 0.5 / self.frame_rate_hz])

    def in_camera_basis(self, v) -> tuple[float, float, float]:
        """A world direction expressed in (column, row, towards camera) components."""
        return tuple(float(np.dot(v, b)) for b in CAMERA_BASES[self.name])


# --------------------------------------------------------------------------- scene


@dataclass(frozen=True)
class Scene:
    """A whole synthetic experiment; validated as a whole on construction."""

    kind: str = key("the kind of experiment", check=OneOf(SCENE_KINDS))
    duration_s: float = key("length of the recording", unit="s", check=Between(1e-6, 1e5))
    fluid: Fluid = key("[fluid]: the liquid")
    heavy: Sphere = key("[heavy]: sphere 1, the one with the larger Stokes velocity")
    motion: PrescribedPath | ContactPath | EncounterPath | PlaneFall | InvertedPairFall = key(
        "[motion]: how the spheres move (the tables below, by kind)"
    )
    cameras: tuple[CameraSpec, ...] = key("[cameras.side], [cameras.top]: the views")
    light: Sphere | None = key("[light]: sphere 2 (kinds pair and inverted-pair)", default=None)
    seed: int = key("seeds every effect's own random stream", check=Integer(0), default=0)
    video: str = key(
        "how lossless video is written: 'ffv1' (NAME.mkv) or 'png' (a folder of frames)",
        check=OneOf(VIDEO_FORMATS),
        default="ffv1",
    )
    background: Background = key("[background]: grey levels", default=Background())
    calibration: CalibrationViews | None = key(
        "[calibration]: calibration target views to draw through the cameras into the "
        "folder's calibration/ (docs/calibration.md); absent: none",
        default=None,
    )
    schema_version: int = key(
        f"the file format's version: {SCHEMA_VERSION}", default=SCHEMA_VERSION
    )

    def __post_init__(self):
        check_header(self.schema_version, self.kind, SCENE_KINDS)
        check_keys(self)
        if not self.cameras:
            raise ValueError("cameras: name at least one camera ('side' or 'top')")
        want = {
            "pair": (PrescribedPath, ContactPath, EncounterPath),
            "plane": (PlaneFall,),
            "inverted-pair": (InvertedPairFall,),
        }[self.kind]
        if not isinstance(self.motion, want):
            raise ValueError(
                f"motion: kind {self.kind!r} needs one of {[w.__name__ for w in want]}"
            )
        if (self.light is None) != (self.kind == "plane"):
            raise ValueError(
                f"light: kind {self.kind!r} "
                + (
                    "has one sphere; remove [light]"
                    if self.kind == "plane"
                    else "needs a [light] sphere"
                )
            )
        rho = self.fluid.density_kg_m3
        if self.heavy.density_kg_m3 <= rho:
            raise ValueError(
                f"heavy.density_kg_m3 = {self.heavy.density_kg_m3!r}: must exceed "
                f"the fluid's {rho!r} for the sphere to settle"
            )
        if self.light is not None:
            self._check_settling_order()
        if self.calibration is not None:
            have = [c.name for c in self.cameras]
            for world in self.calibration.cameras:
                if world.name not in have:
                    raise ValueError(
                        f"calibration.cameras.{world.name}: the scene has no camera "
                        f"{world.name!r} (has {have})"
                    )
                if self.camera(world.name).pinhole_distance_m is None:
                    raise ValueError(
                        f"calibration.cameras.{world.name}: target views need a pinhole "
                        f"camera; give cameras.{world.name}.pinhole_distance_m"
                    )
        if isinstance(self.motion, ContactPath):
            self.contact_params()  # roughness and friction must suit the model
        if isinstance(self.motion, EncounterPath):
            self._check_encounter()
        if isinstance(self.motion, PrescribedPath):
            dist, when = self.motion.min_distance()
            if dist < self.heavy.radius_m + self.light.radius_m:
                raise ValueError(
                    f"motion: the spheres overlap (centre distance {dist:.6g} m < a1 + a2 = "
                    f"{self.heavy.radius_m + self.light.radius_m:.6g} m at t = {when:.6g} s)"
                )

    @property
    def stokes_velocity(self) -> float:
        """u1⁰, the isolated heavy sphere's settling speed in standard gravity (m/s, eq. 2.6;
        :func:`sedtrack.files.units.stokes_velocity`)."""
        return units.stokes_velocity(
            self.heavy.radius_m,
            self.heavy.density_kg_m3,
            self.fluid.density_kg_m3,
            self.fluid.viscosity,
        )

    @property
    def pair_scales(self) -> units.PairScales:
        """The pair's :class:`sedtrack.files.units.PairScales` in standard gravity: λ, γ, u1⁰ and
        SI ↔ the model's scaling.  ValueError for kind plane, which has one sphere."""
        if self.light is None:
            raise ValueError(
                f"pair_scales: kind {self.kind!r} has one sphere; λ, γ and the "
                "pair's scaling need kind 'pair' or 'inverted-pair'"
            )
        return units.PairScales(
            self.heavy.radius_m,
            self.light.radius_m,
            self.heavy.density_kg_m3,
            self.light.density_kg_m3,
            self.fluid.density_kg_m3,
            self.fluid.viscosity,
        )

    def _check_settling_order(self) -> None:
        """[heavy] must settle faster than [light]: λ²γ = u2⁰/u1⁰ < 1, which
        :class:`sedtrack.files.units.PairScales` refuses otherwise; said in the scene's keys."""
        try:
            _ = self.pair_scales
        except ValueError:
            ratio = (
                units.stokes_velocity(
                    self.light.radius_m,
                    self.light.density_kg_m3,
                    self.fluid.density_kg_m3,
                    self.fluid.viscosity,
                )
                / self.stokes_velocity
            )
            raise ValueError(
                f"light.radius_m = {self.light.radius_m!r} and light.density_kg_m3 = "
                f"{self.light.density_kg_m3!r} with heavy.radius_m = {self.heavy.radius_m!r} "
                f"and heavy.density_kg_m3 = {self.heavy.density_kg_m3!r} give λ²γ = "
                f"{ratio:.6g} ≥ 1 (λ = a2/a1, γ = (ρ2 − ρ)/(ρ1 − ρ): the light sphere's Stokes "
                "velocity over the heavy one's); allowed range < 1: [heavy] is sphere 1 and "
                "must settle faster, so swap [heavy] and [light]"
            ) from None

    def _check_encounter(self) -> None:
        """An EncounterPath's keys in the model's range, and its path covering every frame."""
        for name in ("roughness", "friction"):
            if getattr(self.light, name) is not None:
                raise ValueError(
                    f"light.{name}: the encounter model puts the bumps and the "
                    f"friction on the heavy sphere; give heavy.{name} instead"
                )
        lo, hi, status = self.motion.time_span(self.pair_scales, self.contact_params())
        times = np.concatenate([c.field_times(self.duration_s).ravel() for c in self.cameras])
        if times.min() < lo or times.max() > hi:
            early = (
                ""
                if status in ("separated", "no contact")
                else f" (the model stopped early with status {status!r})"
            )
            raise ValueError(
                f"motion: the encounter covers t = {lo:.6g} … {hi:.6g} s (from contact_s = "
                f"{self.motion.contact_s!r} and start_distance_m){early}, the cameras need "
                f"{times.min():.6g} … {times.max():.6g} s: shift motion.contact_s, raise "
                "motion.start_distance_m or shorten duration_s"
            )

    def contact_params(self):
        """The :class:`sedtrack.model.contact.ContactParams` of the pair (for ``ContactPath`` and
        ``EncounterPath``; the encounter's spheres may be smooth: no heavy.roughness)."""
        from sedtrack.model.contact import ContactParams

        rough, mu = self.heavy.roughness, self.heavy.friction
        if rough is None and isinstance(self.motion, EncounterPath):
            return ContactParams(
                **self.pair_scales.contact_inputs(),
                phi_L=None,
                mu_f=0.0 if mu is None else mu,
                closure=self.motion.closure,
            )
        if rough is None or mu is None:
            raise ValueError("heavy: the contact model needs heavy.roughness and heavy.friction")
        return ContactParams(
            **self.pair_scales.contact_inputs(rough.large_m, rough.small_m),
            phi_L=None if rough.spacing_deg is None else math.radians(rough.spacing_deg),
            mu_f=mu,
            closure=self.motion.closure,
        )

    def camera(self, name: str) -> CameraSpec:
        """The camera called ``name``."""
        for cam in self.cameras:
            if cam.name == name:
                return cam
        raise ValueError(f"camera {name!r} not in the scene (has {[c.name for c in self.cameras]})")

    def trajectory(self, t) -> Trajectory:
        """Both spheres' centres and angles at scene times ``t`` (s)."""
        m = self.motion
        if isinstance(m, PrescribedPath):
            return m.trajectory(t)
        if isinstance(m, ContactPath):
            return m.trajectory(t, self.pair_scales, self.contact_params())
        if isinstance(m, EncounterPath):
            return m.trajectory(t, self.pair_scales, self.contact_params())
        if isinstance(m, PlaneFall):
            return m.trajectory(t, self.heavy.radius_m, self.stokes_velocity)
        return m.trajectory(t, self.pair_scales)


# --------------------------------------------------------------------------- TOML reading


def _effect(table, where):
    if not isinstance(table, dict) or "kind" not in table:
        raise ValueError(f"{where}: an effect is a table with kind = one of {sorted(EFFECTS)}")
    kind = table["kind"]
    if kind not in EFFECTS:
        raise ValueError(f"{where}: unknown effect kind {kind!r}; valid kinds: {sorted(EFFECTS)}")
    rest = {k: v for k, v in table.items() if k != "kind"}
    return build(EFFECTS[kind], rest, f"{where} ({kind})")


def _sphere(table, where):
    return build(
        Sphere,
        table,
        where,
        nested={
            "markers": list_of(lambda v, w: build(Marker, v, w)),
            "roughness": lambda v, w: build(Roughness, v, w),
        },
    )


MOTIONS = {"pair": PrescribedPath, "plane": PlaneFall, "inverted-pair": InvertedPairFall}
#: ``motion.model`` of kind pair → the model-driven motion it names.
PAIR_MODELS = {"contact": ContactPath, "encounter": EncounterPath}


def _motion(kind: str):
    """The parser of a ``[motion]`` table for scene kind ``kind``."""

    def run(table, where):
        if kind != "pair" or not isinstance(table, dict) or "model" not in table:
            return build(MOTIONS[kind], table, where)
        model = table["model"]
        if model not in PAIR_MODELS:
            raise ValueError(
                f"{where}: model = {model!r}: must be one of {sorted(PAIR_MODELS)}"
                " (or no model key for a prescribed path)"
            )
        return build(PAIR_MODELS[model], table, where)

    return run


def scene_from_dict(data: dict, where: str = "scene") -> Scene:
    """Build and validate a :class:`Scene` from a parsed TOML document."""
    kind = data.get("kind")
    if kind not in SCENE_KINDS:
        raise ValueError(f"{where}: kind = {kind!r}: must be one of {SCENE_KINDS}")
    return build(
        Scene,
        data,
        where,
        nested={
            "fluid": lambda v, w: build(
                Fluid,
                v,
                w,
                nested={"viscosity_table": lambda v2, w2: build(ViscosityTable, v2, w2)},
            ),
            "heavy": _sphere,
            "light": _sphere,
            "motion": _motion(kind),
            "cameras": camera_tables(CameraSpec, {"effects": list_of(_effect)}),
            "calibration": calibration_views_from_dict,
            "background": lambda v, w: build(Background, v, w),
        },
    )


def read_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; errors name the file and the key."""
    return scene_from_dict(load_toml(path), str(path))


# --------------------------------------------------------------------------- experiment


def video_name(scene: Scene, camera: CameraSpec) -> str:
    """File (or folder) name of a camera's video in the experiment folder."""
    lossy = camera.effect(LossyCodec)
    if lossy is not None:
        return camera.name + LOSSY_CODECS[lossy.codec]
    return camera.name + (".mkv" if scene.video == "ffv1" else "")


def experiment_from_scene(scene: Scene) -> Experiment:
    """What a lab running ``scene`` would record (no model parameter, no motion truth).

    With a ``[calibration]`` table, experiment.toml names the camera file its views give
    and, for the cameras calibrated, not ``pinhole_distance_m``: the calibration is then
    their camera model, the hand scale ``scale_px_per_m`` the approximate one beside it."""
    calibrated = {w.name for w in scene.calibration.cameras} if scene.calibration else set()
    spheres = [
        ExperimentSphere(
            1,
            scene.heavy.radius_m,
            scene.heavy.density_kg_m3,
            tuple(m.kind for m in scene.heavy.markers),
        )
    ]
    if scene.light is not None:
        spheres.append(
            ExperimentSphere(
                2,
                scene.light.radius_m,
                scene.light.density_kg_m3,
                tuple(m.kind for m in scene.light.markers),
            )
        )
    cams = tuple(
        ExperimentCamera(
            c.name,
            video_name(scene, c),
            c.resolution,
            c.frame_rate_hz,
            c.scale_xy,
            tuple(c.centre_m),
            c.time_offset_s,
            c.effect(Interlacing).field_order if c.effect(Interlacing) else None,
            None if c.name in calibrated else c.pinhole_distance_m,
        )
        for c in scene.cameras
    )
    m = scene.motion
    return Experiment(
        SCHEMA_VERSION,
        scene.kind,
        ExperimentFluid(
            scene.fluid.density_kg_m3, scene.fluid.viscosity, scene.fluid.temperature_C
        ),
        tuple(spheres),
        cams,
        inversion_s=getattr(m, "inversion_s", None),
        plane_z_m=m.plane_z_m if isinstance(m, PlaneFall) else None,
        calibration=None if scene.calibration is None else f"{CALIBRATION_FOLDER}/{CAMERAS_FILE}",
    )
