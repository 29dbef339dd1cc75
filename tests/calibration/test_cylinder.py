"""A sphere seen through a glycerine-filled glass cylinder maps back to a sphere.

The issue's case: 40 mm inner diameter, 2 mm wall, a sphere of radius 3 mm at 50 px/mm,
noise σ 3 grey levels; its image is an ellipse 1.4× wider than high.  From its rim points
(tests/calibration/rim.py) and the camera model with the cylinder, the sphere's radius is
recovered within 0.2 % and its centre within 5 µm (the depth along the view given, as
the top view measures it: one view hardly fixes it).  The issue's bounds, unchanged.
"""

import cv2
import numpy as np
import pytest

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.spheres import sphere_from_rim
from sedtrack.files.calibration import Medium
from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.scenes.optics import GlassCylinder, Optics
from sedtrack.scenes.render import Camera as Lens
from sedtrack.scenes.scene import CameraSpec, Noise
from sedtrack.scenes.traced import TracedCamera, TracedSphere
from tests.calibration.rim import rim_points

N_GLASS, N_LIQ = 1.52, 1.473
R_IN, WALL, A = 0.02, 2e-3, 3e-3
CENTRES = [(0.0, 0.0, 0.0), (1.5e-3, 2e-3, -0.8e-3), (-2.0e-3, -3e-3, 1.0e-3)]


@pytest.fixture(scope="module")
def setup():
    cyl = GlassCylinder((0.0, 0.0), R_IN, WALL, N_GLASS, N_LIQ)
    spec = CameraSpec(
        "side", (800, 600), 30.0, 50e3, effects=(cyl, Noise(3.0)), pinhole_distance_m=0.25
    )
    optics = Optics(spec)
    R = optics.basis.T
    medium = Medium("cylinder", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), WALL, R_IN, N_GLASS, N_LIQ)
    cam = Camera(
        "side",
        (800, 600),
        optics.K,
        optics.dist,
        cv2.Rodrigues(R)[0].ravel(),
        -R @ optics.centre,
        medium,
    )
    return spec, TracedCamera(optics, (600, 800)), cam


@pytest.mark.parametrize("centre", CENTRES)
def test_sphere_through_a_cylinder(setup, centre):
    spec, traced, cam = setup
    lens = Lens((600, 800), spec.effects, seed=CENTRES.index(centre), name="side")
    sphere = TracedSphere(traced, centre, A, CAMERA_BASES["side"], 200.0)
    image = lens.frame([[sphere]], 20.0)
    cols, rows = rim_points(image, 20.0, 200.0)
    assert cols.min() > 2 and cols.max() < 797 and rows.min() > 2 and rows.max() < 597
    stretch = np.ptp(cols) / np.ptp(rows)
    assert stretch > 1.3  # an ellipse, not a circle
    plane = ((0.0, centre[1], 0.0), (0.0, 1.0, 0.0))
    found = sphere_from_rim([(cam, cols, rows)], plane=plane)
    assert found.radius == pytest.approx(A, rel=2e-3)
    assert np.linalg.norm(found.centre - centre) < 5e-6
    # the fit's own 1σ accounts for what it misses (4σ)
    assert abs(found.radius - A) < 4 * found.radius_sigma


def test_calibration_through_the_cylinder(tmp_path):
    """A camera calibrated with its vessel view through the cylinder (16 views in air):
    its pixels land within 10 µm RMS of the true rays in the plane of the axis (3.4 µm
    measured at 5000 px/m, i.e. 0.017 px), as through the flat wall (test_folder.py)."""
    from sedtrack.calibration.folder import calibrate_folder
    from sedtrack.files.calibration import Target
    from sedtrack.scenes.optics import LensDistortion
    from sedtrack.scenes.scene import Blur
    from sedtrack.scenes.targets import CalibrationViews, WorldTarget, write_calibration_folder

    cyl = GlassCylinder((0.0, 0.0), R_IN, WALL, N_GLASS, N_LIQ)
    spec = CameraSpec(
        "side",
        (800, 600),
        30.0,
        5e3,
        effects=(LensDistortion(k1=-0.12), cyl, Blur(0.6), Noise(2.0)),
        pinhole_distance_m=0.2,
    )
    views = CalibrationViews(
        Target("chessboard", (9, 6), 2.5e-3),
        (WorldTarget("side", (-10e-3, 0.0, 6.25e-3)),),
        views=16,
    )
    folder = write_calibration_folder(views, {"side": spec}, tmp_path / "cyl", seed=2)
    _, done = calibrate_folder(folder)
    truth = Optics(spec)
    cols, rows = np.meshgrid(np.linspace(330, 470, 8), np.linspace(200, 400, 8))
    o, d = truth.rays(cols, rows)
    p = o + (-o[..., 1] / d[..., 1])[..., None] * d
    x, z = done["side"].camera.world(cols, rows)
    assert np.sqrt(np.mean((x - p[..., 0]) ** 2 + (z - p[..., 2]) ** 2)) < 10e-6
