"""The shared estimate workflow: rows with unusable quality flags are dropped and counted."""

import math

import numpy as np
import pytest

from sedtrack.estimators import falls, workflow
from sedtrack.files.quality import Quality
from tests.estimators.conftest import GAMMA, PX_M, RADIUS_M, U0_M_S, pair_track, plane_track


def _spoil(table, nan_row: int, wild_row: int, col: str, wild: float):
    """A MISSING row (NaN) and a FIT-flagged row with a wild finite value."""
    dirty = table.copy()
    dirty.loc[nan_row, col] = math.nan
    dirty.loc[nan_row, "quality"] = int(Quality.MISSING)
    dirty.loc[wild_row, col] = wild
    dirty.loc[wild_row, "quality"] = int(Quality.FIT)
    clean = table.drop(index=[nan_row, wild_row]).reset_index(drop=True)
    return dirty, clean


def _values(outcome):
    return {m: (e.value, e.sigma) for m, e in outcome.estimates.items()}


def test_roughness_drops_flagged_rows():
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=3)
    table = falls.plane_table(t, z)
    after = int(np.searchsorted(t, 10.0))  # t0 = 10 s: both rows fall inside the fall
    dirty, clean = _spoil(table, after + 20, after + 40, "z1", 1.0)  # 1 m: far off the track
    got = workflow.roughness(dirty, RADIUS_M, 10.0, 1 / 30)
    ref = workflow.roughness(clean, RADIUS_M, 10.0, 1 / 30)
    assert got.failed == {} and got.rows_dropped == 2 and got.rows_used == len(clean)
    # The same samples reach the estimators, so the results are identical (not close).
    assert _values(got) == _values(ref)
    # and the clean estimate is right: exact law on an exact fall, 2% (issue 7's acceptance)
    assert got.estimates["exact"].value == pytest.approx(eps, rel=0.02)


def test_separation_drops_flagged_rows():
    xi0 = 0.0057
    rate = falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M)
    t, xi = pair_track(
        xi0, falls.pair_exact(1.0, GAMMA), rate, noise=0.05 * PX_M / RADIUS_M, seed=4
    )
    table = falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M)
    after = int(np.searchsorted(t, 5.0))
    dirty, clean = _spoil(table, after + 5, after + 15, "xi", 0.9)
    got = workflow.separation(dirty, 5.0, 1 / 30, lam=1.0, gamma=GAMMA)
    ref = workflow.separation(clean, 5.0, 1 / 30, lam=1.0, gamma=GAMMA)
    assert got.failed == {} and got.rows_dropped == 2
    assert _values(got) == _values(ref)
    assert got.estimates["exact"].value == pytest.approx(xi0, rel=0.02)


def test_unflagged_rows_are_used():
    # CONTACT (discs touching in the image) keeps ξ usable: its row is not dropped.
    t, xi = pair_track(0.0057, falls.pair_leading_order(), 0.17, xi_end=0.3)
    table = falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M)
    table.loc[3, "quality"] = int(Quality.CONTACT)
    out = workflow.separation(table, 5.0, 0.03, methods=("paper",))
    assert out.rows_dropped == 0 and out.rows_used == len(table)


def test_exact_without_lam_fails_with_a_reason():
    t, xi = pair_track(0.0057, falls.pair_leading_order(), 0.17, xi_end=0.3)
    out = workflow.separation(falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M), 5.0, 0.03)
    assert set(out.estimates) == {"paper", "leading"}
    assert "lam" in out.failed["exact"]


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="choose from paper, lubrication, exact"):
        workflow.roughness(
            falls.plane_table(np.arange(30.0), np.zeros(30)),
            RADIUS_M,
            1.0,
            0.0,
            methods=("exact fit",),
        )


def test_no_usable_row_names_the_flags():
    t, xi = pair_track(0.0057, falls.pair_leading_order(), 0.17, xi_end=0.3)
    table = falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M)
    table["quality"] = int(Quality.MISSING | Quality.DEPTH)
    out = workflow.separation(table, 5.0, 0.03, methods=("paper",))
    assert out.estimates == {} and out.rows_dropped == len(table)
    assert "no usable row" in out.failed["paper"] and "MISSING|DEPTH" in out.failed["paper"]
