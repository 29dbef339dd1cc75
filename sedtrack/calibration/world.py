"""A calibrated camera's pose in the world frame (z up), from the target lying in the vessel,
refined jointly with the intrinsics.

In each view in the vessel the target's points are X = origin + u x̂ + v ŷ in the world (its
place as ``calibration.toml`` gives it: ``world`` and every ``world_views`` entry).  Seen
through the vessel, their images obey the camera model with refraction
(:meth:`sedtrack.calibration.camera.Camera.project`).  One least-squares fit
(``scipy.optimize.least_squares``) takes every corner of every view: the views in air
(plain OpenCV projection, each with its own target pose) and the views in the vessel
(through the refraction, all with the one camera pose).  Its parameters are the
intrinsics and distortion terms of the chosen model, the camera's pose and the poses of
the views in air; it starts from ``cv2.calibrateCamera``'s intrinsics and poses
(:mod:`sedtrack.calibration.intrinsics`) and ``cv2.solvePnP`` on the first vessel view
ignoring the refraction.  Fitting them together lets the vessel views correct what the
views in air leave loose (the principal point above all, which a pose from one flat view
would otherwise absorb as tilt); views at several depths fix the tilt against the
sideways shift, which one flat view of a narrow-field camera leaves loose.

Uncertainty (first order): the Gauss–Newton covariance σ² (JᵀJ)⁻¹ (σ² = RSS / (N − p),
one σ for every corner) of every parameter, kept for the intrinsics and the pose; with
J_m the residuals' Jacobian in the medium's four values (covariance C_m from the lab's
σ's), the fit moves by G dm, G = −(JᵀJ)⁻¹ Jᵀ J_m, which adds G C_m Gᵀ and the cross terms
G C_m: the 19 × 19 covariance over :data:`sedtrack.files.calibration.PARAMS`
that the positions' error bars use.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
from scipy.optimize import least_squares

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.intrinsics import FREE, Intrinsics
from sedtrack.calibration.targets import Detection
from sedtrack.files.calibration import CalibrationCamera

#: Indices of the pose and of the medium among PARAMS.
POSE = slice(9, 15)
MEDIUM = slice(15, 19)


def world_points(det: Detection, origin, ex, ey) -> np.ndarray:
    """The detected target points (n, 3) in the world frame (m), the target's origin at
    ``origin`` and its x, y axes along the unit vectors ``ex``, ``ey``."""
    ex, ey = np.asarray(ex, float), np.asarray(ey, float)
    ey = ey - (ey @ ex) * ex
    ey /= np.linalg.norm(ey)
    u, v = det.object_points[:, 0], det.object_points[:, 1]
    return np.asarray(origin, float) + u[:, None] * ex + v[:, None] * ey


def medium_sigmas(cam: CalibrationCamera) -> np.ndarray:
    """1σ of the medium's four values (shift, glass thickness, glass and liquid index)."""
    m = cam.medium
    if m.kind == "air":
        return np.zeros(4)
    glass = (m.glass_sigma_m, m.glass_index_sigma) if m.glass_m > 0 else (0.0, 0.0)
    return np.array([m.point_sigma_m, glass[0], glass[1], m.liquid_index_sigma])


def locate(
    air: list[Detection], intr: Intrinsics, vessel: list[tuple[Detection, np.ndarray]], cam
) -> tuple[Camera, Intrinsics, float]:
    """(the camera placed in the world, with its covariance; the intrinsics refined with
    it; the vessel views' RMS, px) from the views in air ``air`` (those ``intr`` was fitted
    to) and the views in the vessel ``vessel``, (detection, world points) each (module
    doc)."""
    det0, X0 = vessel[0]
    ok, r0, t0 = cv2.solvePnP(X0, det0.image_points, intr.K, intr.dist)
    if not ok:
        raise ValueError(f"{det0.source}: the camera's pose could not be found")
    camera = Camera(
        cam.name, intr.image_size, intr.K, intr.dist, np.ravel(r0), np.ravel(t0), cam.medium
    )
    free = np.array([0, 1, 2, 3, *(4 + k for k in FREE[intr.model])])
    nf = len(free)
    p0 = camera.params()
    X = np.vstack([x for _, x in vessel])
    seen = np.vstack([d.image_points for d, _ in vessel])

    def params(x, medium=None):
        p = p0.copy()
        p[free] = x[:nf]
        p[POSE] = x[nf : nf + 6]
        if medium is not None:
            p[MEDIUM] = medium
        return p

    def in_vessel(p):
        c, r = camera.with_params(p).project(X)
        return np.column_stack([c - seen[:, 0], r - seen[:, 1]]).ravel()

    def in_air(x, want_jac=False):
        p = params(x)
        K = np.array([[p[0], 0, p[2]], [0, p[1], p[3]], [0, 0, 1.0]])
        res, jac = [], []
        for k, det in enumerate(air):
            pose = x[nf + 6 + 6 * k : nf + 12 + 6 * k]
            img, j = cv2.projectPoints(det.object_points, pose[:3], pose[3:], K, p[4:9])
            res.append((img[:, 0, :] - det.image_points).ravel())
            jac.append(j)
        return (np.concatenate(res), jac) if want_jac else np.concatenate(res)

    def residuals(x):
        return np.concatenate([in_air(x), in_vessel(params(x))])

    n_air = sum(2 * len(d.image_points) for d in air)

    def jacobian(x):
        _, blocks = in_air(x, want_jac=True)
        jac = np.zeros((n_air + 2 * len(X), len(x)))
        at = 0
        for k, j in enumerate(blocks):  # columns: r, t, (fx, fy), (cx, cy), 5 distortion
            rows = slice(at, at + len(j))
            jac[rows, :nf] = j[:, 6:15][:, free]
            jac[rows, nf + 6 + 6 * k : nf + 12 + 6 * k] = j[:, :6]
            at += len(j)
        jac[n_air:, : nf + 6] = _jacobian(lambda q: in_vessel(params(q)), x, range(nf + 6))
        return jac

    # the pose alone through the refraction first: solvePnP ignored it
    pose = least_squares(
        lambda q: in_vessel(params(np.concatenate([p0[free], q]))), p0[POSE], method="lm"
    ).x
    x0 = np.concatenate(
        [p0[free], pose, *(np.r_[r, t] for r, t in zip(intr.rvecs, intr.tvecs, strict=True))]
    )
    fit = least_squares(
        residuals, x0, jac=jacobian, method="lm", x_scale="jac", xtol=1e-12, ftol=1e-12
    )
    res = fit.fun
    if not (fit.success and np.all(np.isfinite(res))):
        raise ValueError(f"{det0.source}: the camera's pose did not converge ({fit.message})")
    jac = jacobian(fit.x)
    inv = np.linalg.inv(jac.T @ jac)
    sigma2 = float(res @ res) / max(len(res) - len(fit.x), 1)
    p_hat = params(fit.x)
    c_m = np.diag(medium_sigmas(cam) ** 2)
    jm = np.zeros((len(res), 4))
    jm[n_air:] = _jacobian(lambda m: in_vessel(params(fit.x, m)), p_hat[MEDIUM], range(4))
    g = (-inv @ jac.T @ jm)[: nf + 6]
    which = np.r_[free, np.arange(9, 15)]
    cov = np.zeros((len(p0), len(p0)))
    cov[np.ix_(which, which)] = sigma2 * inv[: nf + 6, : nf + 6] + g @ c_m @ g.T
    cov[which, MEDIUM] = g @ c_m
    cov[MEDIUM, which] = (g @ c_m).T
    cov[MEDIUM, MEDIUM] = c_m
    placed = replace(camera.with_params(p_hat), covariance=cov)
    poses = fit.x[nf + 6 :].reshape(-1, 6)
    air_res = res[:n_air].reshape(-1, 2)
    refined = replace(
        intr,
        K=placed.K,
        dist=placed.dist,
        covariance=cov[:9, :9],
        rms_px=float(np.sqrt(np.mean(np.sum(air_res**2, axis=1)))),
        view_rms_px=_per_view(air_res, [len(d.image_points) for d in air]),
        rvecs=tuple(p[:3] for p in poses),
        tvecs=tuple(p[3:] for p in poses),
    )
    vessel_res = res[n_air:].reshape(-1, 2)
    return placed, refined, float(np.sqrt(np.mean(np.sum(vessel_res**2, axis=1))))


def _per_view(res, sizes) -> np.ndarray:
    """RMS per view (px) of residuals (n, 2) in views of ``sizes`` points."""
    edges = np.cumsum([0, *sizes])
    return np.array(
        [
            np.sqrt(np.mean(np.sum(res[a:b] ** 2, axis=1)))
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )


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
