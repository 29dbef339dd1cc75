"""Figure 15's points: one (θ, ξ0) per run, binned by θ, mean and SD across runs."""

import numpy as np
import pandas as pd
import pytest

from sedtrack.fits.theta_bins import outside_edges, points_by_theta
from sedtrack.reporting.fit_figures import binned_figure


def test_each_run_counts_once_and_the_spread_is_across_runs():
    # inverted pairs: one (θ at inversion, ξ0) per run; 95° and −1° fall outside the edges
    thetas, xis = [33.0, 37.0, 31.0, 52.0, 95.0, -1.0], [0.02, 0.03, 0.07, 0.05, 0.9, 0.9]
    points = pd.DataFrame({"theta_deg": thetas, "xi": xis})
    table = points_by_theta(points, edges_deg=[0, 10, 20, 30, 40, 50, 60, 70, 80, 90])
    assert table["theta_lo"].tolist() == [30.0, 50.0]
    assert table["theta_hi"].tolist() == [40.0, 60.0]
    assert table["theta_mid"].tolist() == [35.0, 55.0]
    assert table["runs"].tolist() == [3, 1]
    assert table["mean_xi"].tolist() == pytest.approx([0.04, 0.05])
    # the sample SD (ddof = 1) by hand: deviations −0.02, −0.01, +0.03 from 0.04
    assert table["sd_xi"].iloc[0] == pytest.approx(np.sqrt((4 + 1 + 9) * 1e-4 / 2))
    assert np.isnan(table["sd_xi"].iloc[1])  # one run has no spread
    with pytest.raises(ValueError, match="points is empty"):
        points_by_theta(points.iloc[:0])
    with pytest.raises(ValueError, match="edges_deg"):
        points_by_theta(points, edges_deg=[10, 5])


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
