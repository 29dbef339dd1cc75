"""Sub-pixel circle edge fitting: a least-squares fit of disc images to the grey levels.

The image near the rims is modelled as a background ``B`` (a fitted constant, or a
given per-pixel background model plus a fitted offset) with discs of uniform grey level
``I_k`` painted over it, each pixel taking the fraction of its area that each disc
covers (:func:`~sedtrack.tracking.coverage.edge_coverage`), blurred by a Gaussian of
fitted standard deviation (:func:`~sedtrack.tracking.coverage.blurred_coverage`; sharp
video fits 0, the exact pixel).  Discs whose images overlap are
composited front to back: the visible part of a disc behind is its coverage less the
part a disc in front covers too (:func:`overlap`: exact for blurred discs that touch
and, for sharp discs, except in the few pixels where two rims cross).  Discs that do
not overlap add their disjoint areas, which is exact, so two touching spheres with a
sub-pixel gap are fitted jointly without bias.

Only pixels within a band around the current rims enter the fit, so a painted marker
inside the disc matters only where it reaches the rim; in the exact stage those
pixels, and any others whose residual exceeds both four robust standard deviations and
a fifth of the contrast, are given zero weight, re-decided at every iteration; once the
fit moves by less than 0.1 px per iteration their eight neighbours are dropped too,
which removes the pixels a marker only partly covers.  The first stages use a blurred
edge model (a pixel 4 and 2 pixels wide) to widen the basin of convergence; the last
uses the exact pixel.

A lamp beside the camera shades each sphere (Lambert: darker towards the limb and
away from the lamp) and the optics blur it; a uniform sharp disc fitted to such an
image comes out too small, its centre pulled
towards the light.  With ``shaded``
:func:`fit_discs` models each disc's grey level as ``level + max(s . n, 0)`` (``n``
the sphere's surface normal, ``s`` a fitted shading vector): each sphere is fitted
alone first (the other's pixels left out), then the
discs jointly with shading and blur held.  :func:`shading_evident` and
:func:`prefers_shading` decide when that model is needed, so uniform discs keep the
uniform fit.

:func:`fit_discs` is the fast path (Gauss-Newton on the band with the analytic
Jacobian); :func:`fit_discs_reference` minimises the same objective over every pixel
of the window with :func:`scipy.optimize.least_squares` and a finite-difference
Jacobian, for testing the fast path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.special import log_ndtr

from sedtrack.tracking.coverage import blurred_coverage, coverage, footprint

#: Blurred-pixel widths of the successive stages of a fit (the last is the exact pixel).
STAGES = (4.0, 2.0, 1.0)
#: Half-width of the band of pixels around each rim in the exact stage, pixels.
BAND = 3.0
#: Fewer than this fraction of a disc's rim visible (in the frame and not hidden): occluded.
MIN_RIM = 0.35
#: A first step larger than this (px) shows a tracking start was not near.
NEAR_LIMIT = 0.25
#: A fit whose last step still exceeds this (px) has not converged.
LOOSE_TOL = 1e-2
#: A disc behind another showing a crescent narrower than this (pixels) is occluded.
MIN_CLEARANCE = 2.0
#: A fit whose radius falls below this (px) has lost the disc: half a pixel is not
#: resolved, and the coverage model needs a radius > 0.
MIN_RADIUS = 0.5


@dataclass(frozen=True)
class DiscFit:
    """Result of a joint fit of k discs.

    ``params`` is (k, 4): x, y, r, grey level; ``background`` the fitted (or mean
    given) background level; ``rim`` the visible fraction of each rim; ``rms`` the
    residual RMS of the pixels kept in the last stage; ``converged`` whether the last
    step of the last stage was below :data:`LOOSE_TOL` (or the tolerance asked);
    ``order`` the compositing order, front first;
    ``score`` the RMS of the residuals truncated at the rejection threshold over every
    pixel of the band, which compares fits with different pixels rejected (the
    objective of the rejection, a truncated quadratic); ``threshold`` that threshold;
    ``shade`` the (k, 3) shading vectors of a shaded fit (column, row and camera
    components, grey levels; see :func:`model`), None for uniform discs; ``blur`` the
    Gaussian blur of the last stage (standard deviation, px; 0: sharp);
    ``centre_sigma`` the (k, 2) standard errors of the centres' x and y (columns and
    this image's rows, px) from the last Gauss-Newton step (:func:`centre_errors`;
    NaN where the fit had no pixels), None for a fit not from :func:`fit_discs` or
    :func:`fit_shaded`.
    """

    params: np.ndarray
    background: float
    rim: np.ndarray
    border: np.ndarray
    rms: float
    converged: bool
    order: tuple[int, ...]
    score: float = np.nan
    threshold: float = np.nan
    shade: np.ndarray | None = None
    blur: float = 0.0
    centre_sigma: np.ndarray | None = None

    @property
    def poor(self) -> bool:
        """Not converged, or a score above half the rejection threshold: the model does
        not describe the band (a fit stuck off its discs has most band pixels rejected)."""
        return not self.converged or not self.score <= 0.5 * self.threshold


def offsets(px, py, p: np.ndarray):
    """(dx, dy, rho), each (k, N): each pixel's offset from each disc's centre, and
    its distance."""
    dx, dy = px[None, :] - p[:, 0:1], py[None, :] - p[:, 1:2]
    return dx, dy, np.sqrt(dx * dx + dy * dy)


def edge_normals(px, py, p: np.ndarray, width: float = 1.0, height: float = 1.0, offset=None):
    """(cos, sin, hi, lo), each (k, N): each pixel's outward normal from each disc's
    centre and the pixel's footprint along it (:func:`coverage.footprint`);
    ``offset``, optional, is :func:`offsets` of the same pixels and discs."""
    dx, dy, rho = offsets(px, py, p) if offset is None else offset
    inv = 1.0 / (rho + 1e-12)
    c, s = dx * inv, dy * inv
    # a pixel at a centre has no normal: any will do (it lies a radius inside the rim),
    # and a footprint needs one
    c = np.where(rho > 1e-9, c, 1.0)
    return (c, s, *footprint(c, s, width, height))


def _overlaps(p: np.ndarray) -> np.ndarray:
    """(k, k) boolean: do the discs' images overlap (centre distance < sum of radii)."""
    k = len(p)
    ov = np.zeros((k, k), bool)
    q = p[:, :3].tolist()  # a few discs: plain floats cost less than (k, k) arrays
    for i in range(k):
        for j in range(i + 1, k):
            d = math.hypot(q[i][0] - q[j][0], q[i][1] - q[j][1])
            ov[i, j] = ov[j, i] = d < q[i][2] + q[j][2]
    return ov


def shading_basis(px, py, p: np.ndarray, normals, rho=None):
    """(3, k, N): the sphere's surface normal (u, v, w) under each pixel, per disc.

    ``u, v`` are the normal's components along the column and row axes and ``w``
    towards the camera, ``w = sqrt(1 - rho^2 / r^2)`` (0 outside the rim); a matte
    sphere under a distant light ``l`` is ``ambient + max(l . (u, v, w), 0)`` times
    its albedo (Lambert's law), which :func:`sedtrack.model` fits as ``level + max(s . (u, v,
    w), 0)`` with ``s`` the disc's shading vector.  ``rho``, optional: the pixels'
    distances from the centres (:func:`offsets`).
    """
    cos_a, sin_a = normals[0], normals[1]
    if rho is None:
        rho = offsets(px, py, p)[2]
    q = np.minimum(rho / np.abs(p[:, 2:3]), 1.0)
    return np.stack([cos_a * q, sin_a * q, np.sqrt(1.0 - q * q)])


def overlap(c1: np.ndarray, c2: np.ndarray, rho: np.ndarray):
    """The part of a pixel two discs both cover, from their coverages ``c1, c2`` and the
    cosine ``rho`` of the angle between their outward normals there, with its
    derivatives: (both, d both / d c1, d both / d c2).

    Seen at the scale of the blur, two rims are straight edges, and the part of a
    blurred pixel inside both is a bivariate normal probability with correlation
    ``rho``.  For rims facing each other (rho < 0: touching discs, the pixel in the gap
    between them) it is interpolated linearly in ``t = (2 / pi) asin(rho)`` between
    ``c1 c2`` (rho = 0, rims at right angles, exact) and ``max(c1 + c2 - 1, 0)`` (rho =
    -1, exact: discs apart add their coverages at any blur): within 0.033 of the
    bivariate probability, and exact at the half levels.  For rims on the same side
    (rho > 0: one disc in front of the other) it is ``c1 c2``, as the renderers
    (:mod:`sedtrack.scenes.render`, tests/tracking/frames.py) composite a pixel; exact
    where one disc covers the pixel wholly, approximate in the pixels where two rims
    cross (nested rims there share ``min(c1, c2)``).
    """
    prod = c1 * c2
    d1, d2 = c2, c1
    if np.all(rho >= 0.0):
        return prod, d1, d2
    t = np.maximum(-np.arcsin(np.clip(rho, -1.0, 1.0)) * (2.0 / np.pi), 0.0)
    both = (c1 + c2) > 1.0
    out = (1.0 - t) * prod + t * np.where(both, c1 + c2 - 1.0, 0.0)
    return out, (1.0 - t) * d1 + t * both, (1.0 - t) * d2 + t * both


def model(
    px,
    py,
    p: np.ndarray,
    bg,
    order,
    width: float = 1.0,
    height: float = 1.0,
    jacobian: bool = False,
    normals=None,
    shade: np.ndarray | None = None,
    rho: np.ndarray | None = None,
    shade_jacobian: bool = True,
    blur: float = 0.0,
    blur_jacobian: bool = False,
):
    """Grey levels of discs ``p`` (k, 4) over background ``bg`` at pixels (px, py).

    Coordinates are in units of the pixel width, so a pixel is ``width`` x ``height``
    and rows sit at ``row * height * row_step`` (see :func:`fit_discs`).  ``bg`` is a
    scalar or an array like ``px``.  ``shade`` (k, 3), optional, makes each disc a
    shaded sphere: its grey level under a pixel is ``level + max(shade . (u, v, w),
    0)`` (:func:`shading_basis`) instead of the uniform ``level``.  ``blur`` is the
    standard deviation (px) of a Gaussian optical blur: each rim's coverage is the
    pixel's convolved with it (:func:`coverage.blurred_coverage`), at the distance
    ``r - rho - blur^2 / (2 r)`` inside the rim (a blurred disc's half level lies that
    far in: the Gaussian's spread along the rim, ``blur^2``, times the curvature
    ``1 / r`` over 2).  With ``jacobian`` also returns the derivatives with respect to
    (x, y, r, level) of each disc, columns in that order, then (with ``shade`` and
    ``shade_jacobian``; left out when the shading is held) to the 3 k shading
    components, then (with ``blur_jacobian``) to the blur, then to a scalar
    background; the derivatives of the shading with respect to the geometry are left
    out (zero at an exact fit, so they move no converged solution).  ``normals`` (from
    :func:`edge_normals`) reuses each pixel's edge normal and pixel footprint from
    nearby centres: they change by O(step / r), which moves neither the residual's
    zero nor the distances, computed exactly here or given as ``rho`` (k, N), the
    pixels' distances from the centres of ``p`` (:func:`offsets`).
    """
    k = len(p)
    ov = _overlaps(p)
    if normals is None or rho is None:
        offset = offsets(px, py, p)
        rho = offset[2]
        if normals is None:
            normals = edge_normals(px, py, p, width, height, offset)
    cos_a, sin_a, hi, lo = normals
    radius = p[:, 2:3]
    if blur > 0.0:
        cov, dens, dblur = blurred_coverage(radius - rho - 0.5 * blur * blur / radius, hi, lo, blur)
        dr = 1.0 + 0.5 * (blur / radius) ** 2  # d(distance) / d(radius)
        dblur = dblur - dens * (blur / radius)  # the curvature term moves with the blur too
    else:
        cov, dens = coverage(radius - rho, hi, lo)
        dr, dblur = 1.0, np.zeros_like(cov)
    amp = p[:, 3:4] - bg  # (k, 1) or (k, N): each disc's step over the background
    if shade is not None:
        # blurred, a pixel near the rim sees the shading where its blurred footprint
        # covers the sphere: on average as deep inside as a normal variable exceeding
        # the depth -d (the inverse Mills ratio), not at the pixel's own place
        seen = rho
        if blur > 0.0:
            spread = math.sqrt(blur * blur + 1.0 / 12.0)
            z = (radius - rho) / spread
            mills = np.exp(-0.5 * z * z - 0.5 * math.log(2.0 * math.pi) - log_ndtr(z))
            seen = np.maximum(rho - spread * mills, 0.0)
        basis = shading_basis(px, py, p, normals, seen)
        lit = np.einsum("km,mkn->kn", shade, basis)
        on = lit >= 0.0  # at 0 (a start without shading) the light may still turn on
        amp = amp + np.where(on, lit, 0.0)
    amp = np.broadcast_to(amp, cov.shape)
    n_shade = 3 * k if shade is not None and shade_jacobian else 0
    n_rows = 4 * k + n_shade + (1 if blur_jacobian else 0) + 1
    if not ov.any():  # disjoint discs: their areas add, all discs at once
        out = bg + np.sum(amp * cov, axis=0)
        if not jacobian:
            return out
        g = amp * dens
        jac_t = np.empty((n_rows, px.size))  # rows: contiguous writes
        jac_t[0 : 4 * k : 4] = g * cos_a
        jac_t[1 : 4 * k : 4] = g * sin_a
        jac_t[2 : 4 * k : 4] = g * dr
        jac_t[3 : 4 * k : 4] = cov
        dlevel = cov
        np.subtract(1.0, np.sum(cov, axis=0), out=jac_t[-1])
        if blur_jacobian:
            np.einsum("kn,kn->n", amp, dblur, out=jac_t[4 * k + n_shade])
    else:
        # a disc behind loses the part of each pixel that a disc in front covers of it
        # (:func:`overlap`)
        rank = {m: i for i, m in enumerate(order)}
        front = [[j for j in range(k) if ov[j, m] and rank[j] < rank[m]] for m in range(k)]
        both = {
            (m, j): overlap(cov[m], cov[j], cos_a[m] * cos_a[j] + sin_a[m] * sin_a[j])
            for m in range(k)
            for j in front[m]
        }
        vis = []
        for m in range(k):
            v = cov[m]
            for j in front[m]:
                v = v - both[m, j][0]
            vis.append(v)
        out = bg + sum(amp[m] * vis[m] for m in range(k))
        if not jacobian:
            return out
        jac_t = np.empty((n_rows, px.size))
        dblur_total = 0.0
        for m in range(k):
            dI_dcov = amp[m]
            for j in front[m]:  # its own loss to the discs in front
                dI_dcov = dI_dcov - amp[m] * both[m, j][1]
            for n in range(k):  # discs behind m lose what m covers
                if m in front[n]:
                    dI_dcov = dI_dcov - amp[n] * both[n, m][2]
            g = dI_dcov * dens[m]
            jac_t[4 * m] = g * cos_a[m]
            jac_t[4 * m + 1] = g * sin_a[m]
            jac_t[4 * m + 2] = g * (dr if np.ndim(dr) == 0 else dr[m])
            jac_t[4 * m + 3] = vis[m]
            dblur_total = dblur_total + dI_dcov * dblur[m]
        dlevel = np.array(vis)
        jac_t[-1] = 1.0 - sum(vis)
        if blur_jacobian:
            jac_t[4 * k + n_shade] = dblur_total
    if n_shade:
        for c in range(3):
            jac_t[4 * k + c : 4 * k + n_shade : 3] = dlevel * on * basis[c]
    return out, jac_t.T


def _rim_visibility(shape, p: np.ndarray, order, spacing: float, n_points: int = 120):
    """Visible fraction of each rim and whether the frame border cuts it (scaled units).

    A rim seen only as a crescent narrower than :data:`MIN_CLEARANCE` beside a disc in
    front counts as not visible: such a sliver does not fix a centre.
    """
    ov = _overlaps(p)
    if (
        not ov.any()
        and all(  # plain floats: a few discs
            x - r >= -0.5
            and x + r <= shape[1] - 0.5
            and (y - r) / spacing >= -0.5
            and (y + r) / spacing <= shape[0] - 0.5
            for x, y, r in p[:, :3].tolist()
        )
    ):
        return np.ones(len(p)), np.zeros(len(p), bool)  # whole rims in view
    t = np.linspace(0, 2 * np.pi, n_points, endpoint=False)
    rank = {m: i for i, m in enumerate(order)}
    rim, border = np.zeros(len(p)), np.zeros(len(p), bool)
    for m in range(len(p)):
        x = p[m, 0] + p[m, 2] * np.cos(t)
        y = p[m, 1] + p[m, 2] * np.sin(t)
        rows = y / spacing
        inframe = (x >= -0.5) & (x <= shape[1] - 0.5) & (rows >= -0.5) & (rows <= shape[0] - 0.5)
        seen = inframe.copy()
        clear = np.full(n_points, np.inf)
        for j in range(len(p)):
            if ov[j, m] and rank[j] < rank[m]:
                clear = np.minimum(clear, np.hypot(x - p[j, 0], y - p[j, 1]) - p[j, 2])
        seen &= clear > 0
        if seen.any() and np.max(clear[seen]) < MIN_CLEARANCE:
            seen[:] = False
        rim[m], border[m] = seen.mean(), not inframe.all()
    return rim, border


def _robust_weights(
    res: np.ndarray,
    contrast: float,
    noise: float | None,
    shape,
    idx: tuple[np.ndarray, np.ndarray],
    grow: bool,
) -> np.ndarray:
    """Zero weight beyond max(4 noise, contrast / 5), and (``grow``) next to such pixels.

    Growing the rejected set by one pixel (8-neighbours) also drops the pixels only
    partly covered by a marker at the rim, whose departure is below the threshold.
    """
    bad = np.abs(res) > _threshold(res, contrast, noise)
    if grow and bad.any():
        img = np.zeros(shape, np.uint8)  # the band's pixels at ``idx`` (rows, columns)
        img[idx] = bad
        bad = cv2.dilate(img, _NEIGHBOURS)[idx].astype(bool)
    return (~bad).astype(float)


_NEIGHBOURS = np.ones((3, 3), np.uint8)


def _threshold(res: np.ndarray, contrast: float, noise: float | None) -> float:
    if noise is None:
        noise = 1.4826 * np.median(np.abs(res - np.median(res)))
    return max(4.0 * noise, 0.2 * contrast)


def _contrast(p, bg, shade=None) -> float:
    """The smallest disc's step over the background at its rim; a shaded sphere's
    (``level + max(s . (u, v, 0), 0)`` there) averaged round the rim,
    ``level + |(s_u, s_v)| / pi``."""
    level = p[:, 3] if shade is None else p[:, 3] + np.hypot(shade[:, 0], shade[:, 1]) / np.pi
    mean = float(bg) if np.ndim(bg) == 0 else float(np.mean(bg))
    return min(abs(v - mean) for v in level.tolist())


class _Window:
    """The frame region around the discs, in scaled coordinates (rows times ``spacing``)."""

    def __init__(self, frame, discs, background, spacing):
        x, y, r = discs[:, 0], discs[:, 1], discs[:, 2]
        m = 2 * max(STAGES) + 3
        j0 = int(max(np.floor((x - r).min() - m), 0))
        j1 = int(min(np.ceil((x + r).max() + m) + 1, frame.shape[1]))
        i0 = int(max(np.floor((y - r / spacing).min() - m / spacing), 0))
        i1 = int(min(np.ceil((y + r / spacing).max() + m / spacing) + 1, frame.shape[0]))
        sl = (slice(i0, max(i1, i0)), slice(j0, max(j1, j0)))
        self.raw = frame[sl]
        self.spacing = spacing
        self.xs = np.arange(sl[1].start, sl[1].stop, dtype=float)  # column coordinates
        self.ys = np.arange(sl[0].start, sl[0].stop, dtype=float) * spacing  # row coordinates
        self.origin = (j0, i0)
        self.bg = background[sl].astype(float) if isinstance(background, np.ndarray) else None

    @property
    def img(self) -> np.ndarray:
        return self.raw.astype(float)

    @property
    def x(self) -> np.ndarray:
        return np.broadcast_to(self.xs[None, :], self.raw.shape)

    @property
    def y(self) -> np.ndarray:
        return np.broadcast_to(self.ys[:, None], self.raw.shape)

    def band(self, p: np.ndarray, band: float):
        """Mask (uint8), then x, y, grey and (rows, cols) of the pixels within ``band`` of
        a rim.

        The ring of each disc is drawn by ``cv2.ellipse`` (sub-pixel, 1/16 px), a little
        wider than asked (a superset does not bias the fit, only costs time).
        """
        sel = np.zeros(self.raw.shape, np.uint8)
        j0, i0 = self.origin
        one = 1 << 4
        # OpenCV's thick rings reach about +-1.6 px at thickness 2 and +-(t/2 + 1) at odd t
        thick = 2 if band <= 1.5 else 2 * int(np.ceil(band)) + 1
        for m in range(len(p)):
            centre = (
                int(round((p[m, 0] - j0) * one)),
                int(round((p[m, 1] / self.spacing - i0) * one)),
            )
            axes = (
                max(int(round(p[m, 2] * one)), 1),
                max(int(round(p[m, 2] / self.spacing * one)), 1),
            )
            cv2.ellipse(sel, centre, axes, 0, 0, 360, 1, thick, cv2.LINE_8, 4)
        ii, jj = _nonzero(sel)
        return sel, self.xs[jj], self.ys[ii], self.raw[ii, jj].astype(float), (ii, jj)


def _nonzero(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero`` of a uint8 mask (rows, columns, row-major order), by
    ``cv2.findNonZero``: about ten times faster on a fit's window."""
    pts = cv2.findNonZero(mask)
    if pts is None:
        return np.empty(0, np.intp), np.empty(0, np.intp)
    pts = pts.reshape(-1, 2).astype(np.intp)
    return pts[:, 1], pts[:, 0]


def _start(frame, discs, background, order, spacing, bg_start=None):
    """Discs in scaled units with grey levels, the starting background, order, window."""
    discs = np.asarray(discs, dtype=float).reshape(len(discs), -1).copy()
    win = _Window(frame, discs, background, spacing)
    k = len(discs)
    order = tuple(range(k)) if order is None else tuple(order)
    scaled = discs.copy()
    scaled[:, 1] *= spacing
    if win.bg is not None:
        bg0 = float(np.mean(win.bg))
    elif background is None and bg_start is not None:
        bg0 = float(bg_start)
    elif background is None:
        out = np.ones(win.img.shape, bool)
        for d in scaled:
            out &= np.hypot(win.x - d[0], win.y - d[1]) > d[2] + 2
        bg0 = float(np.median(win.img[out] if out.any() else win.img))
    else:
        bg0 = float(background)
    if discs.shape[1] == 3:
        levels = []
        for d in scaled:
            inner = np.hypot(win.x - d[0], win.y - d[1]) < 0.5 * d[2]
            levels.append(float(np.median(win.img[inner])) if inner.any() else bg0)
        scaled = np.column_stack([scaled, levels])
    return scaled, bg0, order, win


def _unscaled(p, spacing):
    out = p.copy()
    out[:, 1] /= spacing
    return out


def fit_discs(
    frame: np.ndarray,
    discs: np.ndarray,
    background=None,
    order=None,
    stages=STAGES,
    pixel_height: float = 1.0,
    row_step: int = 1,
    max_iter: int = 15,
    tol: float = 1e-4,
    band: float = BAND,
    noise: float | None = None,
    bg_start: float | None = None,
    near: bool = False,
    shaded: bool = False,
    held: tuple[np.ndarray, float] | None = None,
    blur: float | None = 0.0,
    fit_blur: bool = False,
) -> DiscFit:
    """Fit k discs jointly to ``frame`` by Gauss-Newton on the rim bands (fast path).

    Parameters
    ----------
    frame : 2-D array
        Grey frame.
    discs : (k, 3) or (k, 4) array
        Starting column x, row y, radius r in column pixels (and grey level,
        estimated from the frame when absent).
    background : None, float or 2-D array
        None fits a constant background; a float fixes it; an array like ``frame``
        is a per-pixel background model, to which a constant offset is fitted (the
        exposure of a frame drifts from the model's).
    order : sequence of int
        Compositing order, front first (default: as given).
    stages : sequence of float
        Blurred-pixel widths, the last normally 1 (the exact pixel).
    pixel_height : float
        Height of a pixel in units of its width (column scale over row scale).
    row_step : int
        Rows of the full frame from one row of ``frame`` to the next: 2 for a field of
        an interlaced frame, whose pixels keep their height but skip every other row.
    max_iter, tol : int, float
        Iterations per stage, and the largest step (pixels) that ends a stage.
    band : float
        Half-width of the exact stage's band of pixels around each rim (the blurred
        stages widen it by their pixel width, the exact stage by :data:`BLUR_BAND`
        times the blur).
    noise : float, optional
        Noise standard deviation for the rejection of outliers (else the MAD).
    bg_start : float, optional
        Starting constant background (else the median around the discs).
    near : bool
        The start is already within about 0.1 px (tracking): grow the rejected set
        from the first iteration, and if the first step exceeds :data:`NEAR_LIMIT`
        refit from the start through all of :data:`STAGES` instead.
    shaded : bool
        Fit each disc as a shaded, blurred sphere (:func:`model`'s ``shade``): a
        Lambertian grey level across the disc, as a lamp beside the camera gives, seen
        through optics that blur.  A uniform sharp disc fitted to such a sphere pulls
        the rim in where it is dark (limb darkening lowers the rim's step), which makes
        the radius small and biases the centre towards the light.  A uniform fit brings
        the rims near; each disc is then fitted alone (the other discs' pixels left
        out) with its shading vector and its blur (:func:`_fit_shading`); last all
        discs jointly, shading and blur held.
    held : ((k, 3) array, float), optional
        With ``shaded``: shading vectors and blur known already (the previous frame's
        fit, when tracking), so only the last, joint stage runs, from ``discs`` with
        the shading held (the fast path of shaded tracking: the light does not change
        from frame to frame) and the blur re-fitted from the held one (a blur that
        changes, as a camera's focus or a sphere's depth changes it), or held too when
        the discs' images overlap: there the front disc's rim over the disc behind
        trades its radius for the blur, and a re-fit from the previous frame can settle
        in the wrong one of two minima (pair_camcorder's top view).  If that fit is
        poor (:attr:`DiscFit.poor`: not converged, or the held shading no longer
        describes the band), or (``near``) its first step exceeds :data:`NEAR_LIMIT`,
        the whole shaded fit above runs instead.
    blur, fit_blur : float or None, bool
        Uniform discs: the Gaussian blur (standard deviation, px) of the exact stage,
        held unless ``fit_blur``.  None fits it from :data:`BLUR_START` (a whole-frame
        search); with ``fit_blur`` a value is fitted from there (the previous frame's,
        when tracking).  Default: held sharp (0).  A fitted blur below
        :data:`BLUR_SNAP` is set to 0 and held.
    """
    h = float(pixel_height)
    spacing = h * row_step
    if shaded and held is not None:
        shade, sigma = held
        apart = not _overlaps(np.asarray(discs, dtype=float)[:, :3] * (1.0, spacing, 1.0)).any()
        fit = _fit(
            frame,
            discs,
            background,
            order,
            (1.0,),
            h,
            spacing,
            max(max_iter, 30),
            tol,
            SHADED_BAND,
            noise,
            bg_start,
            near,
            np.asarray(shade, dtype=float).reshape(len(discs), 3),
            blur=float(sigma),
            fit_blur=apart,
        )
        if fit is not None and not fit.poor:  # held light and blur still describe it
            return fit
    start = BLUR_START if blur is None else float(blur)
    free = blur is None or (fit_blur and blur > 0.0)
    flat = _fit(
        frame,
        discs,
        background,
        order,
        stages,
        h,
        spacing,
        max_iter,
        tol,
        band,
        noise,
        bg_start,
        near,
        blur=start,
        fit_blur=free,
    )
    if flat is None:  # a tracking start that was not near: refit from it, staged
        flat = _fit(
            frame,
            discs,
            background,
            order,
            STAGES,
            h,
            spacing,
            max_iter,
            tol,
            BAND,
            noise,
            bg_start,
            False,
            blur=start,
            fit_blur=free,
        )
    if not shaded:
        return flat
    # a held shading that failed came with the previous frame's discs: a better start for
    # the fits of shading than a uniform fit of shaded spheres, which comes out too small
    found = _fit_shading(
        frame, flat, np.asarray(discs, dtype=float), background, h, spacing, noise, held is not None
    )
    if found is None:
        return flat
    p, shade, sigma = found
    return _fit(
        frame,
        p,
        background,
        flat.order,
        (1.0,),
        h,
        spacing,
        max(max_iter, 30),
        tol,
        SHADED_BAND,
        noise,
        flat.background,
        False,
        shade,
        blur=sigma,
    )


#: Blur (px) a fit of uniform discs starts from when none is known: the blurred stages
#: before it (box pixels 4 and 2 px wide) bring the rims within a tenth of a pixel, and
#: half a pixel lies between sharp video and a blur of several pixels, which the
#: Gauss-Newton steps reach in a few iterations.
BLUR_START = 0.5
#: A fitted blur below this (px) is set to 0, the exact sharp pixel: its variance (0.01
#: px^2) is an eighth of the pixel's own (1/12 px^2), and a symmetric edge profile off
#: by that moves no centre and a radius by blur^2 / 2r (2e-4 px at r = 30), while the
#: sharp model is exact and costs no error functions.
BLUR_SNAP = 0.1
#: Largest blur (px) a fit may take; one that reaches it has lost the rim.
BLUR_LIMIT = 12.0
#: The exact stage's band is widened by this many blur standard deviations: the
#: blurred rim's profile reaches 3 sigma beyond the pixel.
BLUR_BAND = 3.0
#: Largest step (px) of x, y or r per iteration in the fits of shading (a damped
#: Gauss-Newton: the shading and the rim trade off where the sphere is dark).
SHADE_STEP = 1.0
#: Half-width of the band (px) of the shaded fits: the shading is fixed by the disc's
#: inside as much as by its rim.
SHADED_BAND = 8.0
#: Blur (px) a fit of shading starts from: the uniform fit's blur takes up the shading
#: it does not model, so it is no start.
SHADED_BLUR_START = 0.5
#: Iterations of a fit of shading before outliers are rejected.
SHADE_FREE = 3
#: A uniform fit's radius out of this range times the start's lost the disc.
LOST_RADIUS = (0.8, 1.1)
#: Range of the ratio of a shaded fit's radius to its start's, beyond which it ran off:
#: the uniform fit of a shaded sphere comes out small, and smaller still when it has
#: lost the disc (the disc behind in a top view); a blob's split discs start at the
#: mean of two radii (0.8 and 1.2 times it for lambda = 0.67).  The fit must also
#: explain its band (DiscFit.poor's score).
SHADED_RADIUS = (0.75, 1.5)


def _fit_shading(frame, flat: DiscFit, discs, background, h, spacing, noise, given=False):
    """Each disc of ``flat`` fitted alone as a shaded sphere, the other discs' pixels
    (within 2 px of their rims) left out: the (k, 4) discs, (k, 3) shading vectors
    and the mean blur, or None when a fit fails (its radius out of
    :data:`SHADED_RADIUS` times its start's, its blur at :data:`BLUR_LIMIT`, or its band
    unexplained: a score above half its rejection threshold).

    Each disc starts from the uniform fit, or from ``discs`` where the uniform fit lost
    it (its radius out of :data:`LOST_RADIUS` times the given start's, or its centre
    moved by more than half the radius) or where ``given`` (``discs`` with their grey
    levels are a shaded fit's, the previous frame's); a fit that fails from one start
    is tried from the other (a blob's split discs start at the mean radius of unequal
    spheres, which a uniform fit of the smaller, 13 % small, lies 21 % under)."""
    firsts, seconds = [], []
    for m, d in enumerate(discs):
        q = flat.params[m]
        kept = (
            not (given and len(d) == 4)
            and LOST_RADIUS[0] * d[2] <= q[2] <= LOST_RADIUS[1] * d[2]
            and np.hypot(q[0] - d[0], (q[1] - d[1]) * spacing) < 0.5 * d[2]
        )
        firsts.append(q if kept else d)
        seconds.append(d if kept else q)
    out, shades, blurs = [], [], []
    for m in range(len(discs)):
        others = np.array([s[:3] for j, s in enumerate(firsts) if j != m]).reshape(-1, 3)
        for d in (firsts[m], seconds[m]):
            one = _fit(
                frame,
                np.asarray(d, dtype=float)[None, :],
                background,
                None,
                (1.0,),
                h,
                spacing,
                50,
                1e-4,
                SHADED_BAND,
                noise,
                flat.background,
                False,
                np.zeros((1, 3)),
                others,
                blur=SHADED_BLUR_START,
            )
            # not asked to converge: pixels entering and leaving the rejected set can
            # keep a step of a few hundredths; the joint fit from here must converge
            if one is not None and (
                SHADED_RADIUS[0] <= one.params[0, 2] / d[2] <= SHADED_RADIUS[1]
                and one.blur < BLUR_LIMIT
                and one.score <= 0.5 * one.threshold
            ):
                break
        else:
            return None
        out.append(one.params[0])
        shades.append(one.shade[0])
        blurs.append(one.blur)
    return np.array(out), np.array(shades), float(np.mean(blurs))


def fit_shaded(
    frame: np.ndarray,
    discs: np.ndarray,
    shade: np.ndarray,
    background=None,
    order=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
    max_iter: int = 30,
    tol: float = 1e-4,
    noise: float | None = None,
    bg_start: float | None = None,
    blur: float = SHADED_BLUR_START,
    band: float = SHADED_BAND,
) -> DiscFit:
    """Fit k shaded spheres jointly from a start that has their shading: the discs
    (k, 4: x, y, r, level, as :func:`fit_discs`), their (k, 3) shading vectors ``shade``
    (:func:`model`) and the blur (px, from ``blur``; from 0 it is held sharp) all
    free, by Gauss-Newton on the exact pixel over bands ``band`` px on either side of
    the rims, steps damped to :data:`SHADE_STEP`, outliers rejected after
    :data:`SHADE_FREE` iterations; ``background``, ``noise`` and ``bg_start`` as for
    :func:`fit_discs`.

    The one-frame fit of :func:`sedtrack.tracking.locate.locate`, whose start (edge
    rays and :func:`shading_regressions`) is within a few tenths of a pixel; the
    staged search of :func:`fit_discs` (``shaded``) fits each disc alone first, from
    a uniform fit, where no such start is known.
    """
    h = float(pixel_height)
    discs = np.asarray(discs, dtype=float)
    return _fit(
        frame,
        discs,
        background,
        order,
        (1.0,),
        h,
        h * row_step,
        max_iter,
        tol,
        band,
        noise,
        bg_start,
        False,
        np.asarray(shade, dtype=float).reshape(len(discs), 3),
        np.empty((0, 3)),  # no disc left out: every disc's shading is fitted
        blur=blur,
    )


def _columns(k: int, fit_shade: bool, free_blur: bool, fit_bg: bool) -> tuple[int, slice]:
    """The number of disc, shading and blur parameters, and the Jacobian's columns used
    (the model's last column is the background's)."""
    n_par = 4 * k + (3 * k if fit_shade else 0) + (1 if free_blur else 0)
    return n_par, slice(0, n_par + 1 if fit_bg else n_par)


def centre_errors(normal: np.ndarray, rss: float, n_pixels: float, k: int) -> np.ndarray:
    """The (k, 2) standard errors of k discs' centres x, y (the fit's units) from a
    least-squares fit's normal matrix ``normal`` = JᵀWJ over its free parameters (each
    disc's x, y, r, level first, 4 per disc), the weighted residual sum of squares
    ``rss`` and the number of pixels kept ``n_pixels``: the square roots of the centres'
    diagonal of σ² (JᵀWJ)⁻¹, σ² = rss / (n_pixels − p) the residual variance of the
    band, p the free parameters.  The errors are those of independent pixel noise,
    given the parameters held: a bias of the model itself (a deep overlap, a shading
    it does not describe) is not in them.  NaN where the matrix is singular or no pixel
    is spare."""
    dof = n_pixels - len(normal)
    if dof <= 0:
        return np.full((k, 2), np.nan)
    try:
        var = np.diag(np.linalg.inv(normal))
    except np.linalg.LinAlgError:
        return np.full((k, 2), np.nan)
    centre = var[: 4 * k].reshape(k, 4)[:, :2] * (rss / dof)
    return np.sqrt(np.where(centre >= 0.0, centre, np.nan))


def _fit(
    frame,
    discs,
    background,
    order,
    stages,
    h,
    spacing,
    max_iter,
    tol,
    band,
    noise,
    bg_start,
    near,
    shade=None,
    exclude=None,
    blur=0.0,
    fit_blur=False,
):
    """The Gauss-Newton iterations of :func:`fit_discs`.

    ``blur`` is the Gaussian blur (px) of the exact stage (the last of ``stages``; the
    others are sharp box pixels of their widths); ``fit_blur`` fits it there.
    ``shade`` (k, 3), optional, models shaded spheres; with ``exclude`` (discs x, y, r
    whose pixels are left out) the shading vectors and the blur are fitted too, else
    the shading is held.  Iterations stop on the discs' step (and the blur's, where
    the shading is fitted: they trade off).  Steps are damped to :data:`SHADE_STEP`
    with shading.  Returns None when ``near`` and the first step exceeds
    :data:`NEAR_LIMIT`.
    """
    p, bg, order, win = _start(frame, discs, background, order, spacing, bg_start)
    k = len(p)
    if win.raw.size == 0:  # a start wholly outside the frame (a prediction run off it)
        return DiscFit(
            _unscaled(p, spacing),
            bg,
            np.zeros(k),
            np.ones(k, bool),
            np.nan,
            False,
            order,
            np.inf,
            np.nan,
            shade,
            float(blur),
            np.full((k, 2), np.nan),
        )
    # a constant level, or an offset to a per-pixel model; a given level is held
    fit_bg = background is None or isinstance(background, np.ndarray)
    fit_shade = shade is not None and exclude is not None
    converged = False
    b = bg
    offset_bg = 0.0  # the fitted offset added to a per-pixel background
    sigma = 0.0
    res = np.zeros(0)
    w = np.zeros(0)
    a = np.zeros((0, 0))
    lost = False
    for width in stages:
        if lost:
            break
        exact = width == stages[-1]
        free_blur = exact and (fit_blur or fit_shade)
        sigma = float(blur) if exact else 0.0
        n_par, cols = _columns(k, fit_shade, free_blur, fit_bg)
        band_sigma = sigma
        sel = None
        moved = 0.0 if near else np.inf  # largest step of the previous iteration, px
        before = None  # the discs two iterations back
        cycled = False
        for it in range(max_iter):
            if sel is None or sigma > band_sigma + 0.5:  # the band follows a growing blur
                band_sigma = sigma
                sel = _band_pixels(
                    win,
                    p,
                    band + (0.0 if exact else width) + BLUR_BAND * sigma,
                    exclude if fit_shade else None,
                    spacing,
                )
                px, py, obs, idx = sel
                bpix = win.bg[idx] if win.bg is not None else None
                w = np.ones(obs.shape)
                normals, anchor = None, p
            b = bg if bpix is None else bpix + offset_bg
            rho = None  # the distances, when the normals are computed at p
            if normals is None or not exact or fit_shade or np.abs(p - anchor)[:, :3].max() > 0.3:
                offset = offsets(px, py, p)
                normals, anchor, rho = (
                    edge_normals(px, py, p, width, width * h, offset),
                    p,
                    offset[2],
                )
            pred, jac = model(
                px,
                py,
                p,
                b,
                order,
                width,
                width * h,
                True,
                normals,
                shade,
                rho,
                shade_jacobian=fit_shade,
                blur=sigma,
                blur_jacobian=free_blur,
            )
            res = obs - pred
            # reject marker pixels and outliers against the current fit; not while the
            # shading is first fitted (a uniform start leaves all the shading as outliers)
            if exact and not (fit_shade and it < SHADE_FREE):
                w = _robust_weights(
                    res, _contrast(p, b, shade), noise, win.raw.shape, idx, moved < 0.1
                )
            jac_t = jac.T[cols]  # (parameters, pixels)
            jw_t = jac_t * w
            a = jw_t @ jac_t.T
            a.flat[:: len(a) + 1] += 1e-9 * a.trace()
            rhs = jw_t @ res
            try:
                step = np.linalg.solve(a, rhs)
            except np.linalg.LinAlgError:  # a disc with no rim in the band
                step = np.linalg.lstsq(a, rhs, rcond=1e-10)[0]
            shift = float(np.abs(step[: 4 * k].reshape(k, 4)[:, :3]).max())  # the discs'
            bstep = abs(step[n_par - 1]) if free_blur else 0.0
            limit = SHADE_STEP if shade is not None else max(width, 1.0)
            if max(shift, bstep) > limit:
                damp = limit / max(shift, bstep)
                step, shift, bstep = step * damp, shift * damp, bstep * damp
            # a re-fit with the shading held stops on the discs' step (the tolerance is in
            # px of the centres; the blur there only serves them); uniform discs on the
            # blur's step too, which leaves none to drift into the next frame's re-fit
            moved = shift if shade is not None and not fit_shade else max(shift, bstep)
            ago, before = before, p
            p = p + step[: 4 * k].reshape(k, 4)
            if not (np.isfinite(p).all() and (p[:, 2] > MIN_RADIUS).all()):
                p, lost = before, True  # the rim ran off (a radius through zero): no disc
                break
            if fit_shade:
                shade = shade + step[4 * k : 7 * k].reshape(k, 3)
            if free_blur:
                sigma = float(np.clip(sigma + step[n_par - 1], 0.0, BLUR_LIMIT))
                if sigma < BLUR_SNAP:  # sharp: the exact pixel, held
                    sigma, free_blur = 0.0, False
                    n_par, cols = _columns(k, fit_shade, free_blur, fit_bg)
            if not fit_bg:
                pass
            elif bpix is None:
                bg = bg + step[-1]
            else:
                offset_bg += step[-1]
            if near and shift > NEAR_LIMIT:  # a blur that changed is no start far off
                return None
            near = False
            if moved < tol:
                break
            # pixels entering and leaving the rejected set can make the steps alternate
            # between two sets of weights: back where it was two steps ago, the fit is at
            # rest but for them
            cycled = ago is not None and np.abs(p - ago)[:, :3].max() < LOOSE_TOL
            if cycled and exact:
                break
        # such an oscillation, or a tiny one, is convergence
        converged = (moved < max(tol, LOOSE_TOL) or cycled) and not lost
    b = bg if bpix is None else bpix + offset_bg
    # residuals of the last iteration: its step was below the tolerance
    r2 = res * res
    rms = math.sqrt(float(w @ r2) / max(float(w.sum()), 1.0)) if r2.size else math.nan
    thr = _threshold(res, _contrast(p, b, shade), noise) if r2.size else math.nan
    score = (
        math.sqrt(float(np.minimum(r2, thr * thr, out=r2).mean()))
        if r2.size and not lost
        else math.inf
    )
    rim, border = _rim_visibility(frame.shape, p, order, spacing)
    # the last step's normal matrix: its fit is the one returned (a step below tol)
    errors = (
        centre_errors(a, float(w @ (res * res)), float(w.sum()), k) / (1.0, spacing)
        if a.size and not lost
        else np.full((k, 2), np.nan)
    )
    return DiscFit(
        _unscaled(p, spacing),
        float(np.mean(b)),
        rim,
        border,
        rms,
        converged and r2.size > 0,
        order,
        score,
        thr,
        shade,
        sigma,
        errors,
    )


def _band_pixels(win, p, half_width, exclude, spacing):
    """x, y, grey and (rows, cols) of the window's pixels within ``half_width`` of a rim
    of ``p``, without those within 2 px of the rims of the discs ``exclude``."""
    _, px, py, obs, idx = win.band(p, half_width)
    if exclude is not None and len(exclude):
        keep = np.all(
            np.hypot(px[None, :] - exclude[:, 0:1], py[None, :] - exclude[:, 1:2] * spacing)
            > exclude[:, 2:3] + 2.0,
            axis=0,
        )
        px, py, obs, idx = px[keep], py[keep], obs[keep], (idx[0][keep], idx[1][keep])
    return px, py, obs, idx


#: The inside of a uniform fit's disc varying along the surface normal (a linear
#: gradient in u, v, w) by more than this fraction of its contrast shows shading.
SHADING_EVIDENT = 0.25
#: Most regressions of :func:`shading_evident` (each without the previous outliers).
SHADING_REJECTIONS = 8


def shading_evident(
    frame: np.ndarray, fit: DiscFit, pixel_height: float = 1.0, row_step: int = 1
) -> bool:
    """Does a uniform fit's residual show shading: is the grey level inside a disc
    (more than 2 px in from its rim and from other discs; less the fit's blurred rim
    where it is blurred) a linear function of the
    sphere's surface normal (:func:`shading_basis`), ``c + s . (u, v, w)``, with
    ``|s|`` above :data:`SHADING_EVIDENT` times the disc's contrast?

    The regression is repeated without the pixels beyond three robust standard
    deviations until that set stops changing (at most :data:`SHADING_REJECTIONS`
    fits), which removes painted markers: a dark stripe across the middle of a
    uniform disc takes four fits to shed (tests/tracking/test_shading.py), and left
    in it reads as shading (the w term peaks where the stripe lies).
    """
    return any(
        np.linalg.norm(coef[1:]) > SHADING_EVIDENT * abs(fit.params[m, 3] - fit.background)
        for m, coef in shading_regressions(frame, fit, pixel_height, row_step)
    )


def shading_regressions(
    frame: np.ndarray, fit: DiscFit, pixel_height: float = 1.0, row_step: int = 1
):
    """The regressions of :func:`shading_evident`, disc by disc, as they are made:
    (m, (c, s_u, s_v, s_w)) for each disc ``m`` of ``fit`` with enough pixels inside
    (at least 20), ``c`` the grey level and ``s`` the shading vector of the
    linear model ``c + s . (u, v, w)`` (grey levels)."""
    spacing = pixel_height * row_step
    p = fit.params.copy()
    p[:, 1] *= spacing
    for m, d in enumerate(p):
        if not (np.isfinite(d).all() and d[2] > 4.0):
            continue
        j0, j1 = max(int(d[0] - d[2]), 0), min(int(d[0] + d[2]) + 2, frame.shape[1])
        i0 = max(int((d[1] - d[2]) / spacing), 0)
        i1 = min(int((d[1] + d[2]) / spacing) + 2, frame.shape[0])
        if j1 <= j0 or i1 <= i0:
            continue
        x = np.arange(j0, j1, dtype=float)[None, :]
        y = np.arange(i0, i1, dtype=float)[:, None] * spacing
        u, v = (x - d[0]) / d[2], (y - d[1]) / d[2]
        inside = np.hypot(u, v) < 1.0 - 2.0 / d[2]
        for j, o in enumerate(p):
            if j != m and np.isfinite(o).all():
                inside &= np.hypot(x - o[0], y - o[1]) > o[2] + 2.0
        if inside.sum() < 20:
            continue
        uu, vv = np.broadcast_to(u, inside.shape)[inside], np.broadcast_to(v, inside.shape)[inside]
        a = np.column_stack([np.ones(uu.size), uu, vv, np.sqrt(1.0 - uu * uu - vv * vv)])
        obs = frame[i0:i1, j0:j1][inside].astype(float)
        if fit.blur > 0.0:  # the blurred rim's profile reaches inside: regress what it leaves
            xx = np.broadcast_to(x, inside.shape)[inside]
            yy = np.broadcast_to(y, inside.shape)[inside]
            flat = model(xx, yy, p, fit.background, fit.order, 1.0, pixel_height, blur=fit.blur)
            obs = obs - flat + d[3]
        keep = np.ones(obs.size, bool)
        for _ in range(SHADING_REJECTIONS):
            coef = np.linalg.lstsq(a[keep], obs[keep], rcond=None)[0]
            res = obs - a @ coef
            kept = np.abs(res) <= 3.0 * 1.4826 * np.median(np.abs(res[keep])) + 1e-9
            if np.array_equal(kept, keep):
                break
            keep = kept
        yield m, coef


#: A shaded fit is preferred when its rim score is below this fraction of the uniform's.
SHADING_GAIN = 0.7


def prefers_shading(
    frame: np.ndarray,
    flat: DiscFit,
    shaded: DiscFit,
    background=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
) -> bool:
    """Does the shaded fit explain the rims clearly better than the uniform one?

    Both fits' truncated residual RMS (the objective behind :attr:`DiscFit.score`) over
    the same pixels, those within :data:`BAND` of either fit's rims, truncated at the
    uniform fit's threshold; the shaded fit must bring it below :data:`SHADING_GAIN`
    times the uniform fit's.  On uniform discs the two fits agree and the uniform one
    is kept, unchanged.
    """
    if shaded.shade is None or not np.isfinite(flat.threshold):
        return False
    spacing = pixel_height * row_step
    win = _Window(frame, np.vstack([flat.params[:, :3], shaded.params[:, :3]]), background, spacing)
    ps = [_unscaled(f.params, 1.0 / spacing) for f in (flat, shaded)]
    sel = win.band(ps[0], BAND)[0] | win.band(ps[1], BAND)[0]
    ii, jj = np.nonzero(sel)
    px, py, obs = win.xs[jj], win.ys[ii], win.raw[ii, jj].astype(float)
    scores = []
    for f, p in zip((flat, shaded), ps, strict=True):
        b = win.bg[ii, jj] if win.bg is not None else f.background
        res = obs - model(px, py, p, b, f.order, 1.0, pixel_height, shade=f.shade, blur=f.blur)
        scores.append(np.sqrt(np.mean(np.minimum(res * res, flat.threshold**2))))
    return bool(scores[1] < SHADING_GAIN * scores[0])


def fit_discs_reference(
    frame: np.ndarray,
    discs: np.ndarray,
    background=None,
    order=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
) -> DiscFit:
    """Same objective as :func:`fit_discs` over every window pixel, by scipy (reference).

    Starts from ``discs`` with the exact pixel model, a Cauchy loss standing in for the
    fast path's rejection of marker pixels, and a finite-difference Jacobian: slow,
    independent of the fast path's analytic derivatives, band selection and stages.
    """
    h = float(pixel_height)
    spacing = h * row_step
    p0, bg0, order, win = _start(frame, discs, background, order, spacing)
    px, py, img = win.x.ravel(), win.y.ravel(), win.img.ravel()
    k = len(p0)
    fixed = win.bg.ravel() if win.bg is not None else None
    fit_bg = background is None
    scale = 0.05 * _contrast(p0, bg0)

    def unpack(v):
        b = v[-1] if fit_bg else (fixed if fixed is not None else bg0)
        return v[: 4 * k].reshape(k, 4), b

    def resid(v):
        p, b = unpack(v)
        return model(px, py, p, b, order, 1.0, h) - img

    v0 = np.concatenate([p0.ravel(), [bg0]]) if fit_bg else p0.ravel()
    sol = least_squares(
        resid, v0, loss="cauchy", f_scale=scale, xtol=1e-12, ftol=1e-12, gtol=1e-12, diff_step=1e-7
    )
    p, b = unpack(sol.x)
    rim, border = _rim_visibility(frame.shape, p, order, spacing)
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    return DiscFit(
        _unscaled(p, spacing), float(np.mean(b)), rim, border, rms, bool(sol.success), order
    )
