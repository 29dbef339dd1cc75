"""A pinhole camera images a sphere as the ellipse of projective geometry."""

import math

import numpy as np
import pytest

from sedtrack.files.experiment import read_experiment
from sedtrack.scenes.render import Disc, PinholeSphere, render_frame, scene_discs
from sedtrack.scenes.scene import scene_from_dict
from tests.scenes.conftest import make


def _moments(frame):
    rows, cols = np.indices(frame.shape)
    m = frame.sum()
    return m, (frame * cols).sum() / m, (frame * rows).sum() / m


def test_far_pinhole_is_orthographic():
    f = 1e7  # px: the camera is f/scale = 500 m away and sees no perspective
    x, y, a = 30.3, 29.6, 1e-3
    scale = 20 / a
    z = f / scale  # magnification f/Z = scale (px/m) at the sphere's depth
    # centre chosen so that it projects to (x, y): X·f/Z = x − cx
    sphere = PinholeSphere(
        ((x - 29.5) / scale, (y - 29.5) / scale, z), a, f, f, 29.5, 29.5, level=1.0
    )
    got = render_frame((60, 60), [sphere])
    exact = render_frame((60, 60), [Disc(x, y, 20.0, level=1.0)])
    area, cx, cy = _moments(got)
    # 256 rays in each rim pixel: the area is within ~1e-5 of exact, the centroid ~1e-4 px
    assert area == pytest.approx(exact.sum(), rel=1e-4)
    assert abs(cx - x) < 0.005 and abs(cy - y) < 0.005


@pytest.mark.parametrize("theta_deg", [0.0, 8.0, 20.0])
def test_off_axis_sphere_is_the_projective_ellipse(theta_deg):
    # A sphere of radius a at distance ρ, seen at θ from the optical axis, subtends
    # sin α = a/ρ; its image is an ellipse centred at f(tan(θ+α) + tan(θ−α))/2 from the
    # principal point along the radial direction, with semi-axes f(tan(θ+α) − tan(θ−α))/2
    # (radial) and f sin α/√(cos²θ − sin²α) (tangential).
    f, a, rho = 400.0, 0.01, 0.2
    th, al = math.radians(theta_deg), math.asin(a / rho)
    centre = (rho * math.sin(th), 0.0, rho * math.cos(th))
    sphere = PinholeSphere(centre, a, f, f, 100.0, 60.0, level=1.0)
    frame = render_frame((120, 400), [sphere])
    area, cx, cy = _moments(frame)
    major = f * (math.tan(th + al) - math.tan(th - al)) / 2
    minor = f * math.sin(al) / math.sqrt(math.cos(th) ** 2 - math.sin(al) ** 2)
    # 16 × 16 rays in each rim pixel: measured within 7e-5 of the area and 1e-3 px of the
    # centre for these ellipses; the bounds leave a factor of about 2 and 10
    assert area == pytest.approx(math.pi * major * minor, rel=1.5e-4)
    want = 100.0 + f * (math.tan(th + al) + math.tan(th - al)) / 2
    assert cx == pytest.approx(want, abs=0.01)
    assert cy == pytest.approx(60.0, abs=0.01)


def test_pinhole_scene_and_its_experiment_file(tmp_path):
    def frame(distance):
        doc = make()
        doc["heavy"]["markers"] = []  # so that only the rims' rendering differs
        if distance is not None:
            doc["cameras"]["side"]["pinhole_distance_m"] = distance
        scene = scene_from_dict(doc)
        spec = scene.camera("side")
        discs = scene_discs(scene, spec, scene.trajectory([0.0]), 0)
        assert all(isinstance(d, PinholeSphere if distance else Disc) for d in discs)
        return render_frame((64, 96), discs, 20.0)

    plain, far, near = frame(None), frame(500.0), frame(0.05)
    # 500 m away is orthographic to within the 16 × 16 ray sampling of the rim: at most
    # half a row of rays, 1/32 of the 210-level contrast, in one pixel, and nearly
    # nothing summed over the rim
    assert np.abs(far - plain).max() <= 210 / 32
    assert abs((far - plain).sum()) < 1e-4 * (plain - 20).sum()
    # 5 cm away the tangent cone is wider: the images are larger
    assert (near - 20).sum() > (plain - 20).sum() * (1 + 1e-3)

    from sedtrack.scenes.simulate import simulate

    doc = make(duration_s=0.05)
    doc["cameras"]["side"]["pinhole_distance_m"] = 0.05
    out = simulate(scene_from_dict(doc), tmp_path / "exp")
    assert read_experiment(out).camera("side").pinhole_distance_m == 0.05
    assert read_experiment(out).camera("top").pinhole_distance_m is None


def test_camera_inside_the_sphere_is_refused():
    with pytest.raises(ValueError, match="outside the sphere"):
        PinholeSphere((0.0, 0.0, 0.005), 0.01, 100.0, 100.0, 0.0, 0.0)
    doc = make()
    doc["cameras"]["side"]["pinhole_distance_m"] = -1.0
    with pytest.raises(ValueError, match="pinhole_distance_m = -1.0: must be > 0"):
        scene_from_dict(doc)
