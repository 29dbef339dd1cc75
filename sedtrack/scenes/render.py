"""Draw sphere images with exact anti-aliasing, then apply the effects a camera names.

A sphere seen by an orthographic camera is a disc (an axis-aligned ellipse when the
pixel aspect is not 1).  Its edge is drawn by *analytic coverage*: each pixel gets the
exact area of the pixel square inside the ellipse, from a closed-form primitive of the
chord length (:func:`disc_coverage`).  A uniform disc therefore has the exact area
π·rx·ry and the exact edge profile; nothing is sampled.  Markers and shading vary over
the disc, so they are averaged over ``oversample²`` points per pixel and multiplied by
the same coverage.  A pinhole camera sees a sphere as a rotated ellipse, for which this
closed form does not apply: :class:`PinholeSphere` traces 16 × 16 rays through each
pixel its rim crosses (accuracy in tests/scenes/test_pinhole.py).  On a :class:`Disc`
the pixels a marker's edge crosses get 15 × 15 samples (:data:`MARKER_EDGE_SAMPLES`).

Pixel centres sit at integer coordinates (OpenCV, docs/architecture.md): pixel (row i,
column j) covers [j − ½, j + ½] × [i − ½, i + ½].

Effects are composed from a list (docs/architecture.md, "Conventions"): a camera renders
only what it names (their parameters are defined in :mod:`sedtrack.scenes.scene`), each
effect drawing from its own seeded random stream.  Whatever the order of the list,
they act in the order light passes through a camera:
shading and specular highlight (on the sphere) → static marks in front (clutter) →
blur (optics) → camera shake (the image moves) → vignetting and uneven backlight
(gradient) → interlacing (fields
captured at two instants) → sensor noise → 8-bit quantisation.  Pixel aspect changes
the projection (:mod:`sedtrack.scenes.scene`), a cylindrical vessel magnifies the
spheres' images across its axis, and the lossy codec (at a bit rate if set) and
dropped frames act when the frames are written (:mod:`sedtrack.cli.simulate`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.scenes import optics
from sedtrack.scenes.motion import Trajectory
from sedtrack.scenes.scene import (
    Blur,
    CameraSpec,
    Clutter,
    Cylinder,
    DroppedFrames,
    Gradient,
    Highlight,
    Interlacing,
    LossyCodec,
    Noise,
    PixelAspect,
    Scene,
    Shading,
    Shake,
    Vignetting,
    effect_name,
)

# --------------------------------------------------------------------------- coverage


def _chord_primitive(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Q(u, v) = ∫_{-1}^{u} clip(v, −h(s), h(s)) ds with h(s) = √(1 − s²).

    The area of the unit disc inside [u0, u1] × [v0, v1] is
    Q(u1, v1) − Q(u0, v1) − Q(u1, v0) + Q(u0, v0): the chord of the disc at abscissa s
    runs from −h(s) to h(s), so its part below v has length clip(v, −h, h) + h and the
    h terms cancel in the difference.  For |s| < w = √(1 − v²) the clip is v; outside it
    is sign(v)·h(s), whose primitive is H(s) = (s·h(s) + asin s)/2.
    """
    u = np.clip(u, -1.0, 1.0)
    w = np.sqrt(np.clip(1.0 - v * v, 0.0, None))
    sg = np.sign(v)

    def prim(s):
        return 0.5 * (s * np.sqrt(np.clip(1.0 - s * s, 0.0, None)) + np.arcsin(s))

    left = sg * (prim(np.minimum(u, -w)) - prim(-1.0))
    middle = v * (np.clip(u, -w, w) + w)
    right = sg * (prim(np.maximum(u, w)) - prim(w))
    return left + middle + right


def disc_coverage(
    shape: tuple[int, int], x: float, y: float, rx: float, ry: float | None = None
) -> tuple[tuple[slice, slice], np.ndarray]:
    """Exact fraction of each pixel inside the ellipse ((c−x)/rx)² + ((r−y)/ry)² ≤ 1.

    Parameters
    ----------
    shape : (rows, cols) of the frame.
    x, y : centre, column and row in pixels (pixel centres at integers).
    rx, ry : semi-axes along columns and rows in pixels (``ry`` defaults to ``rx``).

    Returns
    -------
    (rows, cols) slices of the frame holding the bounding box (clipped to the frame),
    and the coverage in [0, 1] over that box (float64).  The box is empty when the
    ellipse lies outside the frame.
    """
    ry = rx if ry is None else ry
    if not (rx > 0 and ry > 0):
        raise ValueError(f"disc semi-axes must be > 0, got rx={rx}, ry={ry}")
    n_rows, n_cols = shape
    c0 = max(int(np.floor(x - rx + 0.5)), 0)
    c1 = min(int(np.ceil(x + rx - 0.5)), n_cols - 1)
    r0 = max(int(np.floor(y - ry + 0.5)), 0)
    r1 = min(int(np.ceil(y + ry - 0.5)), n_rows - 1)
    box = (slice(r0, max(r1 + 1, r0)), slice(c0, max(c1 + 1, c0)))
    if c1 < c0 or r1 < r0:
        return box, np.zeros((0, 0))
    u = (np.arange(c0, c1 + 2) - 0.5 - x) / rx  # pixel edges, normalised
    v = (np.arange(r0, r1 + 2) - 0.5 - y) / ry
    q = _chord_primitive(u[None, :], v[:, None])
    area = q[1:, 1:] - q[1:, :-1] - q[:-1, 1:] + q[:-1, :-1]
    return box, np.clip(area * (rx * ry), 0.0, 1.0)


# --------------------------------------------------------------------------- surfaces


@dataclass(frozen=True)
class Surface:
    """What a sphere's visible hemisphere looks like, in the camera's basis.

    Directions are unit 3-vectors (column axis, row axis, towards the camera), already
    rotated with the sphere.  Each marker multiplies the sphere's grey level by its
    ``level`` where it is painted; shading multiplies by ambient + (1 − ambient)·max(n·l, 0).

    Attributes
    ----------
    stripes : ((normal, sin_half_width, level), ...): a great-circle band, the points p
        with |p·normal| ≤ sin_half_width.
    dots : ((direction, cos_radius, level), ...): a cap, the points with p·direction ≥
        cos_radius.
    light : (direction, ambient) or None: Lambertian shading towards ``direction``.
    """

    stripes: tuple = ()
    dots: tuple = ()
    light: tuple | None = None

    def factor(self, u: np.ndarray, v: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """Brightness multiplier at the surface normal (u, v, w) in the camera's basis.

        ``w`` (towards the camera) defaults to the visible √(1 − u² − v²), which is the
        orthographic case; a pinhole camera passes the normal where its ray hits.
        """
        if w is None:
            w = np.sqrt(np.clip(1.0 - u * u - v * v, 0.0, None))
        out = self.marks(u, v, w)
        if self.light is not None:
            (lx, ly, lz), ambient = self.light
            lam = np.clip(lx * u + ly * v + lz * w, 0.0, None)
            out = out * (ambient + (1.0 - ambient) * lam)
        return out

    def marks(self, u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The markers' part of :meth:`factor` alone (1 where nothing is painted)."""
        out = np.ones(np.broadcast(u, v).shape)
        for n, sin_hw, level in self.stripes:
            out = np.where(np.abs(n[0] * u + n[1] * v + n[2] * w) <= sin_hw, out * level, out)
        for d, cos_r, level in self.dots:
            out = np.where(d[0] * u + d[1] * v + d[2] * w >= cos_r, out * level, out)
        return out

    @property
    def uniform(self) -> bool:
        """True when the surface has no markers and no shading."""
        return not self.stripes and not self.dots and self.light is None


@dataclass(frozen=True)
class Disc:
    """One sphere's image.

    Attributes
    ----------
    x, y : centre, column and row in pixels.
    rx, ry : semi-axes in pixels along columns and rows (``ry`` None: equal to ``rx``).
    level : grey level of the sphere (0–255 scale).
    depth : distance from the camera along its view axis; farther discs are drawn first
        and nearer ones cover them.
    surface : markers and shading, in the camera's basis.
    """

    x: float
    y: float
    rx: float
    ry: float | None = None
    level: float = 255.0
    depth: float = 0.0
    surface: Surface = field(default_factory=Surface)

    def paint(self, shape: tuple[int, int], oversample: int):
        """(box, coverage, value) over the bounding box: exact coverage, and the grey
        level times the surface factor averaged over ``oversample²`` points a pixel,
        :data:`MARKER_EDGE_SAMPLES`² where a marker's edge may cross the pixel
        (:func:`_marker_edges`)."""
        box, cov = disc_coverage(shape, self.x, self.y, self.rx, self.ry)
        if cov.size == 0 or self.surface.uniform:
            return box, cov, self.level
        ry = self.rx if self.ry is None else self.ry

        def normal(cols, rows):
            u, v = (cols - self.x) / self.rx, (rows - self.y) / ry
            return u, v, np.sqrt(np.clip(1.0 - u * u - v * v, 0.0, None))

        n = normal(*_subsamples(box, oversample))
        value = self.surface.factor(*n).mean(axis=-1)
        edges = _marker_edges(self.surface.marks(*n))
        if edges.any():
            ri, ci = np.nonzero(edges)
            offs = _subsamples((slice(0, 1), slice(0, 1)), MARKER_EDGE_SAMPLES)
            cols = ci[:, None] + box[1].start + offs[0][0, 0]
            rows = ri[:, None] + box[0].start + offs[1][0, 0]
            value[ri, ci] = self.surface.factor(*normal(cols, rows)).mean(axis=-1)
        return box, cov, self.level * value


#: Sub-pixel samples per axis in a pixel a marker's edge may cross.  With ``oversample``
#: = 3 alone an edge's position within a pixel is known to a third of a pixel where it
#: runs along the pixel grid, which biases a stripe's image angle; with 15 the error left
#: is the angle measurement's own (reports/fitting/rotation_bias.md compares 3 × 3 with
#: 15 × 15 marker edges).
MARKER_EDGE_SAMPLES = 15


def _marker_edges(marks: np.ndarray) -> np.ndarray:
    """Pixels a marker's edge may cross, from the markers' factor at each pixel's
    sub-samples (rows, cols, n²): those where the factor varies over the sub-samples
    of the pixel and its eight neighbours (an edge that passes between a pixel's outer
    sub-samples and its side leaves each pixel's own sub-samples equal)."""
    kernel = np.ones((3, 3), np.uint8)
    high = cv2.dilate(marks.max(axis=-1).astype(np.float32), kernel)
    low = cv2.erode(marks.min(axis=-1).astype(np.float32), kernel)
    return high > low


def _subsamples(box: tuple[slice, slice], n: int):
    """Column and row coordinates, shape (rows, cols, n²), of an n × n grid of points
    centred in each pixel of ``box`` (their mean is the pixel centre exactly)."""
    offs = (np.arange(n) + 0.5) / n - 0.5
    du, dv = np.repeat(offs, n), np.tile(offs, n)
    cols = np.arange(box[1].start, box[1].stop, dtype=float)
    rows = np.arange(box[0].start, box[0].stop, dtype=float)
    shape = (len(rows), len(cols), n * n)
    return (
        np.broadcast_to(cols[None, :, None] + du, shape),
        np.broadcast_to(rows[:, None, None] + dv[None, None, :], shape),
    )


@dataclass(frozen=True)
class PinholeSphere:
    """A sphere seen by a pinhole camera, drawn by supersampling its rays.

    A ray through image point (col, row) has direction r = ((col − cx)/fx, (row − cy)/fy, 1)
    in the camera frame (column axis, row axis, viewing direction) with the optical centre
    at the origin.  It meets the sphere of radius ``radius`` centred at ``centre`` when
    |r|²a² ≥ |r × P|², at the nearer root t = (r·P − √disc)/|r|², where the
    surface normal (t r − P)/a gives markers and shading.  The image is an ellipse (not
    axis-aligned in general), so the edge is sampled with ``samples²`` rays in each
    pixel it crosses rather than computed in closed form.  The crossed pixels are found
    from the pixel centres, which assumes an image several pixels across.

    Attributes
    ----------
    centre : (X, Y, Z) of the sphere's centre in the camera frame (m), Z > radius.
    radius : sphere radius (m).
    fx, fy : focal lengths in pixels along columns and rows.
    cx, cy : principal point (pixels).
    level, depth, surface : as for :class:`Disc`; ``surface`` in the camera's basis
        (column, row, towards the camera).
    samples : rays per pixel and axis.
    """

    centre: tuple[float, float, float]
    radius: float
    fx: float
    fy: float
    cx: float
    cy: float
    level: float = 255.0
    depth: float = 0.0
    surface: Surface = field(default_factory=Surface)
    samples: int = 16

    def __post_init__(self):
        if not self.centre[2] > self.radius > 0:
            raise ValueError(
                f"pinhole sphere: centre depth {self.centre[2]!r} must exceed the "
                f"radius {self.radius!r} > 0 (the camera is outside the sphere)"
            )

    def _box(self, shape: tuple[int, int]) -> tuple[slice, slice]:
        """Pixels that can see the sphere: the projected tangent circle, plus one pixel."""
        p = np.asarray(self.centre, float)
        rho2 = p @ p
        k = 1 - self.radius**2 / rho2
        axis = p / math.sqrt(rho2)
        e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        ang = np.linspace(0, 2 * np.pi, 721)
        rim = (p * k)[:, None] + self.radius * math.sqrt(k) * (
            np.outer(e1, np.cos(ang)) + np.outer(e2, np.sin(ang))
        )
        cols = self.cx + self.fx * rim[0] / rim[2]
        rows = self.cy + self.fy * rim[1] / rim[2]
        n_rows, n_cols = shape
        c0, c1 = max(int(np.floor(cols.min())) - 1, 0), min(int(np.ceil(cols.max())) + 1, n_cols)
        r0, r1 = max(int(np.floor(rows.min())) - 1, 0), min(int(np.ceil(rows.max())) + 1, n_rows)
        return slice(r0, max(r1, r0)), slice(c0, max(c1, c0))

    def _rays(self, u: np.ndarray, v: np.ndarray):
        """For image points (u, v): whether their rays hit, and the surface normal there."""
        rx, ry = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        px, py, pz = self.centre
        rr = rx * rx + ry * ry + 1.0
        # (r·P)² − |r|²(|P|² − a²) = |r|²a² − |r × P|², free of the cancellation of the
        # first form when the sphere is far away
        disc = rr * self.radius**2 - (
            (ry * pz - py) ** 2 + (px - rx * pz) ** 2 + (rx * py - ry * px) ** 2
        )
        hit = disc >= 0
        t = (rx * px + ry * py + pz - np.sqrt(np.clip(disc, 0.0, None))) / rr
        normal = (
            (t * rx - px) / self.radius,
            (t * ry - py) / self.radius,
            (pz - t) / self.radius,
        )  # last component: towards the camera
        return hit, normal

    def paint(self, shape: tuple[int, int], oversample: int):
        """(box, coverage, value): coverage from ``samples²`` rays in each pixel the rim
        crosses (pixels whose 3 × 3 neighbourhood of centres is mixed), the surface from
        ``oversample²`` rays a pixel."""
        box = self._box(shape)
        if box[0].stop <= box[0].start or box[1].stop <= box[1].start:
            return box, np.zeros((0, 0)), self.level
        u, v = _subsamples(box, 1)
        inside = self._rays(u[..., 0], v[..., 0])[0]
        pad = np.pad(inside, 1, mode="edge")
        n_r, n_c = inside.shape
        near = [pad[a : a + n_r, b : b + n_c] for a in range(3) for b in range(3)]
        rim = np.logical_or.reduce(near) & ~np.logical_and.reduce(near)
        cov = inside.astype(float)
        ri, ci = np.nonzero(rim)
        offs = _subsamples((slice(0, 1), slice(0, 1)), self.samples)
        hit, _ = self._rays(
            ci[:, None] + box[1].start + offs[0][0, 0], ri[:, None] + box[0].start + offs[1][0, 0]
        )
        cov[ri, ci] = hit.mean(axis=-1)
        if self.surface.uniform:
            return box, cov, self.level
        hit, normal = self._rays(*_subsamples(box, oversample))
        f = np.where(hit, self.surface.factor(*normal), 0.0)
        n_hit = hit.sum(axis=-1)
        value = np.divide(f.sum(axis=-1), n_hit, out=np.ones(cov.shape), where=n_hit > 0)
        return box, cov, self.level * value


def render_frame(
    shape: tuple[int, int],
    discs,
    background: float | np.ndarray = 0.0,
    oversample: int = 3,
) -> np.ndarray:
    """One clean grey frame (float64, unquantised) of the given discs.

    ``discs`` holds :class:`Disc` (orthographic) or :class:`PinholeSphere` images.  Each
    is composited over what is behind it with its coverage c:
    pixel ← (1 − c)·pixel + c·level·(mean surface factor).  A uniform :class:`Disc` on a
    uniform background is exact; markers and shading are sampled (``oversample²`` points
    a pixel).  ``background`` is a grey level or a full frame (e.g. a plane's band).
    """
    if oversample < 1:
        raise ValueError(f"oversample must be ≥ 1, got {oversample}")
    frame = np.empty(shape, dtype=np.float64)
    frame[...] = background
    for disc in sorted(discs, key=lambda d: -d.depth):
        box, cov, value = disc.paint(shape, oversample)
        if cov.size == 0:
            continue
        patch = frame[box]
        patch += cov * (value - patch)
    return frame


# --------------------------------------------------------------------------- camera


def effect_streams(seed: int, camera: str, effects) -> dict[str, np.random.Generator]:
    """One independent random stream per effect, keyed by effect name.

    Each stream is seeded from (scene seed, camera name, effect name), so adding or
    removing one effect leaves every other effect's random numbers unchanged.
    """
    out = {}
    for eff in effects:
        name = effect_name(eff)
        key = [seed, *camera.encode(), 0, *name.encode()]
        out[name] = np.random.default_rng(np.random.SeedSequence(key))
    return out


def _one(effects, cls):
    found = [e for e in effects if isinstance(e, cls)]
    if len(found) > 1:
        raise ValueError(f"effect {effect_name(found[0])!r} named more than once")
    return found[0] if found else None


class Camera:
    """Turns the discs of one or two fields into 8-bit frames with the named effects.

    Parameters
    ----------
    shape : (rows, cols).
    effects : effect instances (see :data:`EFFECTS`); only these act.
    seed : the scene seed; each effect gets its own stream (:func:`effect_streams`).
    name : the camera's name, part of each stream's seed.
    oversample : sub-pixel samples per axis for markers and shading.
    """

    def __init__(self, shape, effects=(), seed=0, name="camera", oversample=3):
        self.shape = tuple(shape)
        self.effects = tuple(effects)
        self.oversample = oversample
        self.streams = effect_streams(seed, name, self.effects)
        self.blur = _one(self.effects, Blur)
        self.noise = _one(self.effects, Noise)
        self.interlacing = _one(self.effects, Interlacing)
        for cls in (Shading, Vignetting, PixelAspect, LossyCodec, DroppedFrames):
            _one(self.effects, cls)
        self.highlight = _one(self.effects, Highlight)
        self.vignette = _illumination(
            self.shape, _one(self.effects, Vignetting), _one(self.effects, Gradient)
        )
        self.clutter = _clutter(self.shape, _one(self.effects, Clutter))
        self.shake = _one(self.effects, Shake)
        #: the shake's (dx, dy) of each frame made so far (px)
        self.shifts: list[tuple[float, float]] = []
        _one(self.effects, Cylinder)

    @property
    def n_fields(self) -> int:
        """2 when interlaced (two instants per frame), else 1."""
        return 2 if self.interlacing else 1

    def frame(self, fields, background=0.0) -> np.ndarray:
        """One uint8 frame from ``fields``: a list of disc lists, one per field instant.

        With interlacing the first field fills the even rows ('top' order) or the odd
        rows ('bottom'), the second field the others.
        """
        if len(fields) != self.n_fields:
            raise ValueError(f"expected {self.n_fields} field(s), got {len(fields)}")
        imgs = [
            self._blurred(
                self._in_front(render_frame(self.shape, f, background, self.oversample), f)
            )
            for f in fields
        ]
        if self.shake is not None:  # the scene moves in the frame; the lens does not
            shift = self._shaken()  # one per frame: both fields move alike
            imgs = [_moved(im, *shift) for im in imgs]
        img = imgs[0]
        if self.interlacing:
            second = 1 if self.interlacing.field_order == "top" else 0
            img[second::2] = imgs[1][second::2]
        if self.vignette is not None:  # per pixel, so it commutes with taking rows
            img *= self.vignette
        if self.noise:
            img += self.noise.sigma * self.streams["noise"].standard_normal(
                self.shape, dtype=np.float32
            )
        np.rint(img, out=img)
        np.clip(img, 0, 255, out=img)
        return img.astype(np.uint8)

    def _shaken(self) -> tuple[float, float]:
        """The next frame's shake (a damped random walk, :class:`Shake`)."""
        dx, dy = self.shifts[-1] if self.shifts else (0.0, 0.0)
        keep = 1.0 - self.shake.return_rate
        step = self.shake.sigma_px * self.streams["shake"].standard_normal(2)
        self.shifts.append((float(keep * dx + step[0]), float(keep * dy + step[1])))
        return self.shifts[-1]

    def _in_front(self, img: np.ndarray, discs) -> np.ndarray:
        """The field with each sphere's highlight added and the static marks drawn in
        front (both before the blur: they are in the scene, the blur in the optics)."""
        if self.highlight is not None:
            img = img.astype(np.float64)
            h = self.highlight
            rows, cols = self.shape
            yy, xx = np.mgrid[0:rows, 0:cols]
            for d in discs:
                r = float(getattr(d, "rx", 0.0))
                if not r > 0:
                    continue
                cx, cy = d.x - h.offset * r / np.sqrt(2.0), d.y - h.offset * r / np.sqrt(2.0)
                s2 = (h.size * r) ** 2
                img += h.strength * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2.0 * s2))
            img = np.minimum(img, 255.0)
        if self.clutter is not None:
            cover, grey = self.clutter
            img = img * (1.0 - cover) + grey * cover
        return img

    def _blurred(self, img: np.ndarray) -> np.ndarray:
        """The field as float32 (ample for 8-bit output), blurred if blur is named."""
        img = img.astype(np.float32)
        if self.blur:
            img = cv2.GaussianBlur(img, (0, 0), self.blur.sigma_px, borderType=cv2.BORDER_REPLICATE)
        return img

    def dropped(self, n_frames: int) -> np.ndarray:
        """Boolean mask of the frames lost to the dropped-frames effect (none if absent)."""
        eff = _one(self.effects, DroppedFrames)
        if eff is None:
            return np.zeros(n_frames, dtype=bool)
        return self.streams["dropped_frames"].random(n_frames) < eff.probability


def _moved(img: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """``img`` moved by (dx, dy) px, bilinear, the border repeated."""
    m = np.float32([[1.0, 0.0, dx], [0.0, 1.0, dy]])
    rows, cols = img.shape
    return cv2.warpAffine(
        img, m, (cols, rows), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )


def _illumination(shape, vig: Vignetting | None, grad: Gradient | None):
    """The lens's and the light's brightness factor per pixel (None: neither named)."""
    if vig is None and grad is None:
        return None
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    dx, dy = xx - (cols - 1) / 2, yy - (rows - 1) / 2
    out = np.ones(shape)
    if vig is not None:
        rho2 = dx**2 + dy**2
        out *= 1.0 - vig.strength * rho2 / rho2.max()
    if grad is not None:
        a = math.radians(grad.angle_deg)
        u = dx * math.cos(a) + dy * math.sin(a)
        out *= 1.0 + grad.strength * u / max(float(np.abs(u).max()), 1e-12)
    return out.astype(np.float32)


def _clutter(shape, clutter: Clutter | None):
    """(coverage per pixel, grey) of the static marks (None: not named): each mark
    covers rows [top, top + width) exactly (a pixel row i spans [i - 1/2, i + 1/2])."""
    if clutter is None:
        return None
    rows, cols = shape
    lo = np.arange(rows) - 0.5
    cover_rows = np.zeros(rows)
    top = clutter.first_px
    while top < rows:
        cover_rows += np.clip(
            np.minimum(lo + 1.0, top + clutter.width_px) - np.maximum(lo, top), 0, 1
        )
        top += clutter.spacing_px
    edge = clutter.length * cols - 0.5  # the marks end at this column edge
    cover_cols = np.clip(edge - (np.arange(cols) - 0.5), 0.0, 1.0)
    return np.clip(cover_rows[:, None] * cover_cols[None, :], 0.0, 1.0), clutter.grey


# --------------------------------------------------------------------------- scenes


def scene_discs(scene: Scene, camera: CameraSpec, traj: Trajectory, k: int) -> list:
    """The sphere images ``camera`` sees at instant ``k`` of ``traj``.

    :class:`Disc` for an orthographic camera, :class:`PinholeSphere` for a pinhole one,
    :class:`sedtrack.scenes.traced.TracedSphere` for one with optics effects
    (:mod:`sedtrack.scenes.optics`: distortion, tilt, the vessel), and only then.
    """
    traced = None
    if optics.named(camera):
        from sedtrack.scenes.traced import TracedSphere  # it builds on this module

        traced = traced_camera(camera)
    sx, sy = camera.scale_xy
    shading = camera.effect(Shading)
    cylinder = camera.effect(Cylinder)
    if cylinder is not None and camera.pinhole_distance_m is not None:
        raise ValueError(f"cameras.{camera.name}: the cylinder effect needs an orthographic camera")
    light = None
    if shading is not None:
        lv = np.asarray(shading.light, float)
        light = (camera.in_camera_basis(lv / np.linalg.norm(lv)), shading.ambient)
    out = []
    for sphere, centre, phi in (
        (scene.heavy, traj.heavy[k], traj.phi1[k]),
        (scene.light, traj.light[k], traj.phi2[k]),
    ):
        if sphere is None:
            continue
        surface = Surface(*_marker_geometry(sphere.markers, phi, traj.azimuth, camera), light=light)
        if traced is not None:
            basis = CAMERA_BASES[camera.name]
            out.append(
                TracedSphere(
                    traced, tuple(centre), sphere.radius_m, basis, sphere.grey, 0.0, surface
                )
            )
            continue
        if camera.pinhole_distance_m is not None:
            w, h = camera.resolution
            q = camera.camera_frame(centre)
            dist = camera.pinhole_distance_m
            out.append(
                PinholeSphere(
                    tuple(map(float, q)),
                    sphere.radius_m,
                    sx * dist,
                    sy * dist,
                    (w - 1) / 2,
                    (h - 1) / 2,
                    sphere.grey,
                    float(q[2]),
                    surface,
                )
            )
            continue
        col, row, depth = camera.project(centre)
        m = 1.0
        if cylinder is not None:  # magnified across the vessel's axis
            m = cylinder.magnification
            axis = (camera.resolution[0] - 1) / 2 if cylinder.axis_px is None else cylinder.axis_px
            col = axis + m * (col - axis)
        out.append(
            Disc(
                float(col),
                float(row),
                sphere.radius_m * sx * m,
                sphere.radius_m * sy,
                sphere.grey,
                float(depth),
                surface,
            )
        )
    return out


@functools.lru_cache(maxsize=4)
def traced_camera(camera: CameraSpec):
    """The rays of every pixel corner of a camera with optics effects (traced once)."""
    from sedtrack.scenes.traced import TracedCamera  # it builds on this module

    return TracedCamera(optics.Optics(camera), camera.resolution[::-1])


def scene_background(scene: Scene, camera: CameraSpec) -> float | np.ndarray:
    """The background grey level, or a frame with the plane's band (side view, plane).

    The band fills the rows above the plane's face with exact coverage of its edge.
    """
    bg = scene.background.grey
    if scene.kind != "plane" or camera.name != "side":
        return bg
    w, h = camera.resolution
    _, edge, _ = camera.project(np.array([0.0, 0.0, scene.motion.plane_z_m]))
    rows = np.arange(h)[:, None]
    cover = np.clip(float(edge) - (rows - 0.5), 0.0, 1.0)
    return np.broadcast_to(bg + cover * (scene.background.plane_grey - bg), (h, w)).copy()


def _marker_geometry(markers, phi: float, azimuth: float, camera: CameraSpec):
    """(stripes, dots) for :class:`Surface`, turned by φ about n, in the camera's axes.

    With e = (cos ψ, sin ψ, 0), n = e × z = (sin ψ, −cos ψ, 0): the direction at angle α
    is d(α) = cos α z − sin α e (z turned by α about n), the stripe's great circle through
    n and d(α) has normal cos α e + sin α z, and a turn by φ adds φ to α
    (:class:`sedtrack.scenes.scene.Marker`).
    """
    e = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    n = np.array([math.sin(azimuth), -math.cos(azimuth), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    stripes, dots = [], []
    for mk in markers:
        a = math.radians(mk.angle_deg) + phi
        if mk.kind == "stripe":
            m = math.cos(a) * e + math.sin(a) * z
            stripes.append(
                (camera.in_camera_basis(m), math.sin(math.radians(mk.width_deg) / 2), mk.level)
            )
        else:
            el = math.radians(mk.elevation_deg)
            d = math.cos(el) * (math.cos(a) * z - math.sin(a) * e) + math.sin(el) * n
            dots.append(
                (camera.in_camera_basis(d), math.cos(math.radians(mk.radius_deg)), mk.level)
            )
    return tuple(stripes), tuple(dots)
