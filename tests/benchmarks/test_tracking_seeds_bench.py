"""Tracking that does not collapse (issue 15): issue 15's touching pair (shading, blur
0.8 px, noise σ 3 at 200 × 160 px; tests/benchmarks/rendered_rotation_study.py's
:data:`SCENE`) rendered and tracked for 20 noise seeds, each checked against its truth.

Run by ``make bench`` (skipped by ``make test``: several minutes of one core a seed).
A collapse (identities swapped, centres tens of px off, radii negative) fails it.
"""

from __future__ import annotations

import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from tests.benchmarks.rendered_rotation_study import track_seed, tracking_check

#: Seeds checked (issue 15: at least 20).
SEEDS = range(20)
#: The line of centres' RMS error a seed may have (µm): 0.3 px at 5000 px/m, several
#: times the tracked seeds' 15–21 µm and far below a collapse's thousands.
CENTRES_RMS_UM = 60.0


def _check(seed: int) -> dict:
    work = Path(tempfile.mkdtemp(prefix=f"seeds-{seed}-"))
    try:
        return {"seed": seed, **tracking_check(track_seed(seed, work))}
    finally:
        shutil.rmtree(work, ignore_errors=True)


@pytest.mark.slow
def test_touching_pair_tracks_on_every_noise_seed(benchmark):
    def run():
        with ProcessPoolExecutor(2) as pool:
            return list(pool.map(_check, SEEDS))

    checks = benchmark.pedantic(run, rounds=1, iterations=1)
    bad = [
        c
        for c in checks
        if c["swapped"] or not c["min_radius_px"] > 0 or not c["centres_rms_um"] < CENTRES_RMS_UM
    ]
    assert not bad, bad
