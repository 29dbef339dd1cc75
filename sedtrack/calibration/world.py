"""A calibrated camera's pose in the world frame (z up), from the target lying in the vessel.

The target's points in the world are X = origin + u x̂ + v ŷ (its axes as
``calibration.toml`` gives them).  Seen through the vessel, their images obey the camera
model with refraction (:meth:`sedtrack.calibration.camera.Camera.project`), so the pose
(r, t) is the least-squares fit of that model (``scipy.optimize.least_squares``), started
from ``cv2.solvePnP`` ignoring the refraction.

Uncertainty (first order): with J_p the Jacobian of the residuals in the pose and J_θ in
the intrinsics and the medium's values θ (covariance C_θ from the views in air and the
lab's σ's), the pose moves by G dθ, G = −(J_pᵀJ_p)⁻¹ J_pᵀ J_θ, and
C_pp = σ² (J_pᵀJ_p)⁻¹ + G C_θ Gᵀ, C_pθ = G C_θ: the 19 × 19 covariance over
:data:`sedtrack.files.calibration.PARAMS` that the positions' error bars use.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.optimize import least_squares

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.intrinsics import Intrinsics
from sedtrack.calibration.targets import Detection
from sedtrack.files.calibration import CalibrationCamera

#: Indices of the pose and of the rest among PARAMS.
POSE = slice(9, 15)
OTHERS = np.r_[0:9, 15:19]


def world_points(det: Detection, cam: CalibrationCamera) -> np.ndarray:
    """The detected target points (n, 3) in the world frame (m)."""
    ex, ey = (np.asarray(v, float) for v in cam.target_axes())
    ey = ey - (ey @ ex) * ex
    ey /= np.linalg.norm(ey)
    u, v = det.object_points[:, 0], det.object_points[:, 1]
    return np.asarray(cam.world_origin_m, float) + u[:, None] * ex + v[:, None] * ey


def medium_sigmas(cam: CalibrationCamera) -> np.ndarray:
    """1σ of the medium's four values (shift, glass thickness, glass and liquid index)."""
    m = cam.medium
    if m.kind == "air":
        return np.zeros(4)
    glass = (m.glass_sigma_m, m.glass_index_sigma) if m.glass_m > 0 else (0.0, 0.0)
    return np.array([m.point_sigma_m, glass[0], glass[1], m.liquid_index_sigma])


def locate(det: Detection, intr: Intrinsics, cam: CalibrationCamera) -> tuple[Camera, float]:
    """(the camera placed in the world, with its covariance; the view's RMS, px)."""
    X = world_points(det, cam)
    ok, r0, t0 = cv2.solvePnP(X, det.image_points, intr.K, intr.dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise ValueError(f"{det.source}: the camera's pose could not be found")
    camera = Camera(
        cam.name, intr.image_size, intr.K, intr.dist, np.ravel(r0), np.ravel(t0), cam.medium
    )
    p0 = camera.params()

    def residuals(pose, params=p0):
        p = params.copy()
        p[POSE] = pose
        c, r = camera.with_params(p).project(X)
        return np.concatenate([c - det.image_points[:, 0], r - det.image_points[:, 1]])

    fit = least_squares(residuals, p0[POSE], method="lm", x_scale="jac", xtol=1e-14, ftol=1e-14)
    res = fit.fun
    if not (fit.success and np.all(np.isfinite(res))):
        raise ValueError(f"{det.source}: the camera's pose did not converge ({fit.message})")
    p_hat = p0.copy()
    p_hat[POSE] = fit.x
    jp = fit.jac
    jt = _jacobian(lambda q: residuals(fit.x, q), p_hat, OTHERS)
    n = len(res)
    sigma2 = float(res @ res) / max(n - 6, 1)
    c_theta = np.zeros((len(p0), len(p0)))
    c_theta[:9, :9] = intr.covariance
    c_theta[15:, 15:] = np.diag(medium_sigmas(cam) ** 2)
    c_oo = c_theta[np.ix_(OTHERS, OTHERS)]
    inv = np.linalg.inv(jp.T @ jp)
    g = -inv @ jp.T @ jt
    cov = c_theta.copy()
    cov[POSE, POSE] = sigma2 * inv + g @ c_oo @ g.T
    cov[POSE, OTHERS] = g @ c_oo
    cov[OTHERS, POSE] = (g @ c_oo).T
    placed = Camera(
        cam.name,
        intr.image_size,
        intr.K,
        intr.dist,
        p_hat[9:12],
        p_hat[12:15],
        cam.medium,
        cov,
    )
    return placed, float(np.sqrt(np.mean(res[: n // 2] ** 2 + res[n // 2 :] ** 2)))


def _jacobian(fn, p, which, rel: float = 1e-6) -> np.ndarray:
    """Central differences of ``fn`` in the parameters ``which`` of ``p``."""
    cols = []
    for k in which:
        h = rel * max(abs(p[k]), 1e-3)
        a, b = p.copy(), p.copy()
        a[k] += h
        b[k] -= h
        cols.append((fn(a) - fn(b)) / (2 * h))
    return np.column_stack(cols)
