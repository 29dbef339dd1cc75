"""``sedtrack hydro``: prints the seventeen functions and L, M; bad input exits 2."""

from __future__ import annotations

import pytest

from sedtrack.cli import main
from sedtrack.model.hydrodynamics import MOBILITY_NAMES, mobility_functions, relative_mobility


def test_hydro_prints_functions_and_relative_mobility(capsys):
    assert main(["hydro", "--lam", "0.5", "--gamma", "2", "--xi", "0.01", "1", "--constants"]) == 0
    out = capsys.readouterr().out
    rows = {
        line.split()[0]: line.split()[1:]
        for line in out.splitlines()[2:]
        if line.split() and line.split()[0] in MOBILITY_NAMES + ("L", "M")
    }
    assert set(rows) == set(MOBILITY_NAMES) | {"L", "M"}
    f = mobility_functions(0.5, 2.01)
    assert float(rows["y12b"][0]) == pytest.approx(f.y12b, rel=1e-13)
    big_l, _ = relative_mobility(0.5, 2.0, 3.0)
    assert float(rows["L"][1]) == pytest.approx(big_l, rel=1e-13)
    assert "L1 = " in out


def test_hydro_help_explains_normalisation(capsys):
    with pytest.raises(SystemExit):
        main(["hydro", "--help"])
    out = capsys.readouterr().out
    assert "3 pi mu (a1+a2)" in out and "xi = s - 2" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["--lam", "-1", "--s", "3"],
        ["--lam", "1", "--s", "2"],
        ["--lam", "1", "--xi", "0"],
        ["--lam", "2", "--gamma", "1", "--s", "3"],
    ],
)
def test_hydro_bad_input_exits_2(argv, capsys):
    assert main(["hydro", *argv]) == 2
    assert "error" in capsys.readouterr().err
