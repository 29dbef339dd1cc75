"""Images drawn by tracing rays through a camera's optics (:mod:`sedtrack.scenes.optics`).

A camera with lens distortion, tilt or a vessel that refracts sees spheres and targets
through rays that are no longer straight lines from a pinhole, so neither the closed-form
coverage of :func:`sedtrack.scenes.render.disc_coverage` nor
:class:`sedtrack.scenes.render.PinholeSphere` applies.  Here every pixel *corner* of the
frame gets its exact ray (:meth:`Optics.rays`, once per camera); inside a pixel the
quantity that decides what a point sees — a sphere's miss distance |(c − o) × d| − a, a
target's plane coordinates — is interpolated bilinearly from the four corners and sampled
where it changes, on a Fibonacci lattice of :data:`SAMPLES` points: unlike a square grid
of as many points, its coverage error for a straight edge does not grow where the edge
runs along the pixel grid, where a square grid errs the same way all along the edge
(reports/numerics/choices.md, "Ray-traced images").  The bilinear interpolation's error
is second order in the pixel: for a sphere image of radius r px it moves the rim inwards
by at most 1/(8 r) px, uniformly, so a centre is not biased by it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sedtrack.scenes.optics import Optics
from sedtrack.scenes.render import Surface

#: Points a pixel where the image changes: a Fibonacci lattice of F_14 points.
SAMPLES = (377, 233)
#: Pixels evaluated together (bounds the temporary arrays to ~40 MB).
CHUNK = 2048


def lattice(n: tuple[int, int] = SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (s, t) in [0, 1) of the Fibonacci lattice of n[0] points with generator
    n[1] (consecutive Fibonacci numbers): s = (i + ½)/N, t = {i F/N + ½/N}."""
    count, gen = n
    i = np.arange(count)
    return (i + 0.5) / count, (i * gen / count + 0.5 / count) % 1.0


def _corners(shape: tuple[int, int]):
    """Column and row coordinates, (rows + 1, cols + 1), of the frame's pixel corners."""
    rows, cols = shape
    return np.meshgrid(np.arange(cols + 1) - 0.5, np.arange(rows + 1) - 0.5)


class TracedCamera:
    """A camera's rays at every pixel corner, traced once (see module doc)."""

    def __init__(self, optics: Optics, shape: tuple[int, int], through_medium: bool = True):
        self.optics = optics
        self.shape = tuple(shape)
        c, r = _corners(self.shape)
        self.origins, self.directions = optics.rays(c, r, through_medium)


def bilinear(q: np.ndarray, ri: np.ndarray, ci: np.ndarray, s: np.ndarray, t: np.ndarray):
    """``q`` (rows + 1, cols + 1, …) at points (row ri + t, column ci + s) of pixels (ri, ci);
    ``s``, ``t`` (n,) offsets from the pixel's top-left corner.  Shape (pixels, n, …)."""
    tail = q.shape[2:]
    flat = q.reshape(*q.shape[:2], -1)
    corners = np.stack([flat[ri, ci], flat[ri, ci + 1], flat[ri + 1, ci], flat[ri + 1, ci + 1]], 1)
    weights = np.stack([(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t], axis=1)
    return (weights @ corners).reshape(len(ri), len(s), *tail)


def sampled_mean(q: np.ndarray, ri, ci, fn, n=SAMPLES) -> np.ndarray:
    """The mean over each pixel (ri, ci) of ``fn`` of ``q`` interpolated at the lattice's
    points (see :func:`bilinear`), evaluated :data:`CHUNK` pixels at a time."""
    s, t = lattice(n)
    out = np.empty(len(ri))
    for k in range(0, len(ri), CHUNK):
        part = slice(k, k + CHUNK)
        out[part] = fn(bilinear(q, ri[part], ci[part], s, t)).mean(axis=1)
    return out


def changing(label: np.ndarray, dilate: bool) -> np.ndarray:
    """Pixels (rows, cols) whose four corners' labels differ, and with ``dilate`` their
    neighbours too (for curved edges, which can cross a pixel between two corners)."""
    mixed = (
        (label[:-1, :-1] != label[:-1, 1:])
        | (label[:-1, :-1] != label[1:, :-1])
        | (label[:-1, :-1] != label[1:, 1:])
    )
    if not dilate:
        return mixed
    pad = np.pad(mixed, 1)
    n_r, n_c = mixed.shape
    return np.logical_or.reduce([pad[a : a + n_r, b : b + n_c] for a in range(3) for b in range(3)])


@dataclass(frozen=True)
class TracedSphere:
    """One sphere as a traced camera sees it, painted like a
    :class:`sedtrack.scenes.render.Disc` by :func:`sedtrack.scenes.render.render_frame`.

    Attributes
    ----------
    camera : TracedCamera
    centre, radius : the sphere (world, m).
    basis : the camera's nominal (column, row, towards camera) axes, for the surface.
    level, depth, surface : as for :class:`sedtrack.scenes.render.Disc`.
    """

    camera: TracedCamera
    centre: tuple[float, float, float]
    radius: float
    basis: tuple
    level: float = 255.0
    depth: float = 0.0
    surface: Surface = field(default_factory=Surface)

    def paint(self, shape: tuple[int, int], oversample: int):
        """(box, coverage, value) over the sphere's bounding box (see module doc)."""
        cam = self.camera
        c = np.asarray(self.centre, float)
        v = c - cam.origins
        along = np.sum(v * cam.directions, axis=-1)
        miss = np.linalg.norm(np.cross(v, cam.directions), axis=-1) - self.radius
        miss = np.where(np.isfinite(miss) & (along > 0), miss, 10 * self.radius)
        near = miss < 0.5 * self.radius
        if not near.any():
            return (slice(0, 0), slice(0, 0)), np.zeros((0, 0)), self.level
        rr, cc = np.nonzero(near)
        r0, r1 = max(rr.min() - 2, 0), min(rr.max() + 2, shape[0])
        c0, c1 = max(cc.min() - 2, 0), min(cc.max() + 2, shape[1])
        box = (slice(r0, r1), slice(c0, c1))
        m = miss[r0 : r1 + 1, c0 : c1 + 1]
        inside = m < 0
        cov = (inside[:-1, :-1] & inside[:-1, 1:] & inside[1:, :-1] & inside[1:, 1:]).astype(float)
        ri, ci = np.nonzero(changing(inside, dilate=True))
        cov[ri, ci] = sampled_mean(m, ri, ci, lambda q: q < 0)
        if self.surface.uniform:
            return box, cov, self.level
        return box, cov, self.level * self._shade(cov, (r0, c0), oversample)

    def _shade(self, cov, at, oversample: int) -> np.ndarray:
        """The mean surface factor over each covered pixel, from ``oversample²`` rays."""
        cam = self.camera
        r0, c0 = at
        n_r, n_c = cov.shape
        offs = (np.arange(oversample) + 0.5) / oversample
        s, t = np.repeat(offs, oversample), np.tile(offs, oversample)
        pr, pc = np.nonzero(cov > 0)
        o = bilinear(cam.origins[r0 : r0 + n_r + 1, c0 : c0 + n_c + 1], pr, pc, s, t)
        d = bilinear(cam.directions[r0 : r0 + n_r + 1, c0 : c0 + n_c + 1], pr, pc, s, t)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        v = np.asarray(self.centre, float) - o
        along = np.sum(v * d, axis=-1)
        closest2 = np.sum(v * v, axis=-1) - along**2
        hit = closest2 <= self.radius**2
        t_hit = along - np.sqrt(np.clip(self.radius**2 - closest2, 0, None))
        normal = (o + t_hit[..., None] * d - np.asarray(self.centre)) / self.radius
        u, w, z = (normal @ np.asarray(b, float) for b in self.basis)
        f = np.where(hit, self.surface.factor(u, w, z), 0.0)
        n_hit = hit.sum(axis=1)
        value = np.ones(cov.shape)
        value[pr, pc] = np.divide(f.sum(axis=1), n_hit, out=np.ones(len(pr)), where=n_hit > 0)
        return value


def plane_coordinates(cam: TracedCamera, origin, x_axis, y_axis) -> np.ndarray:
    """(rows + 1, cols + 1, 2) coordinates (m) in a plane (``origin``, unit ``x_axis``,
    ``y_axis``) where each pixel corner's ray meets it; NaN where it does not (behind)."""
    origin, ex, ey = (np.asarray(v, float) for v in (origin, x_axis, y_axis))
    normal = np.cross(ex, ey)
    o, d = cam.origins, cam.directions
    with np.errstate(invalid="ignore", divide="ignore"):
        t = ((origin - o) @ normal) / (d @ normal)
    p = o + t[..., None] * d - origin
    uv = np.stack([p @ ex, p @ ey], axis=-1)
    return np.where((t > 0)[..., None], uv, np.nan)


def paint_plane(uv: np.ndarray, look, background: float) -> np.ndarray:
    """The frame (float, rows × cols) of a planar pattern whose coordinates at the pixel
    corners are ``uv``.  ``look`` is a :class:`sedtrack.scenes.targets.Look`: grey levels
    (NaN off the pattern, where ``background`` shows), labels that change wherever the grey
    level may, and whether its edges are curved.  Pixels whose corners' labels differ are
    averaged over the lattice (see module doc), the others take their corners' level."""

    def grey(q):
        g = look.grey(q[..., 0], q[..., 1])
        return np.where(np.isfinite(g), g, background)

    corner = grey(uv)
    frame = corner[:-1, :-1].copy()
    ri, ci = np.nonzero(changing(look.label(uv[..., 0], uv[..., 1]), look.curved))
    frame[ri, ci] = sampled_mean(np.nan_to_num(uv, nan=1e9), ri, ci, grey)
    return frame
