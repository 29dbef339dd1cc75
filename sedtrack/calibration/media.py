"""Refraction between a camera in air and the liquid: planar interfaces or a glass cylinder.

Rays are traced forwards (:func:`trace`: camera ray in air → ray in the liquid) by the
vector form of Snell's law, ``d' = η d + (η cos i − cos t) n`` (η = n1/n2, n the unit normal
facing the incoming ray).  Projection backwards — which ray in air reaches a point in the
liquid — is :func:`aim`:

- planar interfaces (a flat wall of glass, or a free surface when the glass is 0 thick):
  the multimedia model of Maas (1995) as OpenPTV uses it.  The refracted path stays in the
  plane through the camera centre, the point and the interfaces' normal; in it the point's
  lateral distance ρ from the normal through the camera is Σ_k h_k tan θ_k over the layers
  (air, glass, liquid) of depths h_k, with n_air sin θ_air = n_k sin θ_k.  ρ grows
  monotonically with s = sin θ_air, so Newton's method on s converges from s = 0 to
  1e-15 in a few steps;
- a cylinder (the path is not planar): Gauss–Newton on the air ray's direction, the
  residual being the traced ray's miss of the point, started from the straight line.

All lengths in metres; arrays broadcast over leading axes (…, 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sedtrack.files.calibration import Medium


@dataclass(frozen=True)
class Geometry:
    """A :class:`sedtrack.files.calibration.Medium` as arrays, with its four uncertain
    values (the interface's or axis's shift, the glass thickness, both indices)
    adjustable: :meth:`perturbed`.

    ``point``, ``normal`` (unit): flat, the first interface and its normal away from the
    camera; cylinder, a point of the axis and its direction.  ``shift_m`` moves the flat
    interfaces along the normal, or the cylinder's axis away from the camera.
    """

    kind: str
    point: np.ndarray
    normal: np.ndarray
    glass_m: float
    inner_radius_m: float
    glass_index: float
    liquid_index: float
    shift_m: float = 0.0

    @classmethod
    def of(cls, medium: Medium) -> Geometry:
        """The geometry of a medium as calibration.toml states it."""
        if medium.kind == "air":
            return cls("air", np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.0, 0.0, 1.0, 1.0)
        n = np.asarray(medium.normal, float)
        return cls(
            medium.kind,
            np.asarray(medium.point_m, float),
            n / np.linalg.norm(n),
            float(medium.glass_m),
            float(medium.inner_radius_m or 0.0),
            float(medium.glass_index),
            float(medium.liquid_index),
        )

    def perturbed(self, shift_m=0.0, glass_m=0.0, glass_index=0.0, liquid_index=0.0):
        """The same medium with its uncertain values changed by these amounts."""
        return Geometry(
            self.kind,
            self.point,
            self.normal,
            self.glass_m + glass_m,
            self.inner_radius_m,
            self.glass_index + glass_index,
            self.liquid_index + liquid_index,
            self.shift_m + shift_m,
        )


def refract(d: np.ndarray, n: np.ndarray, n1: float, n2: float) -> np.ndarray:
    """Unit directions ``d`` refracted at unit normals ``n`` (either orientation) from
    index ``n1`` into ``n2``; NaN where the ray is totally reflected."""
    facing = np.sum(d * n, axis=-1, keepdims=True)
    n = np.where(facing > 0, -n, n)
    cos_i = np.abs(facing)
    eta = n1 / n2
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    with np.errstate(invalid="ignore"):
        out = eta * d + (eta * cos_i - np.sqrt(np.where(k >= 0, k, np.nan))) * n
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def _plane_hit(o, d, point, normal):
    t = np.sum((point - o) * normal, axis=-1, keepdims=True) / np.sum(d * normal, -1, keepdims=True)
    return o + t * d


def _axis(geom: Geometry, camera_centre: np.ndarray):
    """The cylinder's axis point, shifted away from the camera by ``shift_m``, and the
    horizontal unit vector from the camera towards the axis."""
    a = geom.normal
    towards = geom.point - camera_centre
    towards = towards - (towards @ a) * a
    towards /= np.linalg.norm(towards)
    return geom.point + geom.shift_m * towards, towards


def _cylinder_hit(o, d, point, axis, radius):
    """The first crossing of rays (o, d) with the cylinder (entering it); NaN on a miss.
    Returns the point and the outward unit normal there."""
    rel = o - point
    rel_p = rel - np.sum(rel * axis, -1, keepdims=True) * axis
    d_p = d - np.sum(d * axis, -1, keepdims=True) * axis
    a = np.sum(d_p * d_p, -1)
    b = np.sum(rel_p * d_p, -1)
    c = np.sum(rel_p * rel_p, -1) - radius * radius
    disc = b * b - a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(np.where(disc >= 0, disc, np.nan))) / a
    p = o + t[..., None] * d
    r = p - point
    r = r - np.sum(r * axis, -1, keepdims=True) * axis
    return p, r / radius


def trace(geom: Geometry, o: np.ndarray, d: np.ndarray, camera_centre: np.ndarray):
    """Rays (o, d) from the camera in air → the same rays in the liquid (origin on the last
    interface, unit direction); unchanged for air, NaN where a ray misses the liquid."""
    if geom.kind == "air":
        return o, d
    if geom.kind == "flat":
        n = geom.normal
        first = geom.point + geom.shift_m * n
        o = _plane_hit(o, d, first, n)
        if geom.glass_m > 0:
            d = refract(d, n, 1.0, geom.glass_index)
            o = _plane_hit(o, d, first + geom.glass_m * n, n)
            return o, refract(d, n, geom.glass_index, geom.liquid_index)
        return o, refract(d, n, 1.0, geom.liquid_index)
    point, _ = _axis(geom, camera_centre)
    o, normal = _cylinder_hit(o, d, point, geom.normal, geom.inner_radius_m + geom.glass_m)
    d = refract(d, normal, 1.0, geom.glass_index)
    o, normal = _cylinder_hit(o, d, point, geom.normal, geom.inner_radius_m)
    return o, refract(d, normal, geom.glass_index, geom.liquid_index)


def aim(geom: Geometry, centre: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Unit directions (…, 3) in air, from the camera ``centre``, of the rays that reach
    ``points`` (…, 3) in the liquid (module doc); NaN where none does."""
    v = points - centre
    if geom.kind == "air":
        return v / np.linalg.norm(v, axis=-1, keepdims=True)
    if geom.kind == "flat":
        return _aim_flat(geom, centre, points)
    return _aim_cylinder(geom, centre, points)


def _aim_flat(geom: Geometry, centre, points):
    n = geom.normal
    first = geom.point + geom.shift_m * n
    h_air = (first - centre) @ n
    v = points - centre
    along = v @ n
    lateral = v - along[..., None] * n
    rho = np.linalg.norm(lateral, axis=-1)
    e = lateral / np.where(rho > 0, rho, 1.0)[..., None]
    depths = [np.full_like(rho, h_air)]
    indices = [1.0]
    if geom.glass_m > 0:
        depths.append(np.full_like(rho, geom.glass_m))
        indices.append(geom.glass_index)
    depths.append(along - h_air - geom.glass_m)
    indices.append(geom.liquid_index)
    s_max = min(indices)  # sin θ_air below this: no layer totally reflects
    s = np.zeros_like(rho)
    for _ in range(60):
        f, df = -rho, np.zeros_like(rho)
        for h, ni in zip(depths, indices, strict=True):
            si = s / ni
            ci = np.sqrt(1.0 - si * si)
            f = f + h * si / ci
            df = df + h / (ni * ci**3)
        step = f / df
        s = np.clip(s - step, 0.0, s_max * (1 - 1e-12))
        if np.all(np.abs(step) < 1e-15):
            break
    c = np.sqrt(1.0 - s * s)
    return c[..., None] * n + s[..., None] * e


def _aim_cylinder(geom: Geometry, centre, points, iterations: int = 30):
    """Gauss–Newton on the air direction (two angles about the straight line's)."""
    v = points - centre
    d0 = v / np.linalg.norm(v, axis=-1, keepdims=True)
    helper = np.where(np.abs(d0[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    e1 = np.cross(d0, helper)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(d0, e1)
    ab = np.zeros((*d0.shape[:-1], 2))

    def miss(ab):
        d = d0 + ab[..., :1] * e1 + ab[..., 1:] * e2
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        o, dl = trace(geom, np.broadcast_to(centre, d.shape), d, centre)
        w = points - o
        return w - np.sum(w * dl, -1, keepdims=True) * dl  # the point's offset from the ray

    h = 1e-7
    for _ in range(iterations):
        r = miss(ab)
        jac = np.stack(
            [(miss(ab + h * np.eye(2)[k]) - r) / h for k in range(2)], axis=-1
        )  # (…, 3, 2)
        jt = np.swapaxes(jac, -1, -2)
        step = np.linalg.solve(jt @ jac, (jt @ r[..., None]))[..., 0]
        ab = ab - step
        if np.all(np.abs(step) < 1e-14):
            break
    d = d0 + ab[..., :1] * e1 + ab[..., 1:] * e2
    return d / np.linalg.norm(d, axis=-1, keepdims=True)
