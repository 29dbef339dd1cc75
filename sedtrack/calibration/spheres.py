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
parameters θ (:data:`sedtrack.files.calibration.PARAMS`, central differences of 0.01 σ);
the calibration's share is common to every frame, so its error is too.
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


def _rays(views, cameras=None):
    """Rim rays (o, d), (n, 3) each, of ``views`` (through ``cameras`` if given instead)."""
    o, d = [], []
    for k, (cam, cols, rows) in enumerate(views):
        cam = cam if cameras is None else cameras[k]
        oo, dd = cam.rays(np.asarray(cols, float), np.asarray(rows, float))
        o.append(oo.reshape(-1, 3))
        d.append(dd.reshape(-1, 3))
    return np.concatenate(o), np.concatenate(d)


def sphere_from_rim(views, radius_m=None, plane=None, start=None) -> Sphere:
    """The sphere whose outline the rim points show (module doc).

    ``views``: (camera, columns, rows) per view, the rim points in pixels; ``radius_m``:
    the known radius, or None to fit it; ``plane``: (point, normal) the centre lies on, or
    None; ``start``: a first guess of the centre (default: the point nearest the rays).
    The calibration's share of the covariance is G C_θ Gᵀ with G = −(JᵀJ)⁻¹ Jᵀ ∂r/∂θ
    (the fit's parameters move with the cameras' θ to first order).
    """
    o, d = _rays(views)
    ok = np.all(np.isfinite(o) & np.isfinite(d), axis=1)
    if ok.sum() < 4:
        raise ValueError(f"sphere: {ok.sum()} rim rays reach the liquid; at least 4 needed")
    basis, origin = np.eye(3), np.zeros(3)
    if plane is not None:
        origin, normal = (np.asarray(v, float) for v in plane)
        normal = normal / np.linalg.norm(normal)
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        basis = np.column_stack([u, np.cross(normal, u)])
    n_c = basis.shape[1]

    def unpack(q):
        return origin + basis @ q[:n_c], (q[n_c] if radius_m is None else radius_m)

    def residuals(q, o=o[ok], d=d[ok]):
        c, a = unpack(q)
        return np.linalg.norm(np.cross(c - o, d), axis=1) - a

    c0 = _nearest(o[ok], d[ok]) if start is None else np.asarray(start, float)
    q0 = basis.T @ (c0 - origin)
    if radius_m is None:
        q0 = np.append(q0, np.median(np.linalg.norm(np.cross(c0 - o[ok], d[ok]), axis=1)))
    fit = least_squares(residuals, q0, method="lm", x_scale="jac", xtol=1e-15, ftol=1e-15)
    jac, res = fit.jac, fit.fun
    inv = np.linalg.inv(jac.T @ jac)
    cov_q = float(res @ res) / max(len(res) - len(q0), 1) * inv

    def moved_residuals(cams):
        oo, dd = _rays(views, cams)
        return residuals(fit.x, oo[ok], dd[ok])

    dr, c_theta = _calibration_jacobian(moved_residuals, [v[0] for v in views])
    g = -inv @ jac.T @ dr
    cov_q = cov_q + g @ c_theta @ g.T
    c, a = unpack(fit.x)
    cov = basis @ cov_q[:n_c, :n_c] @ basis.T
    a_sigma = float(np.sqrt(cov_q[n_c, n_c])) if radius_m is None else 0.0
    return Sphere(c, float(a), cov, a_sigma, float(np.sqrt(np.mean(res**2))))


def _nearest(o, d) -> np.ndarray:
    """The points nearest to rays (o, d), (K, …, 3): Σ_k (I − d dᵀ) c = Σ_k (I − d dᵀ) o."""
    proj = np.eye(3) - d[..., :, None] * d[..., None, :]
    rhs = np.einsum("...ij,...j->...i", proj, o).sum(axis=0)
    return np.linalg.solve(proj.sum(axis=0), rhs[..., None])[..., 0]


def triangulate(cameras, cols, rows, pixel_sigma):
    """(centres (n, 3), covariances (n, 3, 3), G (n, 3, m), C_θ (m, m)) of the points whose
    images are (cols[k], rows[k]) (each (n,)) in ``cameras[k]`` (module doc); ``pixel_sigma``
    the 1σ of each image coordinate (px; a number, one per point, or (2K, n): per point
    camera 0's column and row, camera 1's, …).  G = ∂c/∂θ over the
    cameras' uncertain parameters θ (covariance C_θ) gives the covariance between points
    that share the calibration, G_i C_θ G_jᵀ.  NaN where a ray misses the liquid."""
    if len(cameras) < 2:
        raise ValueError("triangulate: a point needs two views or more")
    cols, rows = np.asarray(cols, float), np.asarray(rows, float)

    def points(cams, cc=cols, rr=rows):
        rays = [cam.rays(c, r) for cam, c, r in zip(cams, cc, rr, strict=True)]
        return _nearest(np.array([o for o, _ in rays]), np.array([d for _, d in rays]))

    c = points(cameras)
    h = 1e-3  # px: the fit's share, each image coordinate moved in turn
    jp = []
    for k in range(len(cameras)):
        step = h * (np.arange(len(cameras)) == k)[:, None]
        jp += [
            (points(cameras, cols + step, rows) - c) / h,
            (points(cameras, cols, rows + step) - c) / h,
        ]
    jp = np.stack(jp, axis=-1)  # (n, 3, 2K)
    sig = np.asarray(pixel_sigma, float)
    if sig.ndim == 2:  # one σ per image coordinate
        cov = (jp * (sig.T**2)[:, None, :]) @ np.swapaxes(jp, 1, 2)
    else:
        var = np.broadcast_to(sig**2, c.shape[:1])
        cov = var[:, None, None] * jp @ np.swapaxes(jp, 1, 2)
    g, c_theta = _calibration_jacobian(lambda cams: points(cams).ravel(), cameras)
    g = g.reshape(*c.shape, -1)
    return c, cov + g @ c_theta @ np.swapaxes(g, 1, 2), g, c_theta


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
        return np.zeros((np.size(fn(base)), 0)), np.zeros((0, 0))
    n = sum(len(b) for b in blocks)
    c_theta = np.zeros((n, n))
    at = 0
    for b in blocks:
        c_theta[at : at + len(b), at : at + len(b)] = b
        at += len(b)
    return np.column_stack(cols), c_theta
