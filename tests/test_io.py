"""Atomic writes leave either the old file or the new one, and stamps mark finished steps."""

import pandas as pd
import pytest

from sedtrack.files import io, outputs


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
    out = tmp_path / "out"

    def step(staging):
        calls.append(1)
        (staging / "result.txt").write_text(src.read_text())

    def run(settings):
        return outputs.run_step(out, "stamp.json", [src], settings, step).ran

    assert run({"k": 1})
    assert not run({"k": 1})
    src.write_text("2")
    assert run({"k": 1})
    assert not run({"k": 1})
    assert run({"k": 2})
    assert len(calls) == 3
    assert (out / "result.txt").read_text() == "2"


def test_failed_step_writes_no_stamp(tmp_path):
    def boom(staging):
        (staging / "half.txt").write_text("half")
        raise RuntimeError("fails")

    with pytest.raises(RuntimeError):
        outputs.run_step(tmp_path, "stamp.json", [], {}, boom)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no stamp, no staging left


def test_written_file_gets_the_umask_mode(tmp_path):
    import os

    mask = os.umask(0o022)
    try:
        path = io.write_text(tmp_path / "m.txt", "x")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_write_json_maps_non_finite_floats_to_null(tmp_path):
    import json

    import numpy as np

    obj = {
        "rms gap": float("nan"),
        "up": np.float32("inf"),
        "down": [-np.inf, 1.5],
        "n": np.int64(3),
        "nested": {"x": np.float64("nan")},
    }
    text = io.write_json(tmp_path / "s.json", obj).read_text()

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    back = json.loads(text, parse_constant=refuse)  # strict: NaN/Infinity would raise
    assert back == {"rms gap": None, "up": None, "down": [None, 1.5], "n": 3, "nested": {"x": None}}


def test_write_json_refuses_what_json_cannot_hold(tmp_path):
    with pytest.raises(TypeError):
        io.write_json(tmp_path / "s.json", {"when": object()})
    assert not (tmp_path / "s.json").exists()


@pytest.mark.parametrize("name", [".", ".."])
def test_output_folder_uses_the_real_folder_name(tmp_path, monkeypatch, name):
    inner = tmp_path / "exp" / "run1"
    inner.mkdir(parents=True)
    monkeypatch.chdir(inner)
    want = {".": "run1", "..": "exp"}[name]
    assert io.output_folder(name, tmp_path / "OUT") == tmp_path / "OUT" / want
    assert io.output_folder(name) == io.Path(name) / io.OUTPUT_NAME
