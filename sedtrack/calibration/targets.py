"""Finding a calibration target in an image: chessboard, ChArUco board or dot grid.

Each target (:class:`sedtrack.files.calibration.Target`) has its points in its own frame
(:func:`object_points`: metres, z = 0) and a detector, all OpenCV's:

- chessboard: ``cv2.findChessboardCorners`` (adaptive threshold, normalised image), then
  ``cv2.cornerSubPix`` with a window of at most 0.4 of the smallest corner spacing (so that
  it never reaches the next corner);
- ChArUco: ``cv2.aruco.CharucoDetector`` (markers, then the chessboard corners between them,
  refined by ``cv2.cornerSubPix``), which sees a board partly; at least
  :data:`MIN_CHARUCO` corners are needed;
- dots: ``cv2.findCirclesGrid`` (symmetric grid of dark dots; the blob centres, which under
  perspective sit slightly off the dots' true centres: prefer a chessboard where it matters).

A target not found is a ValueError naming the image and how many corners (dots) were seen:
for a chessboard the largest complete part of it that ``cv2.findChessboardCorners`` finds,
for ChArUco the corners the detector interpolated, for dots the blobs of the grid's detector.
"""

from __future__ import annotations

import glob
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sedtrack.files.calibration import Target

#: Fewest ChArUco corners a view must show.
MIN_CHARUCO = 6
#: cornerSubPix stops after this many iterations or a step below 0.001 px.
SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.001)


@dataclass(frozen=True)
class Detection:
    """A target found in one image: its points in the image (px) and on the target (m)."""

    source: str
    image_points: np.ndarray  # (n, 2)
    object_points: np.ndarray  # (n, 3)
    ids: np.ndarray  # (n,) index of each point among object_points(target)


def object_points(target: Target) -> np.ndarray:
    """All the target's points (n, 3) in its frame (m): row by row, x fastest."""
    if target.kind == "charuco":
        return np.asarray(target.charuco_board().getChessboardCorners(), float).reshape(-1, 3)
    nu, nv = target.size
    grid = np.mgrid[0:nu, 0:nv].T.reshape(-1, 2) * target.pitch_m
    return np.column_stack([grid, np.zeros(len(grid))])


def detect(image: np.ndarray, target: Target, source: str) -> Detection:
    """The target in a grey ``image`` (uint8); ValueError when it is not there (module doc)."""
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if target.kind == "chessboard":
        return _chessboard(image, target, source)
    if target.kind == "charuco":
        return _charuco(image, target, source)
    return _dots(image, target, source)


def _chessboard(image, target, source):
    size = tuple(target.size)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(image, size, flags=flags)
    if not ok:
        raise ValueError(
            f"{source}: chessboard of {size[0]} × {size[1]} inner corners not found: "
            f"{_largest_part(image, size, flags)} of its {size[0] * size[1]} corners seen"
        )
    grid = corners.reshape(size[1], size[0], 2)
    spacing = min(
        np.linalg.norm(np.diff(grid, axis=1), axis=-1).min(),
        np.linalg.norm(np.diff(grid, axis=0), axis=-1).min(),
    )
    corners = _subpix(image, corners, spacing)
    n = size[0] * size[1]
    return Detection(
        source, corners.reshape(-1, 2).astype(float), object_points(target), np.arange(n)
    )


def _subpix(image, corners, spacing):
    """``cv2.cornerSubPix`` with a half-window of 0.4 ``spacing`` (px), 2 to 11 px."""
    half = int(max(2, min(11, 0.4 * spacing)))
    return cv2.cornerSubPix(image, corners.astype(np.float32), (half, half), (-1, -1), SUBPIX)


def _largest_part(image, size, flags) -> int:
    """Inner corners of the largest complete sub-board found (0 if none)."""
    parts = sorted(
        ((a, b) for a in range(3, size[0] + 1) for b in range(3, size[1] + 1) if (a, b) != size),
        key=lambda ab: -ab[0] * ab[1],
    )
    for a, b in parts[:24]:
        if cv2.findChessboardCorners(image, (a, b), flags=flags)[0]:
            return a * b
    return 0


def _charuco(image, target, source):
    detector = cv2.aruco.CharucoDetector(target.charuco_board())
    corners, ids, _, _ = detector.detectBoard(image)
    n = 0 if ids is None else len(ids)
    if n < MIN_CHARUCO:
        nu, nv = target.size
        raise ValueError(
            f"{source}: ChArUco board not found: {n} of its {(nu - 1) * (nv - 1)} corners "
            f"seen (at least {MIN_CHARUCO} needed)"
        )
    ids = ids.ravel().astype(int)
    # the detector places corners from the markers' homography; refine them on the image
    pts = corners.reshape(-1, 2)
    gaps = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + np.eye(len(pts)) * 1e9
    # the window stays inside the white rim between a square's edge and its marker
    rim = 0.5 * (1.0 - target.marker_m / target.pitch_m)
    corners = _subpix(image, corners, gaps.min() * rim / 0.4)
    return Detection(source, corners.reshape(-1, 2).astype(float), object_points(target)[ids], ids)


def _dots(image, target, source):
    size = tuple(target.size)
    ok, centres = cv2.findCirclesGrid(image, size, flags=cv2.CALIB_CB_SYMMETRIC_GRID)
    if not ok:
        seen = len(cv2.SimpleBlobDetector_create().detect(image))  # findCirclesGrid's own
        raise ValueError(
            f"{source}: grid of {size[0]} × {size[1]} dots not found: {seen} dots seen"
        )
    n = size[0] * size[1]
    return Detection(
        source, centres.reshape(-1, 2).astype(float), object_points(target), np.arange(n)
    )


def reversed_order(det: Detection, target: Target) -> Detection:
    """The same detection with its points in reverse order (the target turned by 180°,
    which a chessboard or dot grid cannot tell from the image)."""
    n = len(object_points(target))
    return Detection(det.source, det.image_points[::-1].copy(), det.object_points, np.arange(n))


def read_images(folder: Path, spec: str, step: int = 1):
    """(name, grey image) of the views ``spec`` names, relative to ``folder``: a glob of
    image files, or a video file (every ``step``-th frame); ValueError when none."""
    path = folder / spec
    if path.is_file() and path.suffix.lower() not in {
        ".png",
        ".jpg",
        ".jpeg",
        ".tif",
        ".tiff",
        ".bmp",
    }:
        cap = cv2.VideoCapture(str(path))
        if not cap.isOpened():
            raise ValueError(f"{path}: cannot open the video")
        k, out = 0, []
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            if k % step == 0:
                out.append((f"{spec} frame {k}", cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)))
            k += 1
        cap.release()
        if not out:
            raise ValueError(f"{path}: no frames")
        return out
    names = sorted(glob.glob(str(folder / spec)))
    if not names:
        raise ValueError(f"{folder / spec}: no such image(s)")
    out = []
    for name in names:
        image = cv2.imread(name, cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError(f"{name}: not an image OpenCV reads")
        out.append((str(Path(name).relative_to(folder)), image))
    return out
