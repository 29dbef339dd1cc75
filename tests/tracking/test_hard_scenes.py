"""Hard scenes from the renderer's effects of recorded footage (issue 14): uneven
backlight, graduation marks in front of the sphere, a specular highlight, blur and
noise, each named in the scene (sedtrack.scenes.render), tracked as a lab's clip is
(the survey, then the tracking, no radius hint; a camera that shakes, registered) and
scored as the shared clips are
(tests/tracking/test_real_footage.py: within 1 px of the truth in >= 95 % of the
frames, radius SD <= 0.3 px)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sedtrack.scenes.render import Camera, Disc
from sedtrack.scenes.scene import Blur, Clutter, Cylinder, Gradient, Highlight, Noise, Shake
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.survey import survey
from sedtrack.tracking.video import read_frames

SHAPE = (240, 200)  # rows, columns

#: name -> (sphere grey, background grey, effects)
SCENES = {
    "dark ball, marks, uneven light": (
        40.0,
        170.0,
        (Gradient(0.3, 20.0), Clutter(30.0, 1.5, 90.0, 12.0, 0.8), Blur(1.0), Noise(3.0)),
    ),
    "bright ball with a highlight on a gradient": (
        150.0,
        60.0,
        (Gradient(0.3, 90.0), Highlight(80.0, 0.12, 0.4), Blur(0.7), Noise(3.0)),
    ),
    "handheld: shake over marks and a gradient": (
        40.0,
        170.0,
        (Gradient(0.3, 20.0), Clutter(17.0, 2.0, 90.0, 5.0, 0.45), Shake(1.5, 0.05), Noise(3.0)),
    ),
    "through a cylinder, 1.26 times wider": (
        40.0,
        170.0,
        (Cylinder(1.26, 99.5), Blur(0.8), Noise(3.0)),
    ),
}
#: In the handheld scene the survey's registration is measured and rejected (phase
#: correlation there returns shifts of up to 115 px for a walk of about 5 px: the
#: periodic marks and the falling ball mislead it), so the clip is tracked against an
#: unregistered background whose noise is large where the marks move: 98.8 % within
#: 1 px, RMS 0.033 px (measured).  Registration itself is tested on the handheld clip
#: of tests/tracking/test_real_footage.py.
#: Scenes whose background is one level.
FLAT = {"through a cylinder, 1.26 times wider"}
#: The image aspect each scene's experiment.toml would give (image_aspect).
ASPECT = {"through a cylinder, 1.26 times wider": 1.26}


def _clip(path, level, background, effects, radius=8.0, n=80):
    """Write the clip; its true centres in the image (pixels, the shake included)."""
    cam = Camera(SHAPE, effects, seed=2, name="side")
    m = next((e.magnification for e in effects if isinstance(e, Cylinder)), 1.0)
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 30.0, SHAPE[::-1], False)
    truth = []
    for i in range(n):
        x, y = 100.0 + 0.6 * i + 0.31, 20.0 + 2.5 * i + 0.17  # falls through the marks
        x = 99.5 + m * (x - 99.5)  # Cylinder is applied by scene_discs; here by hand
        vw.write(cam.frame([[Disc(x, y, radius * m, radius, level)]], background))
        dx, dy = cam.shifts[-1] if cam.shifts else (0.0, 0.0)
        truth.append((x + dx, y + dy))
    vw.release()
    return np.array(truth)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENES))
def test_hard_scene_is_tracked_as_the_clips_must_be(tmp_path, name):
    level, background, effects = SCENES[name]
    path = tmp_path / "side.avi"
    truth = _clip(path, level, background, effects)
    aspect = ASPECT.get(name, 1.0)
    found = survey(path, 1, None, aspect=aspect)
    # a flat background is one level (the survey reads the first frame only)
    assert found.background.per_pixel == (name not in FLAT), found.notes
    settings = ViewSettings(radius_px=None, n=1, marker=None, pixel_height=aspect)
    tracks = track_view(read_frames(path), settings, "side", found.background)
    ok = tracks.quality.to_numpy() & 1 == 0
    d = np.hypot(tracks.x_px - truth[:, 0], tracks.y_px - truth[:, 1]).to_numpy()
    within = float(((d <= 1.0) & ok).mean())
    assert within >= 0.95, (within, np.round(d, 2).tolist())
    assert float(tracks.r_px[ok].std()) <= 0.3
