"""`sedtrack ensemble`: CSV, plot, distribution, sweep, clean errors."""

import pandas as pd
import pytest

from sedtrack.cli import main

ARGS = [
    "ensemble",
    "--xi-L",
    "0.036",
    "--xi-S",
    "0.0057",
    "--phi-L",
    "29",
    "--gamma",
    "0.02",
    "--lam",
    "1",
    "--mu-f",
    "0.25",
    "--closure",
    "paper",
    "--theta",
    "48",
    "90",
    "--n-theta0",
    "2",
    "--n-beta0",
    "2",
    "--fast",
    "--workers",
    "2",
]


def test_writes_table_plot_and_distribution(tmp_path, capsys):
    out, plot = tmp_path / "avg.csv", tmp_path / "avg.png"
    assert (
        main(
            [
                *ARGS,
                "-o",
                str(out),
                "--plot",
                str(plot),
                "--distribution",
                "90",
                "--sweep",
                "xi_S=0.0057,0.0034",
            ]
        )
        == 0
    )
    table = pd.read_csv(out)
    assert list(table.columns) == [
        "sweep",
        "value",
        "theta0_deg",
        "theta_deg",
        "mean_xi",
        "p_small",
        "n",
    ]
    assert len(table) == 4 and set(table.value) == {0.0057, 0.0034}
    assert (table[table.theta_deg == 90].n == 4).all()
    dist = pd.read_csv(tmp_path / "avg_distribution.csv")
    for _, grp in dist.groupby("value"):
        assert abs(grp.w.sum() + grp.p_small.iloc[0] - 1.0) < 1e-12
    assert plot.stat().st_size > 1000
    assert "mean_xi" in capsys.readouterr().out


def test_fixed_theta0(tmp_path):
    out = tmp_path / "fixed.csv"
    assert main([*ARGS, "-o", str(out), "--theta0", "30"]) == 0
    table = pd.read_csv(out)
    assert table.theta0_deg.astype(float).tolist() == pytest.approx([30.0, 30.0], rel=1e-12)
    assert table.n.tolist() == [2, 2]


def test_bad_sweep_is_a_clean_error(tmp_path, capsys):
    assert main([*ARGS, "-o", str(tmp_path / "x.csv"), "--sweep", "rho=1"]) == 2
    assert "sweep" in capsys.readouterr().err


def test_scheduler_address_runs_on_dask(tmp_path):
    distributed = pytest.importorskip("distributed")
    local, remote = tmp_path / "local.csv", tmp_path / "dask.csv"
    assert main([*ARGS, "-o", str(local)]) == 0
    cluster = distributed.LocalCluster(
        host="127.0.0.1",
        protocol="tcp",
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        dashboard_address=None,
    )
    with cluster:
        assert main([*ARGS, "-o", str(remote), "--scheduler", cluster.scheduler_address]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(local), pd.read_csv(remote))
