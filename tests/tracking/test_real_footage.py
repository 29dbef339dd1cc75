"""``sedtrack track`` on recorded footage: the public clips of ``../shared/real-video/``.

Each clip is one ball seen by one camera (kind ``single``, nothing known of its size,
the fluid or the scale); its README gives reference centres from an independent method
(whose own error is a few tenths of a pixel).  Scored on the frames with a reference
only (issue 14): the ball within 1 px of it in at least 95 % of them, the
area-equivalent radius steady within 0.3 px (standard deviation over the usable rows
of those frames), no usable row where the README says the ball is not in view.  The
clips stay outside the repository: the tests skip, saying where they looked, when the
folder is absent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.tracking.outcome import usable

REAL = Path(__file__).resolve().parents[3] / "shared" / "real-video"
if not REAL.is_dir():  # a worktree beside the main checkout: ../shared from /work
    REAL = Path("/work/shared/real-video")

#: clip -> (file, extra camera keys of experiment.toml).  The cylinder's README says
#: the liquid-filled cylinder magnifies the ball 1.26 times across its axis.
CLIPS = {
    "glycerine_cylinder": ("glycerine_cylinder.avi", "image_aspect = 1.26\n"),
    "water_tank_handheld": ("water_tank_handheld.mp4", ""),
}

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", params=sorted(CLIPS))
def clip(request, tmp_path_factory):
    name = request.param
    file, extra = CLIPS[name]
    if not (REAL / file).is_file():
        pytest.skip(f"{REAL / file} absent: the recorded clips are not on this machine")
    folder = tmp_path_factory.mktemp(name) / name
    folder.mkdir()
    (folder / ("side" + Path(file).suffix)).symlink_to(REAL / file)
    (folder / "experiment.toml").write_text(
        f'schema_version = 1\nkind = "single"\n[cameras.side]\nfile = "side{Path(file).suffix}"\n'
        + extra
    )
    code = main(["track", str(folder), "--allow-outside"])  # the clip is linked in
    tracks = pd.read_csv(folder / "sedtrack" / "tracks.csv") if code == 0 else None
    ref = pd.read_csv(REAL / f"{name}_reference.csv")
    return name, code, tracks, ref


def _scored(tracks, ref):
    m = ref.merge(tracks, on="frame", how="left", suffixes=("_ref", ""))
    m = m[np.isfinite(m.x_px_ref)]
    ok = usable(m.fillna({"quality": 1}).astype({"quality": "int64"}))
    return m, ok


def test_the_ball_is_within_one_pixel_of_the_reference(clip):
    name, code, tracks, ref = clip
    assert code == 0, f"{name}: sedtrack track failed"
    m, ok = _scored(tracks, ref)
    d = np.hypot(m.x_px - m.x_px_ref, m.y_px - m.y_px_ref)
    within = float(((d <= 1.0) & ok).mean())
    message = f"{name}: {within:.1%} of {len(m)} referenced frames within 1 px"
    assert within >= 0.95, message


def test_the_radius_is_steady(clip):
    name, code, tracks, ref = clip
    assert code == 0, f"{name}: sedtrack track failed"
    m, ok = _scored(tracks, ref)
    r = m.r_px[ok]
    assert len(r) > 10 and float(r.std()) <= 0.3, f"{name}: radius SD {r.std():.3f} px"


def test_no_usable_row_before_the_ball_is_in_view(clip):
    """The tank's README: the bead comes into view at about frame 21 (in the air)."""
    name, code, tracks, ref = clip
    if name != "water_tank_handheld":
        pytest.skip(f"{name}: the ball is in view in every frame")
    assert code == 0
    early = tracks[tracks.frame < 19]
    assert not usable(early).any(), early[usable(early)][["frame", "x_px", "y_px", "r_px"]]


def test_where_the_reference_differs_the_track_stays_on_the_trajectory(clip):
    """The cylinder's camera stands still and the ball falls steadily, so each frame's
    centre is predicted by its neighbours (a quadratic in the frame number fitted to
    the 6 frames either side): an independent check of the frames where we and the
    reference differ by more than 1 px.  In 8 of its frames a graduation line crosses
    the ball; there the reference's radius drops to 2.4-3.4 px (4.4 elsewhere) and its
    centre leaves the trajectory by 1.2-1.7 px along the fall, while ours stays within
    0.25 px of it (measured; the frames' typical residual is 0.15 px for ours, 0.26 for
    the reference).  Held to 0.5 px; the reference, to be off there, by more than 1."""
    name, code, tracks, ref = clip
    if name != "glycerine_cylinder":
        pytest.skip(f"{name}: a handheld camera: the image trajectory is not smooth")
    assert code == 0
    m, ok = _scored(tracks, ref)
    m = m[ok].set_index("frame")
    d = np.hypot(m.x_px - m.x_px_ref, m.y_px - m.y_px_ref)
    far = d.index[d > 1.0]
    assert len(far) <= 8, list(far)

    def off(frame, x, y):
        near = m[(abs(m.index - frame) <= 6) & ~m.index.isin(far)]
        px, py = (np.polyfit(near.index, near[c], 2) for c in (x, y))
        return np.hypot(
            m.at[frame, x] - np.polyval(px, frame), m.at[frame, y] - np.polyval(py, frame)
        )

    for f in far:
        assert off(f, "x_px", "y_px") <= 0.5, (f, off(f, "x_px", "y_px"))
        assert off(f, "x_px_ref", "y_px_ref") > 1.0, (f, off(f, "x_px_ref", "y_px_ref"))
