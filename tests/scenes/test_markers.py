"""Markers turn with the sphere's rotation angle, in the sense docs/architecture.md defines."""

import math

import numpy as np
import pytest

from sedtrack.scenes.render import render_frame, scene_discs
from sedtrack.scenes.scene import scene_from_dict
from tests.scenes.conftest import A, make


def _scene(marker, azimuth_deg=0.0):
    doc = make()
    doc["heavy"]["markers"] = [marker]
    doc["heavy"]["grey"] = 200
    doc["motion"] = {
        "t_s": [0.0, 1.0],
        "azimuth_deg": azimuth_deg,
        "heavy_m": [[0.0, 0.0, 0.0]] * 2,
        "light_m": [[0.0, 0.0, -5 * A]] * 2,
        "phi1_deg": [0.0, 360.0],
    }
    doc["background"] = {"grey": 0}
    doc["cameras"]["side"] = {
        "resolution": [120, 120],
        "frame_rate_hz": 30.0,
        "scale_px_per_m": 40 / A,
        "centre_m": [0.0, 0.0, 0.0],
    }
    return scene_from_dict(doc)


def _marked_pixels(scene, phi_deg):
    spec = scene.camera("side")
    traj = scene.trajectory([phi_deg / 360.0])
    disc = scene_discs(scene, spec, traj, 0)[0]
    img = render_frame((120, 120), [disc], 0.0, oversample=4)
    rows, cols = np.indices(img.shape)
    inside = (cols - disc.x) ** 2 + (rows - disc.y) ** 2 < (0.9 * disc.rx) ** 2
    w = np.where(inside, 200.0 - img, 0.0)  # darkness of the paint
    return w, cols - disc.x, rows - disc.y


def _stripe_direction(w, dx, dy):
    """Angle (deg, screen counter-clockwise from up) of the principal axis of ``w``."""
    m = w.sum()
    cxx, cyy, cxy = (w * dx * dx).sum() / m, (w * dy * dy).sum() / m, (w * dx * dy).sum() / m
    vals, vecs = np.linalg.eigh([[cxx, cxy], [cxy, cyy]])
    vx, vy = vecs[:, 1]
    return math.degrees(math.atan2(-vx, -vy)) % 180.0


@pytest.mark.parametrize("phi", [0.0, 17.0, 45.0, 90.0, 133.0])
def test_stripe_turns_with_the_rotation_angle(phi):
    scene = _scene({"kind": "stripe", "angle_deg": 0.0, "width_deg": 10.0, "level": 0.2})
    got = _stripe_direction(*_marked_pixels(scene, phi))
    # Positive rotation is about n = e × z = −y, which points at the side camera, so a
    # stripe through "up" turns counter-clockwise on screen by φ.  The stripe's image is
    # symmetric about its axis, so second moments recover it up to the sampling of the
    # paint's edges (4×4 per pixel): 0.2° is ten times the scatter seen.
    diff = (got - phi + 90.0) % 180.0 - 90.0
    assert abs(diff) < 0.2


@pytest.mark.parametrize("phi", [0.0, 30.0, 200.0])
def test_dot_turns_with_the_rotation_angle(phi):
    scene = _scene(
        {"kind": "dot", "angle_deg": 20.0, "elevation_deg": 50.0, "radius_deg": 15.0, "level": 0.2}
    )
    w, dx, dy = _marked_pixels(scene, phi)
    m = w.sum()
    cx, cy = (w * dx).sum() / m, (w * dy).sum() / m
    got = math.degrees(math.atan2(-cx, -cy))
    # the cap's image is symmetric about the ray towards its centre's projection
    diff = (got - (20.0 + phi) + 180.0) % 360.0 - 180.0
    assert abs(diff) < 0.2
    # lifted 50° towards the camera: its centre projects to cos 50° of the radius
    assert math.hypot(cx, cy) == pytest.approx(40 * math.cos(math.radians(50)), rel=0.05)


def test_dot_behind_the_sphere_is_hidden():
    scene = _scene({"kind": "dot", "elevation_deg": -60.0, "radius_deg": 15.0})
    w, _, _ = _marked_pixels(scene, 0.0)
    assert w.max() < 1e-9


def test_markers_follow_the_plane_of_motion_azimuth():
    # With ψ = 90° the rotation axis n = (1, 0, 0) lies across the side view and the
    # stripe's great circle contains it.  At φ = 0 the circle is the x–z plane, i.e. the
    # rim (nothing painted inside 0.9 a); at φ = 90° it is the horizontal x–y plane,
    # seen edge-on as a horizontal band through the centre.
    scene = _scene(
        {"kind": "stripe", "angle_deg": 0.0, "width_deg": 10.0, "level": 0.2}, azimuth_deg=90.0
    )
    w, _, _ = _marked_pixels(scene, 0.0)
    assert w.max() < 1e-9
    w, dx, dy = _marked_pixels(scene, 90.0)
    assert abs((_stripe_direction(w, dx, dy) - 90.0 + 90.0) % 180.0 - 90.0) < 0.2
