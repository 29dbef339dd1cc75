"""``sedtrack track`` end to end on an experiment folder drawn by tests.tracking.frames."""

import json

import cv2
import numpy as np
import pytest

from sedtrack.cli import main
from sedtrack.files.columns import read_table
from sedtrack.files.schema import PAIR, TRACKS
from sedtrack.tracking.run import track_into
from tests.tracking.frames import Disc, draw, pair_sequence

SCALE = 9000.0  # px/m: radius 30 px for a = 3.333 mm
A = 30.0 / SCALE
N = 24
SHAPE = (240, 320)

TOML = """schema_version = 1
kind = "pair"
[fluid]
density_kg_m3 = 1112.0
viscosity_Pa_s = 40.0
[[spheres]]
id = 1
radius_m = {a}
density_kg_m3 = 2154.0
markers = ["stripe"]
[[spheres]]
id = 2
radius_m = {a}
density_kg_m3 = 1134.0
markers = ["stripe"]
[cameras.side]
file = "side"
resolution = [320, 240]
frame_rate_hz = 30.0
scale_px_per_m = [{s}, {s}]
centre_m = [0.0, 0.0, 0.0]
[cameras.top]
file = "top"
resolution = [320, 240]
frame_rate_hz = 30.0
scale_px_per_m = [{s}, {s}]
centre_m = [0.0, 0.0, 0.0]
"""


def make_folder(path, scale=SCALE, gap=0.4):
    """Side frames of a rolling pair; top frames of the same x, the heavy one in front."""
    side, truth = pair_sequence(N, gap=gap, noise=5.0, shape=SHAPE, seed=7)
    (path / "side").mkdir(parents=True)
    (path / "top").mkdir()
    for i, f in enumerate(side):
        cv2.imwrite(str(path / "side" / f"{i:06d}.png"), f)
        x1, _, x2, _, _, _ = truth[i]
        top = draw(SHAPE, [Disc(x2, 119.5, 30), Disc(x1, 119.5, 30, 215)], 40, 5.0, 50 + i)
        cv2.imwrite(str(path / "top" / f"{i:06d}.png"), top)
    (path / "experiment.toml").write_text(TOML.format(a=A, s=scale))
    return truth


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exp") / "run1"
    truth = make_folder(folder)
    assert main(["track", str(folder), "--overlay"]) == 0
    return folder, truth


@pytest.mark.slow
def test_outputs_follow_the_schemas(tracked):
    folder, _ = tracked
    out = folder / "sedtrack"
    tracks = TRACKS.validate(read_table(out / "tracks.csv"))
    pair = PAIR.validate(read_table(out / "pair.csv"))
    assert len(pair) == N and len(tracks) == 4 * N
    assert set(tracks.camera) == {"side", "top"} and set(tracks.sphere) == {1, 2}
    for cam in ("side", "top"):
        assert (out / f"overlay_{cam}.mp4").stat().st_size > 0
    summary = json.loads((out / "track.json").read_text())
    assert summary["radius"]["side"]["ok"] and summary["top_spheres"]


def test_gap_rotation_and_identity_accuracy(tracked):
    folder, truth = tracked
    pair = read_table(folder / "sedtrack" / "pair.csv")
    # gap RMS <= 0.05 px (issue 6); the true gap is 0.4 px
    gap_px = pair.gap.to_numpy() * SCALE
    assert np.sqrt(np.mean((gap_px - 0.4) ** 2)) <= 0.05
    # the heavy sphere (1) is the one that rolls down round the light one
    z1_px = -pair.z1.to_numpy() * SCALE + (SHAPE[0] - 1) / 2
    assert np.abs(z1_px - truth[:, 1]).max() < 0.05
    # rotation RMS <= 0.5 degrees: phi = -(image angle) zeroed at the first frame
    for k, col in ((1, 4), (2, 5)):
        want = -(truth[:, col] - truth[0, col])
        err = np.degrees(pair[f"phi{k}"].to_numpy()) - want
        assert np.sqrt(np.mean(err**2)) <= 0.5


def test_rerun_skips_and_output_root(tracked, tmp_path, capsys):
    folder, _ = tracked
    assert main(["track", str(folder), "--overlay"]) == 0  # same inputs and settings
    assert "skipped" in capsys.readouterr().out
    assert main(["track", str(folder), "-o", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / folder.name / "pair.csv").is_file()


@pytest.mark.slow
def test_folder_of_folders_goes_on_after_a_failure(tmp_path, capsys):
    make_folder(tmp_path / "good")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "experiment.toml").write_text(TOML.format(a=A, s=SCALE).replace('"side"', '"nope"'))
    assert main(["track", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "bad" in err and "nope" in err and "frame 0" in err
    assert "1 of 2 succeeded (1 tracked), 1 failed" in err  # the summary at the end
    assert (tmp_path / "good" / "sedtrack" / "pair.csv").is_file()


def test_a_failed_folder_says_why_in_its_track_json(tmp_path, capsys):
    bad = tmp_path / "bad"
    (bad / "sedtrack").mkdir(parents=True)
    (bad / "sedtrack" / "tracks.csv").write_text("an earlier run's\n")
    (bad / "experiment.toml").write_text(TOML.format(a=A, s=SCALE).replace('"side"', '"nope"'))
    assert main(["track", str(bad)]) == 1
    record = json.loads((bad / "sedtrack" / "track.json").read_text())
    assert record["failed"] and record["stage"] == "file"
    assert "nope" in record["reason"] and "frame 0" in record["reason"]
    assert "tracks.csv left from an earlier run" in record["notes"][0]
    assert (bad / "sedtrack" / "tracks.csv").read_text() == "an earlier run's\n"  # kept


@pytest.mark.slow
def test_wrong_scale_is_reported_as_a_radius_mismatch(tmp_path, capsys):
    folder = tmp_path / "wrong"
    make_folder(folder, scale=SCALE * 0.8)  # the file's radius hint is 24 px, not 30
    assert main(["track", str(folder)]) == 0
    assert "radius hint 24.00 px" in capsys.readouterr().err
    summary = json.loads((folder / "sedtrack" / "track.json").read_text())
    assert not summary["radius"]["side"]["ok"]
    assert summary["radius"]["side"]["fitted_px"] == pytest.approx(30.0, abs=0.05)


def test_tracking_prints_nothing_itself(tmp_path, capsys):
    # issue 16, 7: tracking printed "sedtrack track: warning: ..." itself, so `sedtrack run`
    # showed its warnings under the wrong command's name; the callers print them now
    folder = tmp_path / "wrong"
    make_folder(folder, scale=SCALE * 0.8)
    summary = track_into(folder, tmp_path / "dest")
    assert capsys.readouterr().err == ""
    assert summary["warnings"] == [
        f"{view} view: radius hint 24.00 px (radius_m × scale) but fitted 30.00 px: "
        "check experiment.toml"
        for view in ("side", "top")
    ]


@pytest.mark.slow
def test_scale_from_radius_repairs_a_wrong_scale(tmp_path):
    folder = tmp_path / "wrong"
    make_folder(folder, scale=SCALE * 0.8)
    assert main(["track", str(folder), "--scale-from-radius"]) == 0
    summary = json.loads((folder / "sedtrack" / "track.json").read_text())
    assert summary["scale_px_per_m"]["side"][0] == pytest.approx(SCALE, rel=2e-3)
    pair = read_table(folder / "sedtrack" / "pair.csv")
    # the fitted radii fix the scale to ~1e-4, i.e. 0.006 px over the 60-px distance,
    # well inside the gap requirement of 0.05 px RMS
    assert np.sqrt(np.mean((pair.gap.to_numpy() * SCALE - 0.4) ** 2)) <= 0.05


@pytest.mark.parametrize("where, name", [(".", "."), ("side", "..")])
def test_relative_folder_goes_to_its_real_name_under_out(
    tracked, tmp_path, monkeypatch, where, name
):
    # review B3/D1: ``track . -o OUT`` once wrote straight into OUT, ``..`` into OUT/..
    folder, _ = tracked
    monkeypatch.chdir(folder / where)
    out = tmp_path / "OUT"
    assert main(["track", name, "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [folder.name]
    assert (out / folder.name / "pair.csv").is_file()
    assert (out / folder.name / "track.json").is_file()


@pytest.mark.slow
def test_unwritable_output_is_reported_and_the_others_go_on(tmp_path, capsys):
    # review C1: an OSError in one folder (its output folder is a file) must not stop the rest
    make_folder(tmp_path / "lab" / "good")
    make_folder(tmp_path / "lab" / "blocked")
    out = tmp_path / "OUT"
    out.mkdir()
    (out / "blocked").write_text("a file where the output folder should go\n")
    assert main(["track", str(tmp_path / "lab"), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "blocked: failed:" in err and "Traceback" not in err
    assert (out / "good" / "pair.csv").is_file()


@pytest.mark.slow
def test_a_pinhole_camera_is_refused_not_measured_as_orthographic(tmp_path, capsys):
    folder = tmp_path / "pinhole"
    make_folder(folder)
    toml = (folder / "experiment.toml").read_text()
    (folder / "experiment.toml").write_text(
        toml.replace("[cameras.side]\n", "[cameras.side]\npinhole_distance_m = 0.5\n")
    )
    assert main(["track", str(folder)]) == 1
    assert "pinhole_distance_m" in capsys.readouterr().err
    assert not (folder / "sedtrack" / "pair.csv").exists()
