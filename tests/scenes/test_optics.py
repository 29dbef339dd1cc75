"""The renderer's optics effects: traced only when named, and the tracer agrees with the
closed-form pinhole image where both apply."""

import copy

import numpy as np

from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.scenes.optics import LensDistortion, Optics, named
from sedtrack.scenes.render import PinholeSphere, render_frame, scene_discs
from sedtrack.scenes.scene import CameraSpec, scene_from_dict
from sedtrack.scenes.traced import TracedCamera, TracedSphere
from tests.scenes.conftest import BASE


def test_an_undistorted_traced_sphere_is_the_pinhole_one():
    """A lens_distortion of zeros traces the same pinhole.  PinholeSphere samples a crossed
    pixel with a 16 × 16 grid of rays, whose coverage errs by up to ~1/32 where the rim
    runs along the grid, so pixels are compared to 0.03 of the level; the centroid, where
    those errors cancel, to 0.002 px; the total to the tracer's own bias (its rim lies up
    to 1/(8 r) px inside, sedtrack/scenes/traced.py: an area 1/(4 r²) smaller)."""
    spec = CameraSpec(
        "side", (160, 120), 30.0, 3e4, effects=(LensDistortion(),), pinhole_distance_m=0.1
    )
    assert named(spec)
    optics = Optics(spec)
    centre = np.array([0.3e-3, 0.2e-3, -0.4e-3])
    traced = TracedSphere(
        TracedCamera(optics, (120, 160)), tuple(centre), 1e-3, CAMERA_BASES["side"], 200.0
    )
    q = spec.camera_frame(centre)
    f = optics.K[0, 0]
    pinhole = PinholeSphere(tuple(map(float, q)), 1e-3, f, f, 79.5, 59.5, 200.0, float(q[2]))
    a = render_frame((120, 160), [traced], 0.0)
    b = render_frame((120, 160), [pinhole], 0.0)
    assert np.abs(a - b).max() < 0.03 * 200
    r_px = f * 1e-3 / q[2]
    assert 0 <= b.sum() - a.sum() < 1 / (4 * r_px**2) * b.sum()
    rows, cols = np.mgrid[0:120, 0:160]
    for img in (a, b):
        assert img.sum() > 0
    ca = np.array([(a * cols).sum(), (a * rows).sum()]) / a.sum()
    cb = np.array([(b * cols).sum(), (b * rows).sum()]) / b.sum()
    assert np.abs(ca - cb).max() < 0.002


def test_scenes_without_optics_are_not_traced():
    scene = scene_from_dict(copy.deepcopy(BASE))
    for cam in scene.cameras:
        assert not named(cam)
    traj = scene.trajectory(np.array([0.0]))
    assert not any(
        type(d).__name__ == "TracedSphere" for d in scene_discs(scene, scene.cameras[0], traj, 0)
    )
