"""A real camera in a scene: lens distortion, tilt, and refraction through the vessel.

Each is an effect a pinhole camera names (docs/files.md), acting only when named:

- ``lens_distortion``: OpenCV's radial–tangential model (k1, k2, p1, p2, k3) and an offset
  of the principal point from the frame centre;
- ``tilt``: the camera turned about its optical centre (degrees, about its column, row and
  view axes, applied in that order);
- ``flat_wall``: a glass wall of the vessel square to the camera's nominal view axis, its
  inner face ``inner_face_m`` in front of ``centre_m``, then liquid (a side camera);
- ``free_surface``: the liquid's surface square to the view axis, ``surface_m`` in front
  of ``centre_m`` (a top camera looking down);
- ``glass_cylinder``: a vertical glass cylinder (a graduated cylinder) filled with liquid
  (a side camera).

:class:`Optics` turns image points into rays in the medium the spheres are in: the pixel
is undistorted (``cv2.undistortPoints``, iterated to 1e-12 px), turned into a direction
in the tilted camera frame, and refracted at each interface by the vector form of Snell's
law, ``d' = η d + (η cos i − cos t) n`` with η = n1/n2.  This module is the renderer's
half of the calibration tests: ``sedtrack.calibration`` measures the same geometry with
its own code and must not share this one (an import contract, docs/architecture.md), so
that a mistake in either shows as a disagreement.

The air's index is 1 (calibration in air absorbs its 1.0003).  Frames: world z up;
``centre_m`` is the world point on the nominal view axis at ``pinhole_distance_m`` from
the optical centre (:class:`sedtrack.scenes.scene.CameraSpec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.files.toml_schema import Between, Finite, Positive, Vector, check_keys, key

# --------------------------------------------------------------------------- effects


@dataclass(frozen=True)
class LensDistortion:
    """Lens distortion, OpenCV's model in normalised image coordinates (x, y), r² = x² + y²:
    x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2 x²), and y alike."""

    k1: float = key("radial coefficient of r²", check=Between(-1, 1), default=0.0)
    k2: float = key("radial coefficient of r⁴", check=Between(-1, 1), default=0.0)
    p1: float = key("tangential coefficient p1", check=Between(-0.1, 0.1), default=0.0)
    p2: float = key("tangential coefficient p2", check=Between(-0.1, 0.1), default=0.0)
    k3: float = key("radial coefficient of r⁶", check=Between(-1, 1), default=0.0)
    principal_offset_px: tuple[float, float] = key(
        "principal point minus the frame centre ((w − 1)/2, (h − 1)/2)",
        unit="px",
        check=Vector("[column, row]", Between(-1000, 1000)),
        default=(0.0, 0.0),
    )

    def __post_init__(self):
        check_keys(self, "lens_distortion.")

    @property
    def coefficients(self) -> np.ndarray:
        """(k1, k2, p1, p2, k3), OpenCV's order."""
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3], float)


@dataclass(frozen=True)
class Tilt:
    """The camera turned about its optical centre, away from its nominal axes."""

    angles_deg: tuple[float, float, float] = key(
        "turns about the camera's column, row and view axes, applied in that order",
        unit="degrees",
        check=Vector("[column, row, view]", Between(-45, 45)),
        default=(0.0, 0.0, 0.0),
    )

    def __post_init__(self):
        check_keys(self, "tilt.")

    def rotation(self) -> np.ndarray:
        """R with columns the tilted camera axes in the nominal camera frame."""
        return rotation_xyz(*(math.radians(v) for v in self.angles_deg))


def rotation_xyz(a: float, b: float, c: float) -> np.ndarray:
    """Rz(c) Ry(b) Rx(a): turns by a, b, c radians about x, y, z, applied in that order."""
    ca, sa, cb, sb, cc, sc = (f(x) for x in (a, b, c) for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class FlatWall:
    """A flat glass wall square to the nominal view axis, liquid behind it."""

    inner_face_m: float = key(
        "distance of the wall's inner (liquid) face in front of centre_m, towards the camera",
        unit="m",
        check=Positive(),
    )
    thickness_m: float = key("thickness of the glass", unit="m", check=Positive())
    glass_index: float = key("refractive index of the glass", check=Between(1, 3), default=1.52)
    liquid_index: float = key("refractive index of the liquid", check=Between(1, 3), default=1.473)

    def __post_init__(self):
        check_keys(self, "flat_wall.")


@dataclass(frozen=True)
class FreeSurface:
    """The liquid's free surface square to the nominal view axis (a top camera)."""

    surface_m: float = key(
        "distance of the surface in front of centre_m, towards the camera",
        unit="m",
        check=Positive(),
    )
    liquid_index: float = key("refractive index of the liquid", check=Between(1, 3), default=1.473)

    def __post_init__(self):
        check_keys(self, "free_surface.")


@dataclass(frozen=True)
class GlassCylinder:
    """A vertical glass cylinder filled with liquid (its axis along world z)."""

    axis_m: tuple[float, float] = key(
        "world (x, y) of the cylinder's axis", unit="m", check=Vector("[x, y]", Finite())
    )
    inner_radius_m: float = key("inner radius of the glass", unit="m", check=Positive())
    wall_m: float = key("thickness of the glass wall", unit="m", check=Positive())
    glass_index: float = key("refractive index of the glass", check=Between(1, 3), default=1.52)
    liquid_index: float = key("refractive index of the liquid", check=Between(1, 3), default=1.473)

    def __post_init__(self):
        check_keys(self, "glass_cylinder.")


#: Effect name in a scene file → its class (merged into :data:`sedtrack.scenes.scene.EFFECTS`).
EFFECTS = {
    "lens_distortion": LensDistortion,
    "tilt": Tilt,
    "flat_wall": FlatWall,
    "free_surface": FreeSurface,
    "glass_cylinder": GlassCylinder,
}
#: The effects that refract (at most one a camera).
MEDIA = (FlatWall, FreeSurface, GlassCylinder)


def named(camera) -> bool:
    """Whether a camera names any of the optics effects (then it is drawn by tracing)."""
    return any(isinstance(e, tuple(EFFECTS.values())) for e in camera.effects)


def check_camera(camera) -> None:
    """Refuse optics a camera cannot have: all need a pinhole camera, at most one medium,
    a medium between the camera and ``centre_m``, a cylinder seen from the side."""
    named = [e for e in camera.effects if isinstance(e, tuple(EFFECTS.values()))]
    if not named:
        return
    where = f"cameras.{camera.name}.effects"
    if camera.pinhole_distance_m is None:
        raise ValueError(
            f"{where}: {[type(e).__name__ for e in named]} need a pinhole camera "
            "(set pinhole_distance_m)"
        )
    media = [e for e in named if isinstance(e, MEDIA)]
    if len(media) > 1:
        raise ValueError(f"{where}: at most one of flat_wall, free_surface, glass_cylinder")
    dist = camera.pinhole_distance_m
    for e in media:
        front = {
            FlatWall: lambda w: w.inner_face_m + w.thickness_m,
            FreeSurface: lambda w: w.surface_m,
            GlassCylinder: lambda w: None,
        }[type(e)](e)
        if front is not None and not front < dist:
            raise ValueError(
                f"{where}: the interface lies {front:g} m in front of centre_m, beyond the "
                f"camera's pinhole_distance_m = {dist:g} m"
            )
        if isinstance(e, GlassCylinder) and abs(CAMERA_BASES[camera.name][2][2]) > 1e-12:
            raise ValueError(f"{where}: glass_cylinder: its axis is vertical; only a side view")


# --------------------------------------------------------------------------- rays


def refract(d: np.ndarray, n: np.ndarray, n1: float, n2: float) -> np.ndarray:
    """Unit directions ``d`` (…, 3) refracted at normals ``n`` (unit, either side) from index
    ``n1`` into ``n2`` (Snell's law in vector form); NaN where totally reflected."""
    n = np.where((np.sum(d * n, axis=-1) > 0)[..., None], -n, n)  # facing the incoming ray
    cos_i = -np.sum(d * n, axis=-1, keepdims=True)
    eta = n1 / n2
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    out = eta * d + (eta * cos_i - np.sqrt(np.where(k >= 0, k, np.nan))) * n
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def _plane(o, d, point, normal):
    """Where rays o + t d meet the plane through ``point`` with ``normal``."""
    t = ((point - o) @ normal) / (d @ normal)
    return o + t[..., None] * d


def _cylinder(o, d, axis_xy, radius, first: bool):
    """Where rays meet the vertical cylinder: the first crossing (entering) or, from inside,
    the next one ahead; NaN where they miss it."""
    ox, oy = o[..., 0] - axis_xy[0], o[..., 1] - axis_xy[1]
    dx, dy = d[..., 0], d[..., 1]
    a = dx * dx + dy * dy
    b = ox * dx + oy * dy
    c = ox * ox + oy * oy - radius * radius
    disc = b * b - a * c
    root = np.sqrt(np.where(disc >= 0, disc, np.nan))
    t = (-b - root) / a if first else (-b + root) / a
    p = o + t[..., None] * d
    normal = np.stack([p[..., 0] - axis_xy[0], p[..., 1] - axis_xy[1], np.zeros_like(t)], -1)
    return p, normal / radius


class Optics:
    """Image points → rays in the medium the spheres are in, for one pinhole camera.

    Parameters
    ----------
    camera : CameraSpec
        A pinhole camera; its optics effects (:data:`EFFECTS`) act when named.

    Attributes
    ----------
    K, dist : camera matrix and distortion coefficients (OpenCV's conventions).
    centre : optical centre, world (m).
    basis : 3 × 3, columns the tilted camera's column, row and view axes in the world.
    """

    def __init__(self, camera):
        check_camera(camera)
        if camera.pinhole_distance_m is None:
            raise ValueError(f"cameras.{camera.name}: a traced camera needs pinhole_distance_m")
        lens = camera.effect(LensDistortion) or LensDistortion()
        tilt = camera.effect(Tilt) or Tilt()
        self.medium = next((e for e in camera.effects if isinstance(e, MEDIA)), None)
        w, h = camera.resolution
        sx, sy = camera.scale_xy
        dist_m = camera.pinhole_distance_m
        ox, oy = lens.principal_offset_px
        self.K = np.array(
            [[sx * dist_m, 0, (w - 1) / 2 + ox], [0, sy * dist_m, (h - 1) / 2 + oy], [0, 0, 1.0]]
        )
        self.dist = lens.coefficients
        col, row, toward = (np.asarray(b, float) for b in CAMERA_BASES[camera.name])
        self.axis = -toward  # nominal view axis
        self.target = np.asarray(camera.centre_m, float)
        self.centre = self.target + dist_m * toward
        self.basis = np.column_stack([col, row, self.axis]) @ tilt.rotation()

    def camera_rays(self, cols, rows) -> np.ndarray:
        """Unit directions (…, 3), world frame, of the rays leaving the optical centre
        towards image points (``cols``, ``rows``), before any refraction."""
        import cv2  # not at import: reading a scene file draws nothing

        cols, rows = np.broadcast_arrays(np.asarray(cols, float), np.asarray(rows, float))
        pts = np.stack([cols.ravel(), rows.ravel()], -1)[:, None, :]
        crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)
        xy = cv2.undistortPoints(pts, self.K, self.dist, criteria=crit)[:, 0, :]
        d = np.column_stack([xy, np.ones(len(xy))]) @ self.basis.T
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return d.reshape(*cols.shape, 3)

    def rays(self, cols, rows, through_medium: bool = True):
        """(origins, directions), each (…, 3), of the rays in the last medium (the liquid,
        or air without a medium or with ``through_medium`` False); NaN where a ray misses
        the liquid (a cylinder seen beside its axis, total reflection)."""
        d = self.camera_rays(cols, rows)
        o = np.broadcast_to(self.centre, d.shape).copy()
        m = self.medium
        if m is None or not through_medium:
            return o, d
        a = self.axis
        if isinstance(m, FlatWall):
            inner = self.target - m.inner_face_m * a
            outer = inner - m.thickness_m * a
            o = _plane(o, d, outer, a)
            d = refract(d, a, 1.0, m.glass_index)
            o = _plane(o, d, inner, a)
            d = refract(d, a, m.glass_index, m.liquid_index)
        elif isinstance(m, FreeSurface):
            o = _plane(o, d, self.target - m.surface_m * a, a)
            d = refract(d, a, 1.0, m.liquid_index)
        else:
            axis = np.asarray(m.axis_m, float)
            o, n = _cylinder(o, d, axis, m.inner_radius_m + m.wall_m, first=True)
            d = refract(d, n, 1.0, m.glass_index)
            o, n = _cylinder(o, d, axis, m.inner_radius_m, first=True)
            d = refract(d, n, m.glass_index, m.liquid_index)
        return o, d
