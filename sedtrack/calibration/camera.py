"""Camera models: where an image point looks in the world, and where a world point shows.

:class:`Camera`, a calibrated pinhole camera: OpenCV's intrinsics and distortion
(k1, k2, p1, p2, k3), its pose in the world frame (z up) and the medium between it and
the spheres (:mod:`sedtrack.calibration.media`), with the covariance of all of these
(:data:`PARAMS`), so that positions can carry the calibration's uncertainty.  Its
``world`` has the signature of the hand scale's, the simplest camera model, which stays
for folders without a calibration (:class:`sedtrack.tracking.fuse.View`: orthographic,
``scale_px_per_m`` typed by hand in ``experiment.toml``).

Pixel centres at integer coordinates (OpenCV).  World frame: z up; poses map world to
camera, x_cam = R x_world + t (OpenCV's rvec, tvec).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from sedtrack.calibration import media
from sedtrack.files.calibration import PARAMS, CameraRecord, Medium
from sedtrack.files.experiment import CAMERA_BASES

#: Undistortion iterates until the reprojection error is below this (px).
UNDISTORT = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)


def _nominal_axes(name: str):
    col, row, toward = (np.asarray(b, float) for b in CAMERA_BASES[name])
    return col, row, -toward


@dataclass(frozen=True)
class Camera:
    """A calibrated camera (module doc).

    Attributes
    ----------
    name : 'side' or 'top'.
    image_size : (width, height) in pixels.
    K : 3 × 3 camera matrix (px); dist : (k1, k2, p1, p2, k3).
    rvec, tvec : the pose, world → camera (rad, m).
    medium : what lies between the camera and the spheres.
    covariance : over :data:`PARAMS` (zeros for values held fixed); None if unknown.
    """

    name: str
    image_size: tuple[int, int]
    K: np.ndarray
    dist: np.ndarray
    rvec: np.ndarray
    tvec: np.ndarray
    medium: Medium = field(default_factory=Medium)
    covariance: np.ndarray | None = None
    geometry: media.Geometry | None = None

    def __post_init__(self):
        if self.geometry is None:
            object.__setattr__(self, "geometry", media.Geometry.of(self.medium))

    # ------------------------------------------------------------------ parameters

    @classmethod
    def from_record(cls, record: CameraRecord) -> Camera:
        """The camera a camera file stores."""
        base = cls(
            record.name,
            tuple(record.image_size),
            np.eye(3),
            np.zeros(5),
            np.zeros(3),
            np.zeros(3),
            record.medium,
            np.asarray(record.covariance, float),
        )
        return base.with_params(record.params)

    def record(self, model: str, rms_px: float, world_rms_px: float, views: int) -> CameraRecord:
        """This camera as a camera file stores it."""
        cov = np.zeros((len(PARAMS),) * 2) if self.covariance is None else self.covariance
        return CameraRecord(
            self.name,
            tuple(int(v) for v in self.image_size),
            model,
            tuple(float(v) for v in self.params()),
            tuple(tuple(float(v) for v in row) for row in cov),
            float(rms_px),
            float(world_rms_px),
            int(views),
            self.medium,
        )

    def params(self) -> np.ndarray:
        """The values of :data:`PARAMS`."""
        g = self.geometry
        return np.concatenate(
            [
                [self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]],
                self.dist,
                np.ravel(self.rvec),
                np.ravel(self.tvec),
                [g.shift_m, g.glass_m, g.glass_index, g.liquid_index],
            ]
        )

    def with_params(self, p) -> Camera:
        """This camera with the values of :data:`PARAMS` set to ``p``."""
        p = np.asarray(p, float)
        K = np.array([[p[0], 0.0, p[2]], [0.0, p[1], p[3]], [0.0, 0.0, 1.0]])
        g = self.geometry
        geom = g.perturbed(
            p[15] - g.shift_m, p[16] - g.glass_m, p[17] - g.glass_index, p[18] - g.liquid_index
        )
        return replace(
            self, K=K, dist=p[4:9].copy(), rvec=p[9:12].copy(), tvec=p[12:15].copy(), geometry=geom
        )

    @property
    def R(self) -> np.ndarray:
        """World → camera rotation."""
        return cv2.Rodrigues(np.asarray(self.rvec, float))[0]

    @property
    def centre(self) -> np.ndarray:
        """The optical centre in the world (m)."""
        return -self.R.T @ np.ravel(self.tvec)

    # ------------------------------------------------------------------ geometry

    def air_rays(self, cols, rows) -> np.ndarray:
        """Unit world directions (…, 3) of the rays leaving the optical centre towards
        image points, before refraction (undistorted by ``cv2.undistortPoints``)."""
        cols, rows = np.broadcast_arrays(np.asarray(cols, float), np.asarray(rows, float))
        pts = np.stack([cols.ravel(), rows.ravel()], -1)[:, None, :]
        xy = cv2.undistortPoints(pts, self.K, self.dist, criteria=UNDISTORT)[:, 0, :]
        d = np.column_stack([xy, np.ones(len(xy))]) @ self.R  # R^T (x, y, 1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return d.reshape(*cols.shape, 3)

    def rays(self, cols, rows):
        """(origins, unit directions), each (…, 3): the rays of image points in the liquid
        (in air without a medium); NaN where a ray misses the liquid."""
        d = self.air_rays(cols, rows)
        o = np.broadcast_to(self.centre, d.shape)
        return media.trace(self.geometry, o, d, self.centre)

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(columns, rows) of world points (…, 3) in the liquid, through the medium."""
        points = np.asarray(points, float)
        d = media.aim(self.geometry, self.centre, points)
        shape = d.shape[:-1]
        img, _ = cv2.projectPoints(
            (self.centre + d).reshape(-1, 1, 3),
            np.asarray(self.rvec, float),
            np.asarray(self.tvec, float),
            self.K,
            self.dist,
        )
        img = img.reshape(*shape, 2)
        return img[..., 0], img[..., 1]

    def world(self, col, row, centre_m=(0.0, 0.0, 0.0)):
        """Where image points' rays meet the plane through ``centre_m`` square to the
        camera's nominal axis: (x, z) for the side view, (x, y) for the top (m)."""
        o, d = self.rays(col, row)
        _, _, axis = _nominal_axes(self.name)
        c = np.asarray(centre_m, float)
        t = ((c - o) @ axis) / (d @ axis)
        p = o + t[..., None] * d
        return p[..., 0], p[..., 2] if self.name == "side" else p[..., 1]

    def world_covariance(self, cols, rows, centre_m=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(n, 2, 2) covariance (m²) of :meth:`world` at image points (n,) due to the
        calibration's uncertainty: J C Jᵀ, J by central differences of steps 0.01 σ."""
        if self.covariance is None:
            raise ValueError(f"camera {self.name}: no covariance (not a calibrated camera)")
        cols, rows = np.ravel(cols), np.ravel(rows)
        p = self.params()
        jac = np.zeros((len(cols), 2, len(p)))
        for k in np.nonzero(np.diag(self.covariance) > 0)[0]:
            h = 0.01 * np.sqrt(self.covariance[k, k])
            step = np.zeros_like(p)
            step[k] = h
            a = np.stack(self.with_params(p + step).world(cols, rows, centre_m), -1)
            b = np.stack(self.with_params(p - step).world(cols, rows, centre_m), -1)
            jac[:, :, k] = (a - b) / (2 * h)
        return jac @ self.covariance @ np.swapaxes(jac, 1, 2)

    def local_scale(self, point) -> tuple[float, float]:
        """(column, row) pixels per metre at a world ``point``, along the camera's nominal
        image axes (the hand scale this camera amounts to there)."""
        col, row, _ = _nominal_axes(self.name)
        h = 1e-5
        p = np.asarray(point, float)
        c0, r0 = self.project(p)
        c1, _ = self.project(p + h * col)
        _, r1 = self.project(p + h * row)
        return float(abs(c1 - c0) / h), float(abs(r1 - r0) / h)
