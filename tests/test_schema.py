"""Table schemas catch missing and mistyped columns."""

import pandas as pd
import pytest

from sedtrack.files.schema import PAIR, TRACKS


def test_empty_tables_validate():
    for table in (PAIR, TRACKS):
        assert list(table.validate(table.empty()).columns) == table.names


def test_missing_column_is_named():
    df = PAIR.empty().drop(columns=["xi"])
    with pytest.raises(ValueError, match="xi"):
        PAIR.validate(df)


def test_wrong_dtype_is_named():
    df = TRACKS.empty()
    df["x_px"] = pd.Series(["a"] * len(df), dtype=object)
    with pytest.raises(ValueError, match="x_px"):
        TRACKS.validate(df)
