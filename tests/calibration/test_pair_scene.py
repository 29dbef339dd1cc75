"""A pair of spheres seen by two real cameras, located with the calibration those cameras'
own rendered target views give (not the true one): the issue's acceptance scene.

Side camera: 800 × 600 px at 50 px/mm (focal length 5000 px, 0.1 m away), k1 = −0.1,
tilted 2°, through a 5 mm glass wall into glycerine; top camera: the same lens through
the glycerine's free surface, tilted 1° (both about their column axes; the scene is
placed where they then look).  Both blur 0.6 px, noise σ 2.  Spheres a = 3 mm, gaps
5–40 µm.  Each sphere is drawn in its own frame (separating touching images is the 2-D
fit's work, sedtrack.tracking), its rim points found (tests/calibration/rim.py) and the
two views' rim rays fitted with the known radius
(sedtrack.calibration.spheres.sphere_from_rim).  Compared: the ideal cameras (no
distortion, tilt or vessel, true parameters) and the same views calibrated without the
vessel (the uncorrected case, reported beside).  Each target in the vessel is seen in the
plane of the spheres and NEARER_M towards and away from its camera; the joint refinement
(sedtrack.calibration.world) fits the intrinsics and the pose to all the views.  Measured
numbers: docs/calibration.md, "Checked against".
"""

import shutil
from dataclasses import replace

import cv2
import numpy as np
import pytest

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.folder import calibrate_folder
from sedtrack.calibration.spheres import sphere_from_rim
from sedtrack.files.calibration import (
    Medium,
    Target,
    read_calibration_setup,
    write_calibration_setup,
)
from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.scenes.optics import FlatWall, FreeSurface, LensDistortion, Optics, Tilt
from sedtrack.scenes.render import Camera as Lens
from sedtrack.scenes.scene import Blur, CameraSpec, Noise
from sedtrack.scenes.targets import CalibrationViews, WorldTarget, write_calibration_folder
from sedtrack.scenes.traced import TracedCamera, TracedSphere
from tests.calibration.rim import rim_points

pytestmark = pytest.mark.slow

A = 3e-3
N_GLASS, N_LIQ = 1.52, 1.473
FRAMES = 12
#: Camera to the scene: a 5000 px focal length (18° across), where 16 views fix it to 0.1 %.
DISTANCE_M = 0.1
BG, LEVEL = 20.0, 200.0
#: The further views of each target in the vessel: moved this far towards the camera.
NEARER_M = (3e-3, -3e-3)


def cameras(real: bool):
    def spec(name, medium, tilt):
        fx = (LensDistortion(k1=-0.1), Tilt(tilt), medium) if real else ()
        return CameraSpec(
            name,
            (800, 600),
            30.0,
            50e3,
            effects=(*fx, Blur(0.6), Noise(2.0)),
            pinhole_distance_m=DISTANCE_M,
        )

    return {
        "side": spec("side", FlatWall(0.02, 5e-3, N_GLASS, N_LIQ), (2.0, 0.0, 0.0)),
        "top": spec("top", FreeSurface(0.03, N_LIQ), (1.0, 0.0, 0.0)),
    }


def true_camera(spec):
    o = Optics(spec)
    R = o.basis.T
    return Camera(spec.name, (800, 600), o.K, o.dist, cv2.Rodrigues(R)[0].ravel(), -R @ o.centre)


def aim(specs) -> np.ndarray:
    """Where both (tilted) cameras look: the side camera's principal ray at y = 0 fixes
    z, the top camera's at that height fixes y."""

    def ray(name):
        o = Optics(specs[name])
        return o.rays(np.array(o.K[0, 2]), np.array(o.K[1, 2]))

    o, d = ray("side")
    z = float(o[2] + (-o[1] / d[1]) * d[2])
    o, d = ray("top")
    y = float(o[1] + ((z - o[2]) / d[2]) * d[1])
    return np.array([0.0, y, z])


def pair_truth(centre):
    rng = np.random.default_rng(11)
    out = []
    for _ in range(FRAMES):
        th, el = rng.uniform(-0.5, 0.5), rng.uniform(-0.15, 0.15)
        n = np.array([np.cos(th) * np.cos(el), np.sin(el), np.sin(th) * np.cos(el)])
        gap = rng.uniform(5e-6, 40e-6)
        mid = centre + rng.uniform(-0.4e-3, 0.4e-3, 3)
        out.append((mid - (A + gap / 2) * n, mid + (A + gap / 2) * n, gap))
    return out


def locate(specs, located, truth):
    """(gaps, centres) found in every frame; the views drawn through ``specs``."""
    traced = {k: TracedCamera(Optics(s), (600, 800)) for k, s in specs.items()}
    gaps, centres = [], []
    for f, (c1, c2, _) in enumerate(truth):
        found = []
        for k, c in enumerate((c1, c2)):
            views = []
            for name, spec in specs.items():
                lens = Lens((600, 800), spec.effects, seed=100 * f + k, name=name)
                image = lens.frame(
                    [[TracedSphere(traced[name], tuple(c), A, CAMERA_BASES[name], LEVEL)]], BG
                )
                cols, rows = rim_points(image, BG, LEVEL)
                views.append((located[name], cols, rows))
            found.append(sphere_from_rim(views, radius_m=A))
        centres.append(found)
        gaps.append(np.linalg.norm(found[0].centre - found[1].centre) - 2 * A)
    return np.array(gaps), centres


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    real = cameras(True)
    p = aim(real)
    half = np.array([4e-3, 2.5e-3])  # the inner corners' half spans
    spec = CalibrationViews(
        Target("chessboard", (9, 6), 1e-3),
        (
            WorldTarget("side", (p[0] - half[0], p[1], p[2] + half[1]), nearer_m=NEARER_M),
            WorldTarget("top", (p[0] - half[0], p[1] + half[1], p[2]), nearer_m=NEARER_M),
        ),
        views=16,
    )
    folder = tmp_path_factory.mktemp("pair") / "calibration"
    write_calibration_folder(spec, real, folder, seed=3)
    _, done = calibrate_folder(folder)
    calibrated = {k: c.camera for k, c in done.items()}
    bare = folder.parent / "bare"
    shutil.copytree(folder, bare)
    setup = read_calibration_setup(bare)
    write_calibration_setup(
        bare, replace(setup, cameras=tuple(replace(c, medium=Medium()) for c in setup.cameras))
    )
    _, done_bare = calibrate_folder(bare)
    truth = pair_truth(p)
    ideal = cameras(False)
    return {
        "truth": truth,
        "calibrated": locate(real, calibrated, truth),
        "ideal_truth": pair_truth(aim(ideal)),
        "ideal": locate(
            ideal, {k: true_camera(s) for k, s in ideal.items()}, pair_truth(aim(ideal))
        ),
        "uncorrected": locate(real, {k: c.camera for k, c in done_bare.items()}, truth),
    }


def _errors(run, truth):
    gaps, centres = run
    true_gaps = np.array([g for *_, g in truth])
    d = np.array(
        [[f[k].centre - t[k] for k in (0, 1)] for f, t in zip(centres, truth, strict=True)]
    )
    return gaps - true_gaps, d.reshape(-1, 3)


def _rms(runs):
    truth = runs["truth"]
    gap_err, d = _errors(runs["calibrated"], truth)
    ideal_gap, ideal_d = _errors(runs["ideal"], runs["ideal_truth"])
    bare_gap, bare_d = _errors(runs["uncorrected"], truth)
    out = {
        k: float(np.sqrt(np.mean(v**2)))
        for k, v in (("gap", gap_err), ("gap_ideal", ideal_gap), ("gap_uncorrected", bare_gap))
    }
    out.update(
        {
            k: float(np.sqrt(np.mean(np.sum(v**2, axis=1))))
            for k, v in (("centre", d), ("centre_ideal", ideal_d), ("centre_uncorrected", bare_d))
        }
    )
    print(out)
    return out


def test_centres_within_5_um(runs):
    """3-D centres within 5 µm RMS of the truth; the uncorrected error is printed beside."""
    rms = _rms(runs)
    assert rms["centre"] < 5e-6
    assert rms["centre_uncorrected"] > 5 * rms["centre"]


def test_gap_within_the_ideal_cameras_plus_10_percent(runs):
    rms = _rms(runs)
    assert rms["gap"] <= 1.1 * rms["gap_ideal"]


@pytest.mark.xfail(
    strict=True,
    reason="the calibrated cameras carry an error their covariance does not (exact images "
    "of points at the pair's centre land 0.13-0.32 µm off in z, up to 7σ), so the 95 % "
    "ellipsoids hold 15 of the 24 centres (62.5 %).  Its source is the target corners' "
    "sub-pixel bias, which depends on where a corner falls in its pixel: up to 0.054 px "
    "for cornerSubPix on the renderer's images, of which the renderer's blur (cv2."
    "GaussianBlur after the pixels' areas, not a lens's blur before them) makes 0.021 px "
    "by itself (reports/accuracy/corner_bias.md); 1 mm squares at 50.0 px/mm give every "
    "corner of a view one phase, so the bias does not average (the side view 3 mm nearer: "
    "+0.041 px in rows over its 54 corners, without noise alike).  The optics models agree "
    "to 1e-12 px with the true parameters.  Not fixed: both the renderer's blur and the "
    "corner refinement",
)
def test_centres_inside_their_95_percent_ellipsoids(runs):
    truth = runs["truth"]
    _, centres = runs["calibrated"]
    inside = []
    for f, t in zip(centres, truth, strict=True):
        for k in (0, 1):
            e = f[k].centre - t[k]
            inside.append(e @ np.linalg.solve(f[k].covariance, e) <= 7.815)  # χ²(3), 95 %
    print("coverage", np.mean(inside))
    assert np.mean(inside) >= 0.9
