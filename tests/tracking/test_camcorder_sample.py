"""data_samples/pair_camcorder, tracked whole: top-view identities and the time offset.

Seen from above the two equal spheres overlap for most of the run (the heavy one
rolls round the light one from nearly on top of it), one hiding much of the other;
the top camera starts 20 ms late (experiment.toml) and drops a frame, which its
container's constant-rate timestamps do not show.  The truth: truth.csv (positions at
every frame's instant) and truth_frames.csv (the instant of every frame in the file).
"""

import numpy as np
import pytest

from sedtrack.files.columns import read_table
from sedtrack.files.quality import Quality
from sedtrack.tracking.run import track_folder
from tests.tracking.sample_truth import SAMPLE, misnamed, top_truth, true_offset


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    assert (SAMPLE / "experiment.toml").exists(), f"{SAMPLE}: the committed sample is missing"
    out = tmp_path_factory.mktemp("camcorder_sample")
    summary = track_folder(SAMPLE, out, progress=False, force=True)
    tracks = read_table(out / SAMPLE.name / "tracks.csv")
    return summary, tracks


@pytest.mark.slow
def test_top_view_identities_follow_the_spheres(tracked):
    """Every located top-view disc is named the sphere it is nearer to, except rows
    flagged IDENTITY; a disc seen alone on a sphere while the other hides is the heavy one
    (the higher sphere, in front for a camera looking down)."""
    top = top_truth(tracked[1])
    top = top[np.isfinite(top.x_px) & ((top.quality & int(Quality.IDENTITY)) == 0)]
    assert len(top) > 300
    wrong = top[misnamed(top)]
    assert wrong.empty, wrong[["frame", "sphere", "x_px", "col1", "col2"]].to_string()
    near = (
        np.minimum(
            np.hypot(top.x_px - top.col1, top.y_px - top.row1),
            np.hypot(top.x_px - top.col2, top.y_px - top.row2),
        )
        < 1.0
    )
    alone = top[near].groupby("frame").filter(lambda g: len(g) == 1)
    # the back disc is located in all but a few frames: 349 of the 358 rows when this
    # test was written, 352 since the edge model fits the blur (issue 14), which leaves
    # 4 frames with a disc alone, where 5 or more were asked of the tracker before
    assert len(top) >= 349 and (alone.sphere == 1).all()


def test_time_offset_within_a_quarter_frame(tracked):
    """The offset the x coordinates give matches the true one to a quarter frame
    (:func:`sample_truth.true_offset`: one frame, from the dropped frame early on)."""
    summary, tracks = tracked
    true = true_offset(top_truth(tracks))
    assert true == pytest.approx(1 / 29.97, abs=1e-3)
    assert abs(summary["time_offset_fit_s"] - true) <= 0.25 / 29.97
