"""Only named effects act, each by its own formula and from its own random stream."""

import math

import cv2
import numpy as np
import pytest

from sedtrack.scenes.render import Camera, effect_streams, render_frame, scene_discs
from sedtrack.scenes.scene import Blur, Interlacing, Noise, Vignetting, scene_from_dict
from tests.scenes.conftest import make

ALL = [
    {"kind": "shading", "light": [0.3, -1.0, 1.0], "ambient": 0.3},
    {"kind": "noise", "sigma": 4.0},
    {"kind": "blur", "sigma_px": 1.2},
    {"kind": "vignetting", "strength": 0.4},
    {"kind": "interlacing"},
    {"kind": "pixel_aspect", "ratio": 0.9},
    {"kind": "gradient", "strength": 0.3, "angle_deg": 30.0},
    {"kind": "clutter", "spacing_px": 12.0, "width_px": 1.5, "grey": 90.0},
    {"kind": "highlight", "strength": 60.0},
    {"kind": "shake", "sigma_px": 2.0},
    {"kind": "cylinder", "magnification": 1.26},
]


def _side_frame(effects, k=3):
    doc = make()
    doc["cameras"]["side"]["effects"] = effects
    scene = scene_from_dict(doc)
    spec = scene.camera("side")
    times = spec.field_times(scene.duration_s)
    traj = scene.trajectory(times.ravel())
    cam = Camera(spec.resolution[::-1], spec.effects, scene.seed, "side")
    n = times.shape[1]
    fields = [scene_discs(scene, spec, traj, k * n + j) for j in range(n)]
    clean = [render_frame(spec.resolution[::-1], f, scene.background.grey) for f in fields]
    return cam.frame(fields, scene.background.grey), clean


def _q(img):
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def test_no_effect_named_is_the_exact_analytic_frame():
    frame, (clean,) = _side_frame([])
    assert np.array_equal(frame, _q(clean))  # not one grey level of noise, blur or shading


@pytest.mark.parametrize("k", range(len(ALL)))
def test_each_effect_in_the_full_list_leaves_a_trace(k):
    with_all, _ = _side_frame(ALL)
    without, _ = _side_frame(ALL[:k] + ALL[k + 1 :])
    assert not np.array_equal(with_all, without), ALL[k]["kind"]


def test_noise_alone_is_gaussian_from_its_own_stream():
    frame, (clean,) = _side_frame([{"kind": "noise", "sigma": 4.0}])
    resid = frame.astype(float) - clean
    # 6144 samples: the sample SD is within 4·σ/√(2n) ≈ 4.5% of σ; quantisation adds 1/12
    assert resid.std() == pytest.approx(math.sqrt(16 + 1 / 12), rel=0.05)
    assert abs(resid.mean()) < 4 * 4.0 / math.sqrt(resid.size)
    # the stream is the noise effect's own: adding another effect leaves it unchanged
    a = effect_streams(3, "side", [Noise(4.0)])["noise"].standard_normal(5)
    b = effect_streams(3, "side", [Blur(1.0), Noise(4.0), Vignetting(0.2)])["noise"]
    assert np.array_equal(a, b.standard_normal(5))
    c = effect_streams(3, "top", [Noise(4.0)])["noise"].standard_normal(5)
    assert not np.array_equal(a, c)  # each camera its own stream


def test_blur_alone_is_a_gaussian_blur():
    frame, (clean,) = _side_frame([{"kind": "blur", "sigma_px": 1.2}])
    want = cv2.GaussianBlur(clean, (0, 0), 1.2, borderType=cv2.BORDER_REPLICATE)
    assert np.array_equal(frame, _q(want))


def test_vignetting_alone_darkens_the_corners_only_by_its_law():
    frame, (clean,) = _side_frame([{"kind": "vignetting", "strength": 0.4}])
    rows, cols = clean.shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    rho2 = (xx - (cols - 1) / 2) ** 2 + (yy - (rows - 1) / 2) ** 2
    assert np.array_equal(frame, _q(clean * (1 - 0.4 * rho2 / rho2.max())))


def test_interlacing_alone_takes_rows_from_two_instants():
    frame, (f0, f1) = _side_frame([{"kind": "interlacing", "field_order": "top"}])
    assert np.array_equal(frame[0::2], _q(f0)[0::2])
    assert np.array_equal(frame[1::2], _q(f1)[1::2])
    assert not np.array_equal(_q(f0), _q(f1))  # the spheres moved between the fields


def test_shading_alone_changes_only_the_spheres():
    frame, _ = _side_frame([{"kind": "shading"}])
    plain, _ = _side_frame([])
    outside = plain == 20  # background pixels of the unshaded frame
    assert np.array_equal(frame[outside], plain[outside])
    assert (frame != plain).sum() > 100


def test_pixel_aspect_alone_squeezes_columns():
    doc = make()
    doc["cameras"]["side"]["effects"] = [{"kind": "pixel_aspect", "ratio": 0.8}]
    scene = scene_from_dict(doc)
    spec = scene.camera("side")
    disc = scene_discs(scene, spec, scene.trajectory([0.0]), 0)[0]
    assert disc.rx == pytest.approx(0.8 * disc.ry)
    plain = scene_from_dict(make())
    ref = scene_discs(plain, plain.camera("side"), plain.trajectory([0.0]), 0)[0]
    assert disc.ry == pytest.approx(ref.ry)
    w = spec.resolution[0]
    assert disc.x - (w - 1) / 2 == pytest.approx(0.8 * (ref.x - (w - 1) / 2))


def test_effect_named_twice_is_refused():
    with pytest.raises(ValueError, match=r"\['noise'\] named more than once"):
        _side_frame([{"kind": "noise"}, {"kind": "noise", "sigma": 1.0}])


def test_interlacing_field_order_is_validated():
    with pytest.raises(ValueError, match="field_order = 'left'"):
        Interlacing("left")


def test_gradient_alone_brightens_along_its_direction_by_its_law():
    frame, (clean,) = _side_frame([{"kind": "gradient", "strength": 0.3, "angle_deg": 0.0}])
    cols = clean.shape[1]
    u = (np.arange(cols) - (cols - 1) / 2) / ((cols - 1) / 2)  # -1 to 1, left to right
    assert np.array_equal(frame, _q(clean * (1 + 0.3 * u)[None, :].astype(np.float32)))


def test_clutter_alone_draws_marks_with_exact_row_coverage():
    frame, (clean,) = _side_frame(
        [
            {
                "kind": "clutter",
                "spacing_px": 20.0,
                "width_px": 1.5,
                "grey": 90.0,
                "first_px": 3.2,
                "length": 0.5,
            }
        ]
    )
    cols = clean.shape[1]
    half = int(0.5 * cols)
    # rows 3, 4 and 5 span [2.5, 3.5], [3.5, 4.5] and [4.5, 5.5]: the mark [3.2, 4.7]
    # covers 0.3, 1 and 0.2 of them
    for row, cover in ((3, 0.3), (4, 1.0), (5, 0.2), (6, 0.0)):
        want = clean[row, : half - 1] * (1 - cover) + 90.0 * cover
        assert np.array_equal(frame[row, : half - 1], _q(want)), row
    assert np.array_equal(frame[:, half + 1 :], _q(clean[:, half + 1 :]))  # beyond its length


def test_highlight_alone_brightens_each_sphere_up_and_left():
    frame, (clean,) = _side_frame([{"kind": "highlight", "strength": 60.0, "size": 0.12}])
    diff = frame.astype(float) - _q(clean)
    assert diff.min() >= 0 and diff.max() > 20  # added light only
    doc = make()
    scene = scene_from_dict(doc)
    spec = scene.camera("side")
    times = spec.field_times(scene.duration_s)
    traj = scene.trajectory(times.ravel())
    yy, xx = np.mgrid[: diff.shape[0], : diff.shape[1]]
    for d in scene_discs(scene, spec, traj, 3 * times.shape[1]):
        near = np.where(np.hypot(xx - d.x, yy - d.y) < d.rx, diff, -1.0)
        iy, ix = np.unravel_index(np.argmax(near), near.shape)
        # the brightest change is 0.4 radii from the centre, towards the upper left
        # (within 1.5 px: the spot's peak on the pixel grid, and the clip at 255)
        assert ix < d.x and iy < d.y
        assert np.hypot(ix - d.x, iy - d.y) == pytest.approx(0.4 * d.rx, abs=1.5)


def test_shake_alone_moves_the_whole_image_by_the_recorded_shift():
    doc = make()
    doc["cameras"]["side"]["effects"] = [{"kind": "shake", "sigma_px": 2.0}]
    scene = scene_from_dict(doc)
    spec = scene.camera("side")
    times = spec.field_times(scene.duration_s)
    traj = scene.trajectory(times.ravel())
    cam = Camera(spec.resolution[::-1], spec.effects, scene.seed, "side")
    shape = spec.resolution[::-1]
    for k in range(3):
        discs = scene_discs(scene, spec, traj, k)
        frame = cam.frame([discs], scene.background.grey)
        clean = render_frame(shape, discs, scene.background.grey).astype(np.float32)
        dx, dy = cam.shifts[k]
        m = np.float32([[1, 0, dx], [0, 1, dy]])
        want = cv2.warpAffine(
            clean, m, shape[::-1], flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )
        assert np.array_equal(frame, _q(want))
    steps = np.diff(np.asarray([(0.0, 0.0), *cam.shifts]), axis=0)
    assert np.abs(steps).max() > 0.1  # it moved, by a walk of 2-px steps
    assert np.abs(steps).max() < 8.0


def test_cylinder_magnifies_across_its_axis_only():
    doc = make()
    scene = scene_from_dict(doc)
    doc["cameras"]["side"]["effects"] = [{"kind": "cylinder", "magnification": 1.26}]
    through = scene_from_dict(doc)
    spec, spec_c = scene.camera("side"), through.camera("side")
    traj = scene.trajectory(spec.field_times(scene.duration_s).ravel())
    axis = (spec.resolution[0] - 1) / 2
    plain, magnified = scene_discs(scene, spec, traj, 3), scene_discs(through, spec_c, traj, 3)
    for a, b in zip(plain, magnified, strict=True):
        assert b.rx == pytest.approx(1.26 * a.rx) and b.ry == pytest.approx(a.ry)
        assert b.x - axis == pytest.approx(1.26 * (a.x - axis)) and b.y == pytest.approx(a.y)


def test_lossy_codec_at_a_lower_bit_rate_writes_less(tmp_path):
    from sedtrack.scenes.simulate import _Sink

    rng = np.random.default_rng(0)
    frames = [
        np.clip(100 + rng.normal(0, 8, (96, 128)), 0, 255).astype(np.uint8) for _ in range(20)
    ]
    sizes = {}
    for kbps in (100.0, 2000.0):
        sink = _Sink(tmp_path / f"v{kbps:.0f}.mp4", "mp4v", 30.0, (128, 96), kbps)
        for f in frames:
            sink.write(f)
        sink.close()
        sizes[kbps] = (tmp_path / f"v{kbps:.0f}.mp4").stat().st_size
    assert sizes[100.0] < 0.5 * sizes[2000.0], sizes
