"""Spheres' centres in the world from their images through calibrated cameras.

Two ways in, both applied to fitted image points, never to resampled frames:

- :func:`sphere_from_rim`: from rim (edge) points of a sphere's image in one or more views.
  Every rim point's ray in the liquid (:meth:`sedtrack.calibration.camera.Camera.rays`,
  so through any wall, surface or cylinder) grazes the sphere: its distance from the
  centre c is the radius a.  The centre (and the radius, unless given) is the least-squares
  solution of |(c − o_i) × d_i| − a = 0 over the rays (``scipy.optimize.least_squares``).
  This is how an ellipse that a cylindrical vessel makes of a sphere maps back to a sphere:
  no ellipse model is needed, only its edge points (which the 2-D fit supplies).
  One view fixes the centre across the view but hardly along it: give ``plane`` (a point
  and normal the centre lies on, e.g. the depth the other view measures) there.
- :func:`triangulate`: from the image of each centre in two or more views, the point
  nearest to their rays in the least-squares sense, Σ |(I − d dᵀ)(c − o)|², solved in
  closed form.

Covariances: the fit's, σ² (JᵀJ)⁻¹ with σ² from the residuals (rim) or from the stated
pixel σ (triangulate), plus the calibration's, G C Gᵀ with G = ∂c/∂θ over every camera's
parameters θ (:data:`sedtrack.files.calibration.PARAMS`, central differences of 0.01 σ).
Lengths in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares


@dataclass(frozen=True)
class Sphere:
    """A located sphere: centre (3,), radius (m), covariance of the centre (3 × 3, m²)
    and the radius' 1σ (0 when it was given); ``rms_m`` the rays' RMS miss."""

    centre: np.ndarray
    radius: float
    covariance: np.ndarray
    radius_sigma: float
    rms_m: float


def _rays(views):
    o, d = [], []
    for cam, cols, rows in views:
        oo, dd = cam.rays(np.asarray(cols, float), np.asarray(rows, float))
        o.append(oo.reshape(-1, 3))
        d.append(dd.reshape(-1, 3))
    o, d = np.concatenate(o), np.concatenate(d)
    ok = np.all(np.isfinite(o) & np.isfinite(d), axis=1)
    if ok.sum() < 4:
        raise ValueError(f"sphere: {ok.sum()} rim rays reach the liquid; at least 4 needed")
    return o[ok], d[ok]


def _rim_fit(views, radius_m, plane, start):
    """(centre, radius, J of the free parameters, residuals) of the rim fit."""
    o, d = _rays(views)
    basis = np.eye(3)
    origin = np.zeros(3)
    if plane is not None:
        origin, normal = (np.asarray(v, float) for v in plane)
        normal = normal / np.linalg.norm(normal)
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        basis = np.column_stack([u, np.cross(normal, u)])
    n_c = basis.shape[1]

    def unpack(q):
        c = origin + basis @ q[:n_c]
        return c, (q[n_c] if radius_m is None else radius_m)

    def residuals(q):
        c, a = unpack(q)
        return np.linalg.norm(np.cross(c - o, d), axis=1) - a

    c0 = np.asarray(start, float)
    q0 = basis.T @ (c0 - origin)
    if radius_m is None:
        q0 = np.append(q0, np.median(np.linalg.norm(np.cross(c0 - o, d), axis=1)))
    fit = least_squares(residuals, q0, method="lm", x_scale="jac", xtol=1e-15, ftol=1e-15)
    c, a = unpack(fit.x)
    return c, float(a), fit.jac, fit.fun, basis


def sphere_from_rim(views, radius_m=None, plane=None, start=None) -> Sphere:
    """The sphere whose outline the rim points show (module doc).

    ``views``: (camera, columns, rows) per view, the rim points in pixels; ``radius_m``:
    the known radius, or None to fit it; ``plane``: (point, normal) the centre lies on, or
    None; ``start``: a first guess of the centre (default: the point nearest the rays).
    """
    if start is None:
        o, d = _rays(views)
        start = _nearest(o, d)
    c, a, jac, res, basis = _rim_fit(views, radius_m, plane, start)
    n_free = jac.shape[1]
    sigma2 = float(res @ res) / max(len(res) - n_free, 1)
    cov_q = sigma2 * np.linalg.inv(jac.T @ jac)
    n_c = basis.shape[1]
    cov = basis @ cov_q[:n_c, :n_c] @ basis.T

    def centre_radius(cams):
        moved = [(cam, cols, rows) for cam, (_, cols, rows) in zip(cams, views, strict=True)]
        cc, aa, *_ = _rim_fit(moved, radius_m, plane, c)
        return np.append(cc, aa)

    g, c_theta = _calibration_jacobian(centre_radius, [v[0] for v in views])
    cov_all = g @ c_theta @ g.T
    cov = cov + cov_all[:3, :3]
    a_var = cov_q[n_c, n_c] + cov_all[3, 3] if radius_m is None else 0.0
    return Sphere(c, a, cov, float(np.sqrt(a_var)), float(np.sqrt(np.mean(res**2))))


def _nearest(o, d) -> np.ndarray:
    """The point nearest to rays (o, d), least squares: Σ (I − d dᵀ) c = Σ (I − d dᵀ) o."""
    proj = np.eye(3) - d[:, :, None] * d[:, None, :]
    return np.linalg.solve(proj.sum(axis=0), np.einsum("nij,nj->i", proj, o))


def triangulate(cameras, cols, rows, pixel_sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """(centre (3,), covariance (3 × 3)) of the point whose images are (cols[k], rows[k])
    in ``cameras[k]`` (module doc); ``pixel_sigma`` the 1σ of each image coordinate (px)."""
    if len(cameras) < 2:
        raise ValueError("triangulate: a point needs two views or more")

    def point(cams, cc=cols, rr=rows):
        o, d = zip(*(cam.rays(c, r) for cam, c, r in zip(cams, cc, rr, strict=True)), strict=True)
        return _nearest(np.array(o), np.array(d))

    c = point(cameras)
    if not np.all(np.isfinite(c)):
        raise ValueError("triangulate: a ray misses the liquid")
    # the fit's share: each image coordinate moved by its σ
    cols, rows = np.asarray(cols, float), np.asarray(rows, float)
    jp, h = [], 1e-3
    for k in range(len(cameras)):
        for moved in (
            (cols + h * (np.arange(len(cols)) == k), rows),
            (cols, rows + h * (np.arange(len(rows)) == k)),
        ):
            jp.append((point(cameras, *moved) - c) / h)
    jp = np.column_stack(jp)
    cov = pixel_sigma**2 * jp @ jp.T
    g, c_theta = _calibration_jacobian(point, cameras)
    return c, cov + g @ c_theta @ g.T


def _calibration_jacobian(fn, cameras):
    """(∂fn/∂θ, C_θ) over the uncertain parameters θ of every camera (block diagonal)."""
    cols, blocks = [], []
    base = list(cameras)
    for k, cam in enumerate(base):
        if cam.covariance is None:
            continue
        p = cam.params()
        free = np.nonzero(np.diag(cam.covariance) > 0)[0]
        blocks.append(cam.covariance[np.ix_(free, free)])
        for i in free:
            h = 0.01 * np.sqrt(cam.covariance[i, i])
            step = np.zeros_like(p)
            step[i] = h
            plus, minus = list(base), list(base)
            plus[k], minus[k] = cam.with_params(p + step), cam.with_params(p - step)
            cols.append((fn(plus) - fn(minus)) / (2 * h))
    if not cols:
        return np.zeros((len(fn(base)), 0)), np.zeros((0, 0))
    n = sum(len(b) for b in blocks)
    c_theta = np.zeros((n, n))
    at = 0
    for b in blocks:
        c_theta[at : at + len(b), at : at + len(b)] = b
        at += len(b)
    return np.column_stack(cols), c_theta
