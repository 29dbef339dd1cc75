"""Tracking speed: the whole pipeline against bare decoding; locators against each other;
``locate`` on one frame of touching pairs against the whole search.

Skipped by ``make test`` (``--benchmark-skip``); run by ``make bench``.  The numbers for
``reports/accuracy/tracking.md`` come from ``python -m tests.benchmarks.tracking_report``,
which times the same functions.  trackpy (the ``bench`` extra) is skipped with a note
when it is not installed.
"""

import pytest

from tests.benchmarks import tracking_report as tr


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench.mp4"
    truth = tr.make_video(path)
    return path, truth


@pytest.fixture(scope="module")
def touching():
    return tr.still_frames(0.3)


def test_bare_decoding(benchmark, video):
    assert benchmark(tr.bare_decode, video[0]) == tr.N_VIDEO


def test_whole_pipeline(benchmark, video):
    tracks = benchmark.pedantic(tr.pipeline, args=(video[0],), rounds=3)
    assert tr.pipeline_error(tracks, video[1]) < 0.1  # mp4v is lossy


@pytest.mark.parametrize("name", ["ours", "hough", "trackpy_locate"])
def test_locators_on_touching_discs(benchmark, touching, name):
    if name == "trackpy_locate" and tr.trackpy is None:
        pytest.skip("trackpy is the `bench` extra and is not installed")
    fn = getattr(tr, name)
    frame, _ = touching[0]
    benchmark(fn, frame)


@pytest.fixture(scope="module")
def one_frame():
    return tr.locate_fixture.load()["frames"].reshape(-1, *tr.locate_fixture.SHAPE)


@pytest.mark.parametrize("name", list(tr.ONE_FRAME))
def test_locate_one_frame_of_touching_pairs(benchmark, one_frame, name):
    fn = tr.ONE_FRAME[name]
    rows = benchmark(lambda: [fn(f) for f in one_frame])
    assert all(len(r) == 2 for r in rows)
