"""Units in every column name (sedtrack/files/columns.py, docs/files.md)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sedtrack.files import columns, io, schema
from sedtrack.files.columns import from_disk, has_unit, read_table, summary_column, to_disk


def test_every_schema_column_is_written_with_its_unit():
    for table in schema.TABLES.values():
        for col in table.columns + table.optional:
            disk = columns.ON_DISK.get(col.name)
            name = disk.disk if disk else col.name
            assert has_unit(name), f"{table.name}.{col.name} is written as {name!r}"
            if col.unit in ("s", "m", "px"):  # a unit the schema states is the suffix's
                assert name.endswith(f"_{col.unit}"), name
            if col.unit == "rad":  # radians are degrees on disk
                assert name.endswith("_deg") and disk.factor == pytest.approx(180 / math.pi)


def test_round_trip_converts_radians_to_degrees_and_back(tmp_path, capsys):
    pair = pd.DataFrame(
        {
            "t": [0.5],
            "x1": [1e-3],
            "theta": [math.pi / 2],
            "phi1": [-math.pi],
            "xi": [0.01],
            "quality": [0],
        }
    )
    disk = to_disk(pair)
    assert list(disk.columns) == ["t_s", "x1_m", "theta_deg", "phi1_deg", "xi", "quality"]
    assert disk.theta_deg.item() == 90.0 and disk.phi1_deg.item() == -180.0  # closed form
    back = read_table(io.write_csv(tmp_path / "pair.csv", disk))
    pd.testing.assert_frame_equal(back, pair, check_exact=False, rtol=1e-15)
    assert capsys.readouterr().err == ""  # new names: no notice


def test_old_column_names_are_read_as_they_were_with_a_notice(capsys):
    old = pd.DataFrame({"t": [0.5], "theta": [0.3], "xi": [0.01]})
    back = from_disk(old, "old/pair.csv")
    pd.testing.assert_frame_equal(back, old)  # short names were radians: nothing to convert
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "old/pair.csv" in err and "t, theta" in err


def test_committed_samples_use_the_new_names():
    from tests.conftest import REPO

    for path in sorted((REPO / "data_samples").glob("*/truth*.csv")):
        names = pd.read_csv(path, nrows=0).columns
        assert all(has_unit(n) for n in names), (path, list(names))


@pytest.mark.parametrize(
    ("key", "column"),
    [
        ("beta0 (deg)", "beta0_deg"),
        ("beta0 (deg) lower", "beta0_lower_deg"),
        ("rms gap (µm)", "rms_gap_um"),
        ("theta at inversion status", "theta_at_inversion_status"),
        ("xi min (usable rows)", "xi_min_usable_rows"),
        ("seconds", "time_s"),
        ("mu_f upper", "mu_f_upper"),
        ("beta0 (deg) lower 68.3%", "beta0_lower_68_3pct_deg"),
        ("beta0 (deg) sys 1σ", "beta0_sys_1sigma_deg"),
        ("xi_L (fit c) upper 95%", "xi_L_fit_c_upper_95pct"),
        ("xi_L (fit c, deg)", "xi_L_fit_c_deg"),
        ("mu_f truth inside", "mu_f_truth_inside"),
        ("beta0 truth (deg)", "beta0_truth_deg"),
    ],
)
def test_summary_keys_become_columns_with_units(key, column):
    assert summary_column(key) == column and has_unit(column)


def test_a_column_without_a_unit_is_caught():
    assert not has_unit("theta") and not has_unit("gap") and not has_unit("seconds")
    assert has_unit("theta_deg") and has_unit("xi") and has_unit("mu_f_lower")


@pytest.mark.slow
def test_every_table_the_demo_writes_names_its_units(demo_output):
    tables = sorted(demo_output.rglob("*.csv"))
    assert {p.name for p in tables} >= {"pair.csv", "tracks.csv", "batch-summary.csv"}
    for path in tables:
        names = pd.read_csv(path, nrows=0).columns
        bare = [n for n in names if not has_unit(n)]
        assert not bare, f"{path.relative_to(demo_output)}: no unit in {bare}"
    pair = read_table(demo_output / "pair_clean" / "pair.csv")
    assert np.nanmax(np.abs(pair.theta)) <= math.pi  # read back in radians
