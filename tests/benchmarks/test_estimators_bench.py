"""Speed of the estimators (pytest-benchmark; ``make bench``).

The same measurements, as ratios to eq. (3.1) in the same run, are written to
``reports/accuracy/estimators.md`` by ``python -m sedtrack.estimators.study``.
"""

import numpy as np
import pytest

from sedtrack.estimators import falls, fits, study, tracks


@pytest.fixture(scope="module")
def track():
    rng = np.random.default_rng(5)
    law = falls.plane_brenner()
    return study._plane_track(10e-6 / study.RADIUS_M, law, study.FPS, 0.05 * study.PX_M, rng)


def test_bench_paper_31(benchmark, track):
    t, z = track
    benchmark(tracks.roughness_from_track, t, z, study.RADIUS_M, 10.0, 1 / study.FPS)


@pytest.mark.parametrize("law", ["lubrication", "brenner"])
def test_bench_whole_track_fit(benchmark, track, law):
    t, z = track
    fall_law = falls.plane_lubrication() if law == "lubrication" else falls.plane_brenner()
    benchmark(fits.fit_plane_fall, t, z, study.RADIUS_M, 10.0, 1 / study.FPS, fall_law)
