"""A camera's intrinsics and lens distortion from views of a target, by ``cv2.calibrateCamera``.

Every distortion model of :data:`sedtrack.files.calibration.DISTORTION_MODELS` is OpenCV's
model with some coefficients held at 0 (:data:`FLAGS`).  With ``distortion = "auto"`` the
views choose it: each model is fitted and the one of least Bayesian information criterion,
BIC = N ln(RSS / N) + p ln N (N residual coordinates, p free parameters, poses included),
is kept, so that a term (k3 above all) enters only when the views support it.

Uncertainties: the covariance of (fx, fy, cx, cy, k1, k2, p1, p2, k3) is the Gauss–Newton
one, σ² (JᵀJ)⁻¹ with σ² = RSS / (N − p), over all parameters (intrinsics and every view's
pose; the Jacobian from ``cv2.projectPoints``), reduced to the intrinsics by the Schur
complement.  Its diagonal is OpenCV's ``stdDeviationsIntrinsics`` (a test checks it);
unlike those, it keeps the correlations, which the positions' error bars need.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sedtrack.calibration.targets import Detection
from sedtrack.files.calibration import DISTORTION_MODELS

_FIX = cv2.CALIB_FIX_K4 | cv2.CALIB_FIX_K5 | cv2.CALIB_FIX_K6
#: OpenCV flags of each distortion model (coefficients not named are held at 0).
FLAGS = {
    "none": _FIX
    | cv2.CALIB_FIX_K1
    | cv2.CALIB_FIX_K2
    | cv2.CALIB_FIX_K3
    | cv2.CALIB_ZERO_TANGENT_DIST,
    "k1": _FIX | cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3 | cv2.CALIB_ZERO_TANGENT_DIST,
    "k1k2": _FIX | cv2.CALIB_FIX_K3 | cv2.CALIB_ZERO_TANGENT_DIST,
    "k1k2p": _FIX | cv2.CALIB_FIX_K3,
    "k1k2k3": _FIX | cv2.CALIB_ZERO_TANGENT_DIST,
    "k1k2pk3": _FIX,
}
#: Which of (k1, k2, p1, p2, k3) each model fits.
FREE = {
    "none": (),
    "k1": (0,),
    "k1k2": (0, 1),
    "k1k2p": (0, 1, 2, 3),
    "k1k2k3": (0, 1, 4),
    "k1k2pk3": (0, 1, 2, 3, 4),
}
#: Levenberg–Marquardt stops after this many iterations or a relative change below 1e-12.
CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)
#: Fewest views a calibration accepts.
MIN_VIEWS = 4
#: Above these 1σ (focal length, relative; principal point, px) the views say that more
#: views, or more tilted ones, are needed: a focal length to 0.1 % and a principal
#: point to 0.5 px (docs/calibration.md) are then out of reach at 2σ.
WELL_DETERMINED = (5e-4, 0.25)


@dataclass(frozen=True)
class Intrinsics:
    """The result of :func:`calibrate`.

    Attributes
    ----------
    model : the distortion model fitted.
    image_size : (width, height), px.
    K : 3 × 3 camera matrix (px); dist : (k1, k2, p1, p2, k3).
    covariance : 9 × 9 over (fx, fy, cx, cy, k1, k2, p1, p2, k3); zeros for terms held at 0.
    rms_px : reprojection RMS over all points (px, per point: both coordinates).
    view_rms_px : the same per view.
    rvecs, tvecs : each view's target pose (target → camera; rad, m).
    bic : the model's information criterion (module doc).
    sources : the views' names.
    """

    model: str
    image_size: tuple[int, int]
    K: np.ndarray
    dist: np.ndarray
    covariance: np.ndarray
    rms_px: float
    view_rms_px: np.ndarray
    rvecs: tuple
    tvecs: tuple
    bic: float
    sources: tuple[str, ...]

    @property
    def sigma(self) -> np.ndarray:
        """1σ of (fx, fy, cx, cy, k1, k2, p1, p2, k3)."""
        return np.sqrt(np.diag(self.covariance))

    def advice(self) -> list[str]:
        """Warnings, in words, of parameters the views leave poorly determined."""
        s = self.sigma
        out = []
        rel = max(s[0] / self.K[0, 0], s[1] / self.K[1, 1])
        if rel > WELL_DETERMINED[0]:
            out.append(
                f"focal length known to {100 * rel:.2f} % (1σ): take more views, tilted more"
            )
        if max(s[2], s[3]) > WELL_DETERMINED[1]:
            out.append(
                f"principal point known to {max(s[2], s[3]):.2f} px (1σ): take more views, "
                "reaching the frame's corners"
            )
        return out

    def residuals(self, detections) -> list[np.ndarray]:
        """Image minus reprojected points (n, 2) of each view (px)."""
        out = []
        for det, r, t in zip(detections, self.rvecs, self.tvecs, strict=True):
            img, _ = cv2.projectPoints(det.object_points, r, t, self.K, self.dist)
            out.append(det.image_points - img[:, 0, :])
        return out


def calibrate(detections: list[Detection], image_size, model: str = "auto") -> Intrinsics:
    """The intrinsics from the views ``detections`` (module doc); ValueError with fewer than
    :data:`MIN_VIEWS` views or when the fit does not converge to finite values."""
    if len(detections) < MIN_VIEWS:
        raise ValueError(
            f"calibration needs at least {MIN_VIEWS} views of the target, got {len(detections)}"
        )
    if model == "auto":
        fits = [_fit(detections, image_size, m) for m in DISTORTION_MODELS]
        return min(fits, key=lambda f: f.bic)
    if model not in FLAGS:
        raise ValueError(f"distortion = {model!r}: must be 'auto' or one of {DISTORTION_MODELS}")
    return _fit(detections, image_size, model)


def _fit(detections, image_size, model) -> Intrinsics:
    obj = [d.object_points.astype(np.float32) for d in detections]
    img = [d.image_points.astype(np.float32).reshape(-1, 1, 2) for d in detections]
    w, h = image_size
    K0 = cv2.initCameraMatrix2D(obj, img, (w, h))  # from the views' homographies
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(
        obj, img, (w, h), K0, np.zeros(5), flags=FLAGS[model], criteria=CRITERIA
    )[:5]
    dist = np.ravel(dist)[:5].astype(float)
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(dist)) and np.isfinite(rms)):
        raise ValueError(f"calibration (model {model}) did not converge: non-finite parameters")
    rvecs = tuple(np.ravel(r).astype(float) for r in rvecs)
    tvecs = tuple(np.ravel(t).astype(float) for t in tvecs)
    cov, rss, n_obs, n_par, per_view = _covariance(detections, K, dist, rvecs, tvecs, FREE[model])
    return Intrinsics(
        model,
        (int(w), int(h)),
        K,
        dist,
        cov,
        float(np.sqrt(rss / (n_obs / 2))),
        per_view,
        rvecs,
        tvecs,
        float(n_obs * np.log(rss / n_obs) + n_par * np.log(n_obs)),
        tuple(d.source for d in detections),
    )


def _covariance(detections, K, dist, rvecs, tvecs, free_dist):
    """(9 × 9 covariance of the intrinsics, RSS, N, p, per-view RMS) (module doc)."""
    free = [0, 1, 2, 3, *(4 + k for k in free_dist)]
    nf = len(free)
    info = np.zeros((nf, nf))  # the intrinsics' block of JᵀJ after eliminating the poses
    rss, n_obs, per_view = 0.0, 0, []
    for det, r, t in zip(detections, rvecs, tvecs, strict=True):
        img, jac = cv2.projectPoints(det.object_points, r, t, K, dist)
        res = det.image_points - img[:, 0, :]
        rss += float(np.sum(res**2))
        n_obs += res.size
        per_view.append(float(np.sqrt(np.mean(np.sum(res**2, axis=1)))))
        # jac columns: rvec (3), tvec (3), fx fy (2), cx cy (2), k1 k2 p1 p2 k3 (5)
        jp = jac[:, :6]
        ji = jac[:, 6:15][:, free]
        app = jp.T @ jp
        api = jp.T @ ji
        info += ji.T @ ji - api.T @ np.linalg.solve(app, api)
    n_par = nf + 6 * len(detections)
    sigma2 = rss / max(n_obs - n_par, 1)
    cov = np.zeros((9, 9))
    cov[np.ix_(free, free)] = sigma2 * np.linalg.inv(info)
    return cov, rss, n_obs, n_par, np.array(per_view)


def view_pose(det: Detection, K, dist) -> tuple[np.ndarray, np.ndarray, float]:
    """(rvec, tvec, RMS px) of a view not in the calibration, by ``cv2.solvePnP``."""
    ok, r, t = cv2.solvePnP(
        det.object_points, det.image_points, K, dist, flags=cv2.SOLVEPNP_ITERATIVE
    )
    if not ok:
        raise ValueError(f"{det.source}: the target's pose could not be found")
    img, _ = cv2.projectPoints(det.object_points, r, t, K, dist)
    rms = float(np.sqrt(np.mean(np.sum((det.image_points - img[:, 0, :]) ** 2, axis=1))))
    return np.ravel(r), np.ravel(t), rms
