"""Figure 15's points: ξ averaged per run within a θ bin, then mean and SD across runs."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.fits.theta_bins import outside_edges, points_by_theta, xi_by_theta
from sedtrack.reporting.fit_figures import binned_figure


def run(theta_deg, xi, quality=None):
    theta_deg = np.asarray(theta_deg, float)
    return pd.DataFrame(
        {
            "theta": np.radians(theta_deg),
            "xi": np.asarray(xi, float),
            "quality": np.zeros(theta_deg.size, int) if quality is None else np.asarray(quality),
        }
    )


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


def test_one_point_per_run_bins_as_the_tables_do():
    # inverted pairs: one (θ at inversion, ξ0) per run, the same bins and statistics as
    # a pair table holding that one row
    thetas, xis = [33.0, 37.0, 52.0, 95.0, -1.0], [0.02, 0.03, 0.05, 0.9, 0.9]
    points = pd.DataFrame({"theta_deg": thetas, "xi": xis})
    table = points_by_theta(points, edges_deg=[0, 10, 20, 30, 40, 50, 60, 70, 80, 90])
    tables = xi_by_theta(
        {str(i): run([t], [x]) for i, (t, x) in enumerate(zip(thetas, xis, strict=True))},
        edges_deg=[0, 10, 20, 30, 40, 50, 60, 70, 80, 90],
    )
    pd.testing.assert_frame_equal(table, tables)
    assert table["theta_lo"].tolist() == [30.0, 50.0]  # 95° and −1° fall outside the edges
    assert table["sd_xi"].iloc[0] == pytest.approx(np.std([0.02, 0.03], ddof=1))
    with pytest.raises(ValueError, match="points is empty"):
        points_by_theta(points.iloc[:0])


def test_the_figure_draws_the_model_band_when_given():
    table = points_by_theta(pd.DataFrame({"theta_deg": [33.0, 37.0], "xi": [0.02, 0.03]}))
    band = pd.DataFrame({"theta_deg": [20.0, 90.0], "mean": [0.02, 0.03], "sd": [0.01, 0.01]})
    assert len(binned_figure(table).axes[0].collections) == 1  # the error bars only
    ax = binned_figure(table, band).axes[0]
    assert len(ax.collections) == 2 and len(ax.get_legend().texts) == 3


def test_the_last_edge_is_in_the_last_bin_and_points_outside_are_counted():
    # θ = 90° exactly (a pair rolled to the horizontal) is inside edges ending at 90°:
    # the last bin is closed, [80, 90]; a point above the last edge or below the first
    # is outside, and outside_edges counts it for the caller's warning
    points = pd.DataFrame({"theta_deg": [85.0, 90.0, 95.0, -1.0], "xi": [0.1, 0.2, 0.3, 0.4]})
    edges = [0.0, 30.0, 60.0, 90.0]
    table = points_by_theta(points, edges_deg=edges)
    assert table["runs"].tolist() == [2] and table["mean_xi"].tolist() == pytest.approx([0.15])
    assert outside_edges(points["theta_deg"], edges).tolist() == [False, False, True, True]
    runs = {
        "a": pd.DataFrame({"theta": np.radians([89.0, 90.0]), "xi": [0.1, 0.3], "quality": [0, 0]})
    }
    assert xi_by_theta(runs, edges_deg=edges)["mean_xi"].tolist() == pytest.approx([0.2])
