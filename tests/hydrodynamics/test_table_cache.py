"""The fast path's disk cache gives the very table a build gives, and survives bad files."""

import numpy as np
import pytest

from sedtrack.model.hydrodynamics import fast, table_cache
from sedtrack.model.hydrodynamics.fast import build_fast_mobility


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder, and the per-process memo of fast_mobility emptied around it."""
    monkeypatch.setenv(table_cache.CACHE_ENV, str(tmp_path))
    fast.fast_mobility.cache_clear()
    yield tmp_path / "fast_mobility"
    fast.fast_mobility.cache_clear()


def _tables(folder):
    return sorted(folder.glob("*.npy"))


def test_a_stored_table_is_bit_for_bit_the_built_one(cache):
    built = build_fast_mobility(1.0)
    first = fast.fast_mobility(1.0)
    assert len(_tables(cache)) == 1
    fast.fast_mobility.cache_clear()
    second = fast.fast_mobility(1.0)  # read from disk this time
    for got in (first, second):
        assert got.coeffs.tobytes() == built.coeffs.tobytes()
        assert got.t_edges.tobytes() == built.t_edges.tobytes()
        assert got.x_edges.tobytes() == built.x_edges.tobytes()
    s = np.array([2.0 + 1e-9, 2.01, 2.5, 7.0, 1e3])
    assert second.values(s).tobytes() == built.values(s).tobytes()


def test_each_lambda_and_order_has_its_own_key():
    layout = (20, fast.DEGREE)
    keys = {
        table_cache.table_key(1.0, 450, layout),
        table_cache.table_key(np.nextafter(1.0, 2.0), 450, layout),
        table_cache.table_key(1.0, 400, layout),
        table_cache.table_key(1.0, 450, (21, fast.DEGREE)),
    }
    assert len(keys) == 4


def test_a_damaged_file_is_rebuilt_and_replaced(cache):
    fast.fast_mobility(2.0)
    (path,) = _tables(cache)
    good = path.read_bytes()
    path.write_bytes(b"not a table")
    fast.fast_mobility.cache_clear()
    again = fast.fast_mobility(2.0)
    assert again.coeffs.tobytes() == build_fast_mobility(2.0).coeffs.tobytes()
    assert path.read_bytes() == good


def test_the_cache_can_be_turned_off(tmp_path, monkeypatch):
    monkeypatch.setenv(table_cache.CACHE_ENV, "off")
    assert table_cache.cache_folder() is None
    calls = []
    out = table_cache.cached_table("k", (1,), lambda: calls.append(1) or np.zeros(1))
    assert calls == [1] and out.shape == (1,)


def test_an_unwritable_folder_only_costs_the_build(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the folder should be")
    monkeypatch.setenv(table_cache.CACHE_ENV, str(blocker))
    out = table_cache.cached_table("k", (2,), lambda: np.ones(2))
    assert out.tolist() == [1.0, 1.0]
