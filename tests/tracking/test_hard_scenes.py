"""Hard scenes from the renderer's effects of recorded footage (issue 14): uneven
backlight, graduation marks in front of the sphere, a specular highlight, blur and
noise, each named in the scene (sedtrack.scenes.render), tracked as a lab's clip is
(the survey, then the tracking, no radius hint) and scored as the shared clips are
(tests/tracking/test_real_footage.py: within 1 px of the truth in >= 95 % of the
frames, radius SD <= 0.3 px)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sedtrack.scenes.render import Camera, Disc
from sedtrack.scenes.scene import Blur, Clutter, Gradient, Highlight, Noise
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
}


def _clip(path, level, background, effects, radius=8.0, n=80):
    cam = Camera(SHAPE, effects, seed=2, name="side")
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 30.0, SHAPE[::-1], False)
    truth = []
    for i in range(n):
        x, y = 70.0 + 0.6 * i + 0.31, 20.0 + 2.5 * i + 0.17  # falls through the marks
        vw.write(cam.frame([[Disc(x, y, radius, None, level)]], background))
        truth.append((x, y))
    vw.release()
    return np.array(truth)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENES))
def test_hard_scene_is_tracked_as_the_clips_must_be(tmp_path, name):
    level, background, effects = SCENES[name]
    path = tmp_path / "side.avi"
    truth = _clip(path, level, background, effects)
    found = survey(path, 1, None)
    assert found.background.per_pixel, found.notes
    tracks = track_view(
        read_frames(path), ViewSettings(radius_px=None, n=1, marker=None), "side", found.background
    )
    ok = tracks.quality.to_numpy() & 1 == 0
    d = np.hypot(tracks.x_px - truth[:, 0], tracks.y_px - truth[:, 1]).to_numpy()
    within = float(((d <= 1.0) & ok).mean())
    assert within >= 0.95, (within, np.round(d, 2).tolist())
    assert float(tracks.r_px[ok].std()) <= 0.3
