"""The one set of value checks every validated dataclass runs (sedtrack.files.toml_schema)."""

import math

import numpy as np
import pytest

from sedtrack.files.toml_schema import in_range, integer, positive


def test_positive_returns_a_float_and_names_field_value_and_range():
    assert positive("radius_m", np.float32(0.5), "m") == 0.5
    assert type(positive("n", 3)) is float
    for bad in (0.0, -1.0, math.nan, math.inf, True, "3e-3", None):
        with pytest.raises(ValueError) as err:
            positive("radius_m", bad, "m")
        assert str(err.value) == f"radius_m = {bad!r}: must be > 0 m"


@pytest.mark.parametrize(
    ("ends", "lo_in", "hi_in"),
    [("[]", True, True), ("()", False, False), ("(]", False, True), ("[)", True, False)],
)
def test_in_range_includes_the_ends_its_brackets_say(ends, lo_in, hi_in):
    for value, allowed in (
        (0.0, lo_in),
        (0.5, True),
        (2.0, hi_in),
        (-1e-9, False),
        (math.nan, False),
        (True, False),
        ("1", False),
    ):
        if allowed:
            in_range("x", value, 0.0, 2.0, "m", ends=ends)
            continue
        with pytest.raises(ValueError) as err:
            in_range("x", value, 0.0, 2.0, "m", ends=ends)
        assert str(err.value) == f"x = {value!r}: must be in {ends[0]}0, 2{ends[1]} m"
    with pytest.raises(ValueError, match=r"ends = '\]\['"):
        in_range("x", 1.0, 0.0, 2.0, ends="][")


def test_integer_refuses_floats_bools_and_values_outside_its_range():
    integer("n", np.int64(4), 2, 4)
    integer("seed", 10**9, 0)
    for bad in (1, 5, 3.0, True):
        with pytest.raises(ValueError, match=rf"n = {bad!r}: must be an integer in \[2, 4\]"):
            integer("n", bad, 2, 4)
    with pytest.raises(ValueError, match=r"seed = -1: must be an integer ≥ 0"):
        integer("seed", -1, 0)
