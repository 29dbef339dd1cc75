"""Figure 15's points: ξ averaged per run within a θ bin, then mean and SD across runs."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.theta_bins import xi_by_theta


def run(theta_deg, xi, quality=None):
    theta_deg = np.asarray(theta_deg, float)
    return pd.DataFrame({"theta": np.radians(theta_deg), "xi": np.asarray(xi, float),
                         "quality": np.zeros(theta_deg.size, int) if quality is None
                         else np.asarray(quality)})


def test_each_run_counts_once_per_bin():
    runs = {
        # run A has three rows in the 10–15° bin; its mean (0.02) counts once
        "A": run([11, 12, 13, 52], [0.01, 0.02, 0.03, 0.05]),
        "B": run([14, 51, 53], [0.04, 0.06, 0.08]),
        "C": run([12, 60], [0.5, 0.9], quality=[4, 1]),  # OCCLUDED, MISSING: left out
        "D": run([13, 61], [0.06, 0.07], quality=[8, 8 | 128]),  # CONTACT, MARKER: kept
    }
    table = xi_by_theta(runs).set_index("theta_lo")
    assert list(table.index) == [10.0, 50.0, 60.0]
    assert table.loc[10.0, "runs"] == 3
    assert table.loc[10.0, "mean_xi"] == pytest.approx((0.02 + 0.04 + 0.06) / 3)
    assert table.loc[10.0, "sd_xi"] == pytest.approx(np.std([0.02, 0.04, 0.06], ddof=1))
    assert table.loc[50.0, "mean_xi"] == pytest.approx((0.05 + 0.07) / 2)
    assert table.loc[50.0, "theta_mid"] == 52.5


def test_one_run_has_no_spread_and_bad_edges_are_refused():
    table = xi_by_theta({"A": run([31, 32], [0.01, 0.03])})
    assert table["runs"].tolist() == [1] and np.isnan(table["sd_xi"].iloc[0])
    with pytest.raises(ValueError, match="edges_deg"):
        xi_by_theta({"A": run([30], [0.01])}, edges_deg=[10, 5])
    with pytest.raises(ValueError, match="runs is empty"):
        xi_by_theta({})
