"""``sedtrack model --3d`` and ``sedtrack ensemble --3d``: the command line reaches the
three-dimensional model, and with the ring in the plane of motion it is the plane's."""

import pandas as pd
import pytest

from sedtrack.cli import main

PAIR = [
    "--lam", "1", "--gamma", "0.02", "--xi-L", "0.036", "--xi-S", "0.0057",
    "--phi-L", "29", "--mu-f", "0.25", "--closure", "paper",
]  # fmt: skip


def test_the_ring_in_the_plane_is_the_axisymmetric_encounter(tmp_path):
    """Tilt 0 reduces to the axisymmetric model (docs/contact3d.md §6): the same events
    at the same angles, and the same final gap to the reduction test's 1e-6."""
    plane, three = tmp_path / "plane.csv", tmp_path / "three.csv"
    assert main(["model", *PAIR, "--theta0", "20", "--beta0", "-5", "--path", str(plane)]) == 0
    assert (
        main(["model", *PAIR, "--theta0", "20", "--beta0", "-5", "--3d", "--path", str(three)]) == 0
    )
    a, b = pd.read_csv(plane), pd.read_csv(three)
    assert b["azimuth_deg"].abs().max() < 1e-9
    assert abs(a["xi"].iloc[-1] - b["xi"].iloc[-1]) < 1e-6
    assert abs(a["theta_deg"].iloc[-1] - b["theta_deg"].iloc[-1]) < 1e-6


def test_a_tipped_ring_turns_the_line_of_centres_and_logs_its_contacts(tmp_path, capsys):
    contacts = tmp_path / "contacts.csv"
    args = ["model", *PAIR, "--theta0", "20", "--3d", "--tilt", "10", "--contacts", str(contacts)]
    assert main(args) == 0
    log = pd.read_csv(contacts)
    assert {"bump", "theta_on_deg", "theta_off_deg", "exit", "exit_side_deg"} <= set(log)
    assert len(log) >= 1
    assert "azimuth_deg" in capsys.readouterr().out


def test_3d_without_large_bumps_is_refused_in_plain_words(capsys):
    args = ["model", "--lam", "1", "--gamma", "0.02", "--xi-S", "0.0057", "--mu-f", "0.25"]
    assert main([*args, "--theta0", "20", "--xi0", "0.01", "--3d"]) != 0
    assert "--3d needs the large bumps" in capsys.readouterr().err


@pytest.mark.slow
def test_ensemble_3d_writes_the_average_and_its_standard_error(tmp_path):
    out = tmp_path / "avg.csv"
    args = ["ensemble", *PAIR, "--theta", "48", "90", "--n-theta0", "2", "--n-beta0", "2"]
    assert main([*args, "--3d", "--surface", "random", "--surfaces", "2", "-o", str(out)]) == 0
    table = pd.read_csv(out)
    assert table["theta_deg"].to_numpy() == pytest.approx([48.0, 90.0], abs=1e-9)
    assert (table["mean_xi"] >= 0.0057 - 1e-12).all()
    assert table["mean_xi_sigma"].notna().all()
