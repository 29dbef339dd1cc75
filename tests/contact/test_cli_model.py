"""`sedtrack model`: degrees in, the event table out, CSV and plot on request."""

from __future__ import annotations

import pandas as pd

from sedtrack.cli import main

ARGS = ["model", "--xi-L", "0.06", "--xi-S", "0.012", "--phi-L", "45", "--gamma", "0.02",
        "--lam", "1", "--mu-f", "0.15", "--theta0", "10", "--beta0", "0", "--closure", "paper"]


def test_prints_events_and_writes_path_and_plot(tmp_path, capsys):
    path, plot = tmp_path / "path.csv", tmp_path / "path.png"
    assert main([*ARGS, "--path", str(path), "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    for label in ("IC", "S", "LC", "CS", "CSL", "CL", "END"):
        assert f" {label} " in f" {out} ".replace("\n", " ")
    table = pd.read_csv(path)
    assert table.theta_deg.iloc[0] == 10.0 and abs(table.theta_deg.iloc[-1] - 90.0) < 1e-9
    assert plot.stat().st_size > 1000


def test_bad_parameter_is_a_clean_error(capsys):
    assert main([*ARGS[:-2], "--mu-f", "-1"]) == 2
    assert "mu_f" in capsys.readouterr().err
