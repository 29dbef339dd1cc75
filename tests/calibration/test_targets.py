"""Each kind of target, drawn by the renderer at a known pose, found where it is drawn."""

import cv2
import numpy as np
import pytest

from sedtrack.calibration import targets
from sedtrack.files.calibration import Target
from sedtrack.scenes.optics import Optics, rotation_xyz
from sedtrack.scenes.render import Camera as Lens
from sedtrack.scenes.scene import Blur, CameraSpec, Noise
from sedtrack.scenes.targets import look
from sedtrack.scenes.traced import TracedCamera, paint_plane, plane_coordinates

KINDS = {
    # bound (px) on the RMS distance between found and true image points: corners are
    # sub-pixel; blob centres sit off the dots' projected centres under perspective
    "chessboard": (Target("chessboard", (9, 6), 4e-3), 0.05),
    "charuco": (Target("charuco", (8, 6), 8e-3, marker_m=5.6e-3, dictionary="DICT_4X4_50"), 0.05),
    "dots": (Target("dots", (7, 5), 5e-3, dot_diameter_m=2.5e-3), 0.15),
}


@pytest.fixture(scope="module")
def camera():
    spec = CameraSpec(
        "side", (800, 600), 30.0, 5e3, effects=(Blur(0.6), Noise(2.0)), pinhole_distance_m=0.2
    )
    optics = Optics(spec)
    return spec, optics, TracedCamera(optics, (600, 800), through_medium=False)


@pytest.mark.parametrize("kind", KINDS)
def test_target_found_where_drawn(camera, kind):
    spec, optics, traced = camera
    target, bound = KINDS[kind]
    rot = rotation_xyz(0.3, -0.2, 0.1)
    pts = targets.object_points(target)
    t = np.array([0.0, 0.0, 0.2]) - rot @ pts.mean(axis=0)
    origin = optics.centre + optics.basis @ t
    ex, ey = optics.basis @ rot[:, 0], optics.basis @ rot[:, 1]
    frame = paint_plane(plane_coordinates(traced, origin, ex, ey), look(target), 20.0)
    image = Lens((600, 800), spec.effects, 1, "side").frame([[]], frame)
    det = targets.detect(image, target, kind)
    true, _ = cv2.projectPoints(det.object_points, cv2.Rodrigues(rot)[0], t, optics.K, optics.dist)
    found = det.image_points
    if kind != "charuco":  # a symmetric grid may be found from either end
        flipped = targets.reversed_order(det, target).image_points
        if np.abs(flipped - true[:, 0]).mean() < np.abs(found - true[:, 0]).mean():
            found = flipped
    err = np.sqrt(np.mean(np.sum((found - true[:, 0]) ** 2, axis=1)))
    # ChArUco interpolates the corners beside the markers it finds: not always all
    assert len(found) >= (0.8 if kind == "charuco" else 1.0) * len(pts)
    assert err < bound


def test_missing_target_counts_what_it_saw():
    target = KINDS["dots"][0]
    image = np.full((200, 200), 240, np.uint8)
    cv2.circle(image, (100, 100), 15, 20, -1)
    with pytest.raises(ValueError, match=r"blank.png: grid of 7 × 5 dots not found: 1 dots seen"):
        targets.detect(image, target, "blank.png")
