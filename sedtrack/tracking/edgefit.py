"""Sub-pixel circle edge fitting: a least-squares fit of disc images to the grey levels.

The image near the rims is modelled as a background ``B`` (a fitted constant, or a
given per-pixel background model) with discs of uniform grey level ``I_k`` painted
over it, each pixel taking the fraction of its area that each disc covers
(:func:`~sedtrack.tracking.coverage.edge_coverage`).  Discs whose images overlap are
composited front to back: the visible part of a disc behind is ``cov_k * prod(1 -
cov_j)`` over the discs in front of it, exact except in the few pixels where two rims
cross.  Discs that do not overlap add their disjoint areas, which is exact, so two
touching spheres with a sub-pixel gap are fitted jointly without bias.

Only pixels within a band around the current rims enter the fit, so a painted marker
inside the disc matters only where it reaches the rim; in the exact stage those
pixels, and any others whose residual exceeds both four robust standard deviations and
a fifth of the contrast, are given zero weight, re-decided at every iteration; once the
fit moves by less than 0.1 px per iteration their eight neighbours are dropped too,
which removes the pixels a marker only partly covers.  The first stages use a blurred
edge model (a pixel 4 and 2 pixels wide) to widen the basin of convergence; the last
uses the exact pixel.

:func:`fit_discs` is the fast path (Gauss-Newton on the band with the analytic
Jacobian); :func:`fit_discs_reference` minimises the same objective over every pixel
of the window with :func:`scipy.optimize.least_squares` and a finite-difference
Jacobian, for testing the fast path.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares

from sedtrack.tracking.coverage import coverage, footprint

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
    objective of the rejection, a truncated quadratic); ``threshold`` that threshold.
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

    @property
    def poor(self) -> bool:
        """Not converged, or a score above half the rejection threshold: the model does
        not describe the band (a fit stuck off its discs has most band pixels rejected)."""
        return not self.converged or not self.score <= 0.5 * self.threshold


def edge_normals(px, py, p: np.ndarray, width: float = 1.0, height: float = 1.0):
    """(cos, sin, hi, lo), each (k, N): each pixel's outward normal from each disc's
    centre and the pixel's footprint along it (:func:`coverage.footprint`)."""
    dx, dy = px[None, :] - p[:, 0:1], py[None, :] - p[:, 1:2]
    rho = np.sqrt(dx * dx + dy * dy) + 1e-12
    c, s = dx / rho, dy / rho
    return (c, s, *footprint(c, s, width, height))


def _overlaps(p: np.ndarray) -> np.ndarray:
    """(k, k) boolean: do the discs' images overlap (centre distance < sum of radii)."""
    d = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
    ov = d < p[:, None, 2] + p[None, :, 2]
    np.fill_diagonal(ov, False)
    return ov


def model(px, py, p: np.ndarray, bg, order, width: float = 1.0, height: float = 1.0,
          jacobian: bool = False, normals=None):
    """Grey levels of discs ``p`` (k, 4) over background ``bg`` at pixels (px, py).

    Coordinates are in units of the pixel width, so a pixel is ``width`` x ``height``
    and rows sit at ``row * height * row_step`` (see :func:`fit_discs`).  ``bg`` is a
    scalar or an array like ``px``.  With ``jacobian`` also returns the derivatives
    with respect to (x, y, r, level) of each disc, columns in that order, then with
    respect to a scalar background.  ``normals`` (from :func:`normals`) reuses each
    pixel's edge normal and pixel footprint from nearby centres: they change by
    O(step / r), which moves neither the residual's zero nor the distances, computed
    exactly here.
    """
    k = len(p)
    ov = _overlaps(p)
    if normals is None:
        normals = edge_normals(px, py, p, width, height)
    cos_a, sin_a, hi, lo = normals
    rho = np.sqrt((px[None, :] - p[:, 0:1]) ** 2 + (py[None, :] - p[:, 1:2]) ** 2)
    cov, dens = coverage(p[:, 2:3] - rho, hi, lo)
    if not ov.any():  # disjoint discs: their areas add, all discs at once
        amp = p[:, 3:4] - bg
        out = bg + np.sum(amp * cov, axis=0)
        if not jacobian:
            return out
        g = amp * dens
        jac = np.empty((px.size, 4 * k + 1))
        jac[:, 0:4 * k:4] = (g * cos_a).T
        jac[:, 1:4 * k:4] = (g * sin_a).T
        jac[:, 2:4 * k:4] = g.T
        jac[:, 3:4 * k:4] = cov.T
        jac[:, -1] = 1.0 - np.sum(cov, axis=0)
        return out, jac
    rank = {m: i for i, m in enumerate(order)}
    front = [[j for j in range(k) if ov[j, m] and rank[j] < rank[m]] for m in range(k)]
    vis = []
    for m in range(k):
        v = cov[m]
        for j in front[m]:
            v = v * (1.0 - cov[j])
        vis.append(v)
    out = bg + sum((p[m, 3] - bg) * vis[m] for m in range(k))
    if not jacobian:
        return out
    jac = np.empty((px.size, 4 * k + 1))
    for m in range(k):
        dI_dcov = p[m, 3] - bg
        for j in front[m]:
            dI_dcov = dI_dcov * (1.0 - cov[j])
        for n in range(k):  # discs behind m lose what m covers
            if m in front[n]:
                rest = (p[n, 3] - bg) * cov[n]
                for j in front[n]:
                    if j != m:
                        rest = rest * (1.0 - cov[j])
                dI_dcov = dI_dcov - rest
        g = dI_dcov * dens[m]
        jac[:, 4 * m] = g * cos_a[m]
        jac[:, 4 * m + 1] = g * sin_a[m]
        jac[:, 4 * m + 2] = g
        jac[:, 4 * m + 3] = vis[m]
    jac[:, -1] = 1.0 - sum(vis)
    return out, jac


def _rim_visibility(shape, p: np.ndarray, order, spacing: float, n_points: int = 120):
    """Visible fraction of each rim and whether the frame border cuts it (scaled units).

    A rim seen only as a crescent narrower than :data:`MIN_CLEARANCE` beside a disc in
    front counts as not visible: such a sliver does not fix a centre.
    """
    ov = _overlaps(p)
    x0, x1 = p[:, 0] - p[:, 2], p[:, 0] + p[:, 2]
    y0, y1 = (p[:, 1] - p[:, 2]) / spacing, (p[:, 1] + p[:, 2]) / spacing
    if not ov.any() and (x0 >= -0.5).all() and (x1 <= shape[1] - 0.5).all() and (
            y0 >= -0.5).all() and (y1 <= shape[0] - 0.5).all():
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


def _robust_weights(res: np.ndarray, contrast: float, noise: float | None, sel: np.ndarray,
                    grow: bool) -> np.ndarray:
    """Zero weight beyond max(4 noise, contrast / 5), and (``grow``) next to such pixels.

    Growing the rejected set by one pixel (8-neighbours) also drops the pixels only
    partly covered by a marker at the rim, whose departure is below the threshold.
    """
    bad = np.abs(res) > _threshold(res, contrast, noise)
    if grow and bad.any():
        img = np.zeros(sel.shape, np.uint8)
        img[sel] = bad
        bad = cv2.dilate(img, np.ones((3, 3), np.uint8))[sel].astype(bool)
    return (~bad).astype(float)


def _threshold(res: np.ndarray, contrast: float, noise: float | None) -> float:
    if noise is None:
        noise = 1.4826 * np.median(np.abs(res - np.median(res)))
    return max(4.0 * noise, 0.2 * contrast)


def _contrast(p, bg) -> float:
    return float(np.min(np.abs(p[:, 3] - np.mean(bg))))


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
        """Mask, then x, y, grey and (rows, cols) of the pixels within ``band`` of a rim.

        The ring of each disc is drawn by ``cv2.ellipse`` (sub-pixel, 1/16 px), a little
        wider than asked (a superset does not bias the fit, only costs time).
        """
        sel = np.zeros(self.raw.shape, np.uint8)
        j0, i0 = self.origin
        one = 1 << 4
        # OpenCV's thick rings reach about +-1.6 px at thickness 2 and +-(t/2 + 1) at odd t
        thick = 2 if band <= 1.5 else 2 * int(np.ceil(band)) + 1
        for m in range(len(p)):
            centre = (int(round((p[m, 0] - j0) * one)),
                      int(round((p[m, 1] / self.spacing - i0) * one)))
            axes = (max(int(round(p[m, 2] * one)), 1),
                    max(int(round(p[m, 2] / self.spacing * one)), 1))
            cv2.ellipse(sel, centre, axes, 0, 0, 360, 1, thick, cv2.LINE_8, 4)
        ii, jj = np.nonzero(sel)
        return sel.astype(bool), self.xs[jj], self.ys[ii], self.raw[ii, jj].astype(float), (ii, jj)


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


def fit_discs(frame: np.ndarray, discs: np.ndarray, background=None, order=None,
              stages=STAGES, pixel_height: float = 1.0, row_step: int = 1,
              max_iter: int = 15, tol: float = 1e-4, band: float = BAND,
              noise: float | None = None, bg_start: float | None = None,
              near: bool = False) -> DiscFit:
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
        is a per-pixel background model.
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
        stages widen it by their pixel width).
    noise : float, optional
        Noise standard deviation for the rejection of outliers (else the MAD).
    bg_start : float, optional
        Starting constant background (else the median around the discs).
    near : bool
        The start is already within about 0.1 px (tracking): grow the rejected set
        from the first iteration, and if the first step exceeds :data:`NEAR_LIMIT`
        refit from the start through all of :data:`STAGES` instead.
    """
    h = float(pixel_height)
    spacing = h * row_step
    p, bg, order, win = _start(frame, discs, background, order, spacing, bg_start)
    if win.raw.size == 0:  # a start wholly outside the frame (a prediction run off it)
        k = len(p)
        return DiscFit(_unscaled(p, spacing), bg, np.zeros(k), np.ones(k, bool), np.nan,
                       False, order, np.inf, np.nan)
    fit_bg = background is None
    converged = False
    k = len(p)
    cols = slice(0, 4 * k + 1 if fit_bg else 4 * k)
    b = bg
    for width in stages:
        sel, px, py, obs, idx = win.band(p, band + (width if width != stages[-1] else 0.0))
        b = win.bg[idx] if win.bg is not None else bg
        exact = width == stages[-1]
        w = np.ones(obs.shape)
        moved = 0.0 if near else np.inf  # largest step of the previous iteration, px
        normals, anchor = None, p
        for _ in range(max_iter):
            if normals is None or not exact or np.abs(p - anchor)[:, :3].max() > 0.3:
                normals, anchor = edge_normals(px, py, p, width, width * h), p
            pred, jac = model(px, py, p, b, order, width, width * h, True, normals)
            res = obs - pred
            if exact:  # reject marker pixels and outliers against the current fit
                w = _robust_weights(res, _contrast(p, b), noise, sel, moved < 0.1)
            jac = jac if fit_bg else jac[:, cols]
            jw = jac * w[:, None]
            a = jw.T @ jac
            a[np.diag_indices_from(a)] += 1e-9 * np.trace(a)
            try:
                step = np.linalg.solve(a, jw.T @ res)
            except np.linalg.LinAlgError:  # a disc with no rim in the band
                step = np.linalg.lstsq(a, jw.T @ res, rcond=1e-10)[0]
            p = p + step[: 4 * k].reshape(k, 4)
            if fit_bg:
                bg = bg + step[-1]
                b = bg
            moved = np.max(np.abs(step[: 4 * k].reshape(k, 4)[:, :3]))
            if near and moved > NEAR_LIMIT:  # the start was not near: refit from it, staged
                return fit_discs(frame, discs, background, order, STAGES, pixel_height,
                                 row_step, max_iter, tol, BAND, noise, bg_start)
            near = False
            if moved < tol:
                break
        # pixels entering and leaving the rejected set can leave a tiny oscillation
        converged = moved < max(tol, LOOSE_TOL)
    # residuals of the last iteration: its step was below the tolerance
    rms = float(np.sqrt(np.sum(w * res * res) / max(np.sum(w), 1.0)))
    thr = _threshold(res, _contrast(p, b), noise)
    score = float(np.sqrt(np.mean(np.minimum(res * res, thr * thr))))
    rim, border = _rim_visibility(frame.shape, p, order, spacing)
    return DiscFit(_unscaled(p, spacing), float(np.mean(b)), rim, border, rms, converged, order,
                   score, thr)


def fit_discs_reference(frame: np.ndarray, discs: np.ndarray, background=None,
                        order=None, pixel_height: float = 1.0, row_step: int = 1) -> DiscFit:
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
    sol = least_squares(resid, v0, loss="cauchy", f_scale=scale,
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, diff_step=1e-7)
    p, b = unpack(sol.x)
    rim, border = _rim_visibility(frame.shape, p, order, spacing)
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    return DiscFit(_unscaled(p, spacing), float(np.mean(b)), rim, border, rms, bool(sol.success),
                   order)
