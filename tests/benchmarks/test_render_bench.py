"""Rendering speed: ours with every effect but lossy encoding against cv2 drawing.

Skipped by ``make test`` (``--benchmark-skip``); run by ``make bench``.  The numbers
for ``reports/render.md`` come from ``python -m tests.benchmarks.render_report``,
which times the same two functions.
"""

import pytest

from tests.benchmarks.render_report import make_scene, render_baseline, render_ours


@pytest.fixture(scope="module")
def scene():
    return make_scene()


def test_render_all_effects(benchmark, scene):
    frames = benchmark(render_ours, scene)
    assert len(frames) == 30 and frames[0].shape == (480, 640)


def test_render_baseline_cv2(benchmark, scene):
    frames = benchmark(render_baseline, scene)
    assert len(frames) == 30
