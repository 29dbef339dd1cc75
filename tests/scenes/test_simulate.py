"""`sedtrack simulate` writes a whole, lossless experiment folder, and its exact truth."""

import cv2
import numpy as np
import pytest
import tomli_w

from sedtrack.cli import main
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import read_experiment
from sedtrack.files.schema import PAIR
from sedtrack.scenes.render import render_frame, scene_background, scene_discs
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import simulate
from tests.scenes.conftest import make


def _frames(path):
    if path.is_dir():
        return [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in sorted(path.glob("*.png"))]
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, frame = cap.read()
        if not ok:
            return out
        out.append(frame[..., 0] if frame.ndim == 3 else frame)


def _clean_frames(scene, name):
    spec = scene.camera(name)
    t = spec.frame_times(scene.duration_s)
    traj = scene.trajectory(t)
    bg = scene_background(scene, spec)
    shape = spec.resolution[::-1]
    return [
        np.clip(np.rint(render_frame(shape, scene_discs(scene, spec, traj, k), bg)), 0, 255).astype(
            np.uint8
        )
        for k in range(len(t))
    ]


@pytest.mark.parametrize(
    "kind, video", [("pair", "ffv1"), ("plane", "png"), ("inverted-pair", "ffv1")]
)
def test_folder_is_lossless_and_truth_is_complete(tmp_path, kind, video):
    scene = scene_from_dict(make(kind, video=video))
    out = simulate(scene, tmp_path / "exp")
    names = sorted(p.name for p in out.iterdir())
    cams = [c.name + (".mkv" if video == "ffv1" else "") for c in scene.cameras]
    assert names == sorted(
        ["experiment.toml", "truth.csv", "truth_frames.csv", "truth.json", *cams]
    )
    for cam in scene.cameras:
        got = _frames(out / (cam.name + (".mkv" if video == "ffv1" else "")))
        want = _clean_frames(scene, cam.name)
        assert len(got) == len(want)
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
    truth = read_table(out / "truth.csv")
    PAIR.validate(truth)
    times = np.unique(np.concatenate([c.frame_times(scene.duration_s) for c in scene.cameras]))
    assert np.array_equal(truth.t.to_numpy(), times)  # every instant a camera saw
    assert read_experiment(out).kind == kind
    assert not list(tmp_path.glob(".exp.*"))  # no temporary left behind


def test_existing_folder_is_refused_unless_forced(tmp_path):
    scene = scene_from_dict(make(duration_s=0.05))
    out = simulate(scene, tmp_path / "exp")
    (out / "extra.txt").write_text("mine")
    with pytest.raises(ValueError, match="exists.*--force"):
        simulate(scene, out)
    assert (out / "extra.txt").exists()
    simulate(scene, out, force=True)
    assert not (out / "extra.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp"]


def test_force_replaces_only_a_simulated_folder(tmp_path):
    """--force must never remove a folder of real experiments (inputs are never lost)."""
    scene = scene_from_dict(make(duration_s=0.05))
    real = tmp_path / "recordings"
    (real / "run1").mkdir(parents=True)
    (real / "run1" / "side.avi").write_bytes(b"precious")
    with pytest.raises(ValueError, match="not a folder `sedtrack simulate` wrote"):
        simulate(scene, real, force=True)
    assert (real / "run1" / "side.avi").read_bytes() == b"precious"


def test_lossy_codec_and_dropped_frames_act_only_when_named(tmp_path):
    doc = make(duration_s=1.0)
    doc["cameras"]["side"]["effects"] = [
        {"kind": "lossy_codec", "codec": "mp4v"},
        {"kind": "dropped_frames", "probability": 0.2},
    ]
    scene = scene_from_dict(doc)
    out = simulate(scene, tmp_path / "exp")
    side = _frames(out / "side.mp4")
    n = len(scene.camera("side").frame_times(1.0))
    assert 0 < len(side) < n  # about a fifth lost
    frames = read_table(out / "truth_frames.csv")
    kept = frames[(frames.camera == "side") & (frames.frame >= 0)]
    assert kept.frame.tolist() == list(range(len(side)))  # the file's frames, in order
    # each kept frame is the clean render at its true instant, up to the codec's loss
    traj = scene.trajectory(kept.t.to_numpy())
    spec = scene.camera("side")
    for k in (0, len(kept) // 2, len(kept) - 1):
        clean = render_frame(spec.resolution[::-1], scene_discs(scene, spec, traj, k), 20.0)
        assert np.abs(side[k].astype(float) - clean).mean() < 2.0
    top = _frames(out / "top.mkv")
    assert len(top) == n
    assert read_experiment(out).camera("side").file == "side.mp4"
    assert len(read_table(out / "truth.csv")) >= n  # the truth keeps every instant


def test_interlaced_truth_has_both_fields(tmp_path):
    doc = make(duration_s=0.1)
    doc["cameras"] = {"side": dict(doc["cameras"]["side"], effects=[{"kind": "interlacing"}])}
    scene = scene_from_dict(doc)
    out = simulate(scene, tmp_path / "exp")
    t = read_table(out / "truth.csv").t.to_numpy()
    frames = scene.camera("side").frame_times(0.1)
    assert np.allclose(t, np.sort(np.concatenate([frames, frames + 0.5 / 29.97])))
    assert read_experiment(out).camera("side").field_order == "top"


def test_command_line(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text(tomli_w.dumps(make(duration_s=0.05)))
    assert main(["simulate", str(path), "-o", str(tmp_path / "exp")]) == 0
    assert (tmp_path / "exp" / "truth.csv").exists()
    assert main(["simulate", str(path), "-o", str(tmp_path / "exp")]) == 2
    assert "--force" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    doc = make()
    doc["heavy"]["radius_m"] = -1.0
    bad.write_text(tomli_w.dumps(doc))
    assert main(["simulate", str(bad), "-o", str(tmp_path / "exp2")]) == 2
    assert "radius_m = -1.0" in capsys.readouterr().err
    assert not (tmp_path / "exp2").exists()
