"""Atomic writes leave either the old file or the new one, and stamps mark finished steps."""

import pandas as pd
import pytest

from sedtrack import io


def test_failed_write_leaves_old_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_csv_round_trip_keeps_every_digit(tmp_path):
    df = pd.DataFrame({"x": [0.1 + 0.2, 1 / 3]})
    back = pd.read_csv(io.write_csv(tmp_path / "t.csv", df))
    assert (back["x"].to_numpy() == df["x"].to_numpy()).all()


def test_step_runs_once_then_again_when_input_changes(tmp_path):
    src = tmp_path / "in.txt"
    src.write_text("1")
    calls = []
    stamp = tmp_path / "out" / "stamp.json"
    assert io.run_step(stamp, [src], {"k": 1}, lambda: calls.append(1))
    assert not io.run_step(stamp, [src], {"k": 1}, lambda: calls.append(1))
    src.write_text("2")
    assert io.run_step(stamp, [src], {"k": 1}, lambda: calls.append(1))
    assert not io.run_step(stamp, [src], {"k": 1}, lambda: calls.append(1))
    assert io.run_step(stamp, [src], {"k": 2}, lambda: calls.append(1))
    assert len(calls) == 3


def test_failed_step_writes_no_stamp(tmp_path):
    stamp = tmp_path / "stamp.json"

    def boom():
        raise RuntimeError("fails")

    with pytest.raises(RuntimeError):
        io.run_step(stamp, [], {}, boom)
    assert not stamp.exists()


def test_written_file_gets_the_umask_mode(tmp_path):
    import os

    mask = os.umask(0o022)
    try:
        path = io.write_text(tmp_path / "m.txt", "x")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644
