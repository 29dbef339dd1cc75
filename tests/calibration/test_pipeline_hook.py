"""experiment.toml's ``calibration`` key: the pipeline's tracking step and ``sedtrack track``
write positions.csv, and the pair table from the calibrated cameras with its 1σ.

A tiny simulated pair (orthographic cameras, tests/scenes/conftest.py) with a camera file
of pinhole cameras 50 m away matching its hand scale, so that both measure alike: the
positions through the camera file agree with tracking's own pair table (hand scale) to
10 nm in z at 3000 px/m (a pinhole 50 m away differs from the orthographic view by
depth/50 m of the offset from the axis, < 1e-4 of ~6 mm here).
"""

import copy

import cv2
import numpy as np
import pandas as pd
import pytest

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.positions import folder_positions
from sedtrack.cli import main
from sedtrack.files.calibration import write_cameras
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import CAMERA_BASES
from sedtrack.files.names import PAIR_TABLE, POSITIONS_TABLE
from sedtrack.pipeline.steps import track_into
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import simulate
from tests.scenes.conftest import BASE

FAR = 50.0  # m


def matching_camera(spec) -> Camera:
    """A pinhole camera FAR away that images the plane through centre_m as the hand scale."""
    col, row, toward = (np.asarray(b, float) for b in CAMERA_BASES[spec.name])
    R = np.array([col, row, -toward])
    centre = np.asarray(spec.centre_m) + FAR * toward
    w, h = spec.resolution
    f = spec.scale_px_per_m * FAR
    K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]])
    return Camera(spec.name, (w, h), K, np.zeros(5), cv2.Rodrigues(R)[0].ravel(), -R @ centre)


def calibrated_pair(tmp_path):
    """The tiny simulated pair with a camera file of matching cameras named by its
    experiment.toml (module doc)."""
    scene = scene_from_dict(copy.deepcopy(BASE))
    folder = simulate(scene, tmp_path / "pair")
    cams = [matching_camera(c) for c in scene.cameras]
    (folder / "calibration").mkdir()
    write_cameras(
        folder / "calibration" / "cameras.toml", [c.record("none", 0, 0, 0) for c in cams]
    )
    path = folder / "experiment.toml"
    text = path.read_text()
    path.write_text(
        text.replace(
            "schema_version = 1\n",
            'schema_version = 1\ncalibration = "calibration/cameras.toml"\n',
            1,
        )
    )
    return folder


def check_positions(out):
    """positions.csv in ``out`` agrees with the pair table beside it (module doc)."""
    pos = pd.read_csv(out / POSITIONS_TABLE)
    pair = read_table(out / PAIR_TABLE)
    assert set(pos.sphere) == {1, 2} and (pos.views == 2).mean() > 0.5
    heavy = pos[(pos.sphere == 1) & (pos.views == 2)].set_index("t_s")
    both = pair.set_index("t").join(heavy.drop(columns="quality"), how="inner")
    assert len(both) > 0
    # z only the side view sees, as the pair table's; x is the two views' compromise, the
    # pair table's the side's alone: they differ by the views' tracking noise (0.001 px)
    np.testing.assert_allclose(both.z_m, both.z1, atol=1e-8)
    np.testing.assert_allclose(both.x_m, both.x1, atol=1e-6)
    assert np.all(both.x_sigma_m > 0) and np.all(both.z_sigma_m > 0)
    # the pair table is the calibrated cameras': its centres are positions.csv's, with 1σ
    np.testing.assert_allclose(both.x1_sigma, both.x_sigma_m, rtol=1e-6)
    calibrated = pair.dropna(subset=["gap"])
    assert len(calibrated) > 0.5 * len(pair)
    assert np.all(calibrated.gap_sigma > 0)
    d = calibrated[["x2", "y2", "z2"]].to_numpy() - calibrated[["x1", "y1", "z1"]].to_numpy()
    radii = 2 * calibrated.gap / calibrated.xi
    np.testing.assert_allclose(np.linalg.norm(d, axis=1) - radii, calibrated.gap, atol=1e-12)


def test_track_step_writes_positions(tmp_path):
    folder = calibrated_pair(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    track_into(folder, out)
    check_positions(out)


def test_sedtrack_track_writes_positions(tmp_path, capsys):
    """The command line: ``sedtrack track DIR -o OUT`` writes OUT/pair/positions.csv for a
    folder naming a calibration, and none for the same folder without one."""
    folder = calibrated_pair(tmp_path)
    assert main(["track", str(folder), "-o", str(tmp_path / "out")]) == 0
    check_positions(tmp_path / "out" / "pair")
    plain = simulate(scene_from_dict(copy.deepcopy(BASE)), tmp_path / "plain")
    assert main(["track", str(plain), "-o", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "plain" / PAIR_TABLE).is_file()
    assert "gap_sigma" not in read_table(tmp_path / "out" / "plain" / PAIR_TABLE)
    assert not (tmp_path / "out" / "plain" / POSITIONS_TABLE).exists()
    capsys.readouterr()


def test_sedtrack_track_writes_positions_through_the_manifest(tmp_path, capsys):
    # issue 16: only files sedtrack wrote are replaced; positions.csv is one of them
    from sedtrack.files import outputs

    folder, out = calibrated_pair(tmp_path), tmp_path / "out"
    assert main(["track", str(folder), "-o", str(out)]) == 0
    assert outputs.owns(out / "pair", POSITIONS_TABLE)
    assert main(["track", str(folder), "-o", str(out)]) == 0  # sedtrack's: replaced
    (out / "pair" / POSITIONS_TABLE).write_text("my own table\n")
    capsys.readouterr()
    assert main(["track", str(folder), "-o", str(out)]) == 1
    assert "positions.csv: not written by sedtrack" in capsys.readouterr().err
    assert (out / "pair" / POSITIONS_TABLE).read_text() == "my own table\n"


def test_sedtrack_track_names_a_missing_camera_file(tmp_path, capsys):
    folder = calibrated_pair(tmp_path)
    (folder / "calibration" / "cameras.toml").unlink()
    assert main(["track", str(folder), "-o", str(tmp_path / "out")]) == 1
    assert "calibration/cameras.toml: no such camera file" in capsys.readouterr().err


def test_a_missing_camera_file_is_named(tmp_path):
    scene = scene_from_dict(copy.deepcopy(BASE))
    folder = simulate(scene, tmp_path / "pair")
    path = folder / "experiment.toml"
    path.write_text(
        path.read_text().replace(
            "schema_version = 1\n", 'schema_version = 1\ncalibration = "cal/cameras.toml"\n', 1
        )
    )
    with pytest.raises(ValueError, match="cal/cameras.toml: no such camera file"):
        folder_positions(folder, pd.DataFrame(), None)


def test_the_track_step_locates_the_centres_once(tmp_path, monkeypatch):
    """The pair table and positions.csv share one location of the centres, and the
    positions.csv written from it is the one located again from tracks.csv and track.json."""
    import json

    from sedtrack.calibration import positions as module
    from sedtrack.files.names import TRACK_SUMMARY, TRACKS_TABLE

    calls = []
    locate = module.locate
    monkeypatch.setattr(module, "locate", lambda *a, **k: calls.append(1) or locate(*a, **k))
    folder = calibrated_pair(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    track_into(folder, out)
    assert len(calls) == 1
    offset = json.loads((out / TRACK_SUMMARY).read_text())["time_offset_s"]
    again = folder_positions(folder, read_table(out / TRACKS_TABLE), offset)
    pd.testing.assert_frame_equal(pd.read_csv(out / POSITIONS_TABLE), again, check_dtype=False)
    assert len(calls) == 2
