"""Refraction through the vessel against closed forms, and against the renderer's own code.

sedtrack.calibration.media and sedtrack.scenes.optics trace the same interfaces with
separate code (an import contract keeps them apart), so their agreement checks both;
Snell's law in angles (flat wall) and the paraxial ray-transfer matrices of two coaxial
cylindrical surfaces (the vessel) check them against neither.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from sedtrack.calibration import media
from sedtrack.calibration.camera import Camera
from sedtrack.files.calibration import Medium
from sedtrack.scenes.optics import FlatWall, GlassCylinder, Optics
from sedtrack.scenes.scene import CameraSpec

N_GLASS, N_LIQ = 1.52, 1.473  # glass, glycerine
D_CAM = 0.25  # camera to centre_m (m)


def side_camera(*effects, scale=50e3):
    return CameraSpec(
        "side", (640, 480), 30.0, scale, effects=tuple(effects), pinhole_distance_m=D_CAM
    )


def camera_model(optics: Optics, medium: Medium) -> Camera:
    """sedtrack.calibration's camera with the renderer's true parameters."""
    import cv2

    R = optics.basis.T
    return Camera(
        "side",
        (640, 480),
        optics.K,
        optics.dist,
        cv2.Rodrigues(R)[0].ravel(),
        -R @ optics.centre,
        medium,
    )


def test_flat_wall_is_snells_law_in_angles():
    """A ray at θ in air: sin θ = n_g sin θ_g = n_l sin θ_l, and it is displaced by
    t (tan θ − tan θ_g) through glass of thickness t (closed form)."""
    wall = Medium("flat", (0.0, -0.02, 0.0), (0.0, 1.0, 0.0), 5e-3, None, N_GLASS, N_LIQ)
    geom = media.Geometry.of(wall)
    theta = np.radians(np.array([0.0, 5.0, 20.0, 40.0, 60.0]))
    d = np.stack([np.sin(theta), np.cos(theta), np.zeros_like(theta)], -1)
    o = np.tile([0.0, -0.1, 0.0], (len(theta), 1))
    out_o, out_d = media.trace(geom, o, d, o[0])
    theta_l = np.arcsin(np.sin(theta) / N_LIQ)
    np.testing.assert_allclose(out_d[:, 0], np.sin(theta_l), atol=1e-14)
    theta_g = np.arcsin(np.sin(theta) / N_GLASS)
    x_exit = 0.08 * np.tan(theta) + 5e-3 * np.tan(theta_g)
    np.testing.assert_allclose(out_o[:, 0], x_exit, atol=1e-15)
    np.testing.assert_allclose(out_o[:, 1], -0.015, atol=1e-15)


def test_flat_projection_solves_snell_and_matches_the_renderer():
    """Camera.project through a wall: the pixel whose ray (renderer's code) passes the point,
    and the lateral offset of the path solves Σ h_k tan θ_k = ρ (brentq, independent)."""
    wall = FlatWall(0.02, 5e-3, N_GLASS, N_LIQ)
    optics = Optics(side_camera(wall))
    medium = Medium("flat", (0.0, -0.025, 0.0), (0.0, 1.0, 0.0), 5e-3, None, N_GLASS, N_LIQ)
    cam = camera_model(optics, medium)
    rng = np.random.default_rng(2)
    pts = np.column_stack(
        [rng.uniform(-4e-3, 4e-3, 20), rng.uniform(-0.015, 0.01, 20), rng.uniform(-3e-3, 3e-3, 20)]
    )
    col, row = cam.project(pts)
    o, d = optics.rays(col, row)
    miss = np.linalg.norm(np.cross(pts - o, d), axis=-1)
    assert miss.max() < 1e-12  # m
    h_air = D_CAM - 0.025

    def lateral(s, p):  # the path's lateral offset at the point's depth, minus the point's
        layers = ((h_air, 1.0), (5e-3, N_GLASS), (p[1] + 0.02, N_LIQ))
        return sum(h * (s / n) / math.sqrt(1 - (s / n) ** 2) for h, n in layers) - math.hypot(
            p[0], p[2]
        )

    s_air = [brentq(lateral, 0.0, 0.999, args=(p,), xtol=1e-15) for p in pts]
    # the air ray's angle θ gives the pixel's distance f tan θ from the principal point
    r_img = np.hypot(col - optics.K[0, 2], row - optics.K[1, 2])
    r_ref = optics.K[0, 0] * np.tan(np.arcsin(s_air))
    np.testing.assert_allclose(r_img, r_ref, atol=1e-8)  # px


def test_flat_projection_and_rays_are_inverse():
    medium = Medium("flat", (0.0, -0.025, 0.0), (0.0, 1.0, 0.0), 5e-3, None, N_GLASS, N_LIQ)
    optics = Optics(side_camera())
    cam = camera_model(optics, medium)
    cols, rows = np.meshgrid(np.linspace(5, 630, 7), np.linspace(5, 470, 5))
    o, d = cam.rays(cols, rows)
    pts = o + 0.02 * d
    c, r = cam.project(pts)
    np.testing.assert_allclose(c, cols, atol=1e-9)
    np.testing.assert_allclose(r, rows, atol=1e-9)


def _cylinder_paraxial(r_in, wall, n_g, n_l, dist):
    """Horizontal and vertical magnification (image size in air of a small offset at the
    axis, as angle at the camera per metre) by paraxial ray-transfer matrices: state
    (y, n u); refraction at a surface of radius r: P = (n2 − n1)/r; transfer t in index n:
    y += (t/n) (n u).  Horizontal: two convex surfaces (radii r_in + wall, r_in);
    vertical: the same layers flat (P = 0)."""

    def through(power):
        def transfer(t, n):
            return np.array([[1.0, t / n], [0.0, 1.0]])

        def refraction(p):
            return np.array([[1.0, 0.0], [-p, 1.0]])

        r_out = r_in + wall
        # from the axis towards the camera: liquid r_in, surface r_in (liquid→glass,
        # concave seen from inside: the ray goes from n_l into n_g at a surface whose
        # centre lies behind it), glass, outer surface, air to the camera
        m = (
            transfer(dist - r_out, 1.0)
            @ refraction(power * (1.0 - n_g) / -r_out)
            @ transfer(wall, n_g)
            @ refraction(power * (n_g - n_l) / -r_in)
            @ transfer(r_in, n_l)
        )
        # a ray from height y0 at the axis that reaches the camera (y = 0):
        # y_cam = m00 y0 + m01 (n u0) = 0 → n u0 = −m00 y0 / m01; its angle in air there
        y0 = 1.0
        nu0 = -m[0, 0] * y0 / m[0, 1]
        return abs(m[1, 0] * y0 + m[1, 1] * nu0)  # n_air u at the camera, per metre

    return through(1.0), through(0.0)


def test_cylinder_magnification_is_the_paraxial_one():
    """A sphere's image through a glycerine-filled glass cylinder (40 mm inner diameter,
    2 mm wall) is stretched across the axis; the traced small-offset magnifications agree
    with the paraxial matrices to 1e-5 (offsets of 1 µm: the next order is (δ/R)²)."""
    r_in, wall = 0.02, 2e-3
    cyl = GlassCylinder((0.0, 0.0), r_in, wall, N_GLASS, N_LIQ)
    optics = Optics(side_camera(cyl))
    medium = Medium("cylinder", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), wall, r_in, N_GLASS, N_LIQ)
    cam = camera_model(optics, medium)
    f = optics.K[0, 0]
    h = 1e-6
    c0, r0 = cam.project(np.zeros(3))
    cx, _ = cam.project(np.array([h, 0.0, 0.0]))
    _, rz = cam.project(np.array([0.0, 0.0, h]))
    horizontal, vertical = abs(cx - c0) / h / f, abs(rz - r0) / h / f
    ref_h, ref_v = _cylinder_paraxial(r_in, wall, N_GLASS, N_LIQ, D_CAM)
    assert horizontal == pytest.approx(ref_h, rel=1e-5)
    assert vertical == pytest.approx(ref_v, rel=1e-5)
    # the renderer's code sees the same: the ray of that pixel passes the offset point
    o, d = optics.rays(cx, r0)
    assert np.linalg.norm(np.cross(np.array([h, 0, 0]) - o, d)) < 1e-12
    assert horizontal / vertical > 1.2  # the stretch the recorded clip shows (1.26×)


def test_media_and_renderer_trace_alike():
    cyl = GlassCylinder((0.001, -0.002), 0.02, 2e-3, N_GLASS, N_LIQ)
    optics = Optics(side_camera(cyl))
    medium = Medium("cylinder", (0.001, -0.002, 0.0), (0.0, 0.0, 1.0), 2e-3, 0.02, N_GLASS, N_LIQ)
    cam = camera_model(optics, medium)
    cols, rows = np.meshgrid(np.linspace(0, 639, 9), np.linspace(0, 479, 7))
    o1, d1 = optics.rays(cols, rows)
    o2, d2 = cam.rays(cols, rows)
    np.testing.assert_allclose(o2, o1, atol=1e-14)
    np.testing.assert_allclose(d2, d1, atol=1e-13)
