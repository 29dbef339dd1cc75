"""Against the scenes helper's own folders: the reader agrees, the truth is recovered.

Uses ``sedtrack simulate`` (the renderer) to make an experiment folder, then tracks it
with ``sedtrack track``: an end-to-end check against frames drawn by other code than
tests/tracking/frames.py.  Tolerances are the issue's: centres and gap 0.05 px at the
noise-free sample (a lossless FFV1 video), rotation 0.5 degrees RMS.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

scene = pytest.importorskip("sedtrack.scenes.scene")
from sedtrack.cli import main  # noqa: E402
from sedtrack.files.columns import read_table  # noqa: E402
from sedtrack.files.experiment import read_experiment  # noqa: E402
from sedtrack.tracking.experiment import read_setup  # noqa: E402

SAMPLE = Path(__file__).resolve().parents[2] / "data_samples" / "pair_clean.toml"


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    assert SAMPLE.is_file(), f"{SAMPLE}: the committed scene is missing"
    folder = tmp_path_factory.mktemp("sim") / "pair_clean"
    assert main(["simulate", str(SAMPLE), "-o", str(folder)]) == 0
    return folder


def test_reader_agrees_with_read_experiment(simulated):
    full = read_experiment(simulated)
    mine = read_setup(simulated)
    assert mine.kind == full.kind
    for s in full.spheres:
        assert mine.radii_m[s.id] == s.radius_m
    for c in full.cameras:
        v = mine.cameras[c.name]
        assert v.file == simulated / c.file
        assert v.view.scale_px_per_m == tuple(c.scale_px_per_m)
        assert v.view.centre_m == tuple(c.centre_m)
        assert v.frame_rate_hz == c.frame_rate_hz and v.field_order == c.field_order


def test_tracking_recovers_the_truth(simulated):
    assert main(["track", str(simulated)]) == 0
    pair = read_table(simulated / "sedtrack" / "pair.csv")
    truth = read_table(simulated / "truth.csv").drop_duplicates("t")
    # Matroska stores times to the millisecond: match to the nearest truth instant
    m = pd.merge_asof(
        pair.sort_values("t"),
        truth.sort_values("t"),
        on="t",
        suffixes=("", "_true"),
        direction="nearest",
        tolerance=1e-3,
    )
    scale = read_setup(simulated).cameras["side"].view.scale_px_per_m[0]
    for c in ("x1", "z1", "x2", "z2", "gap"):
        err = (m[c] - m[c + "_true"]) * scale
        assert np.sqrt(np.nanmean(err**2)) <= 0.05, c
    for c in ("phi1", "phi2"):
        err = np.degrees(m[c] - m[c + "_true"])
        err -= np.nanmedian(err)  # our zero is the first frame's marker angle
        assert np.sqrt(np.nanmean(err**2)) <= 0.5, c
