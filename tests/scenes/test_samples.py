"""`python -m sedtrack.scenes.samples` regenerates the sample folders from their scene files."""

import pytest
import tomli_w

from sedtrack.scenes import samples
from tests.scenes.conftest import make


def test_regenerates_each_scene_and_checks_the_limits(tmp_path, monkeypatch, capsys):
    (tmp_path / "a.toml").write_text(tomli_w.dumps(make(duration_s=0.05)))
    (tmp_path / "b.toml").write_text(tomli_w.dumps(make("plane", duration_s=0.5)))
    assert samples.main([str(tmp_path)]) == 0
    assert (tmp_path / "a" / "experiment.toml").exists()
    assert (tmp_path / "b" / "side").is_dir() is False  # ffv1 by default: side.mkv
    assert (tmp_path / "b" / "side.mkv").exists()
    assert "total" in capsys.readouterr().out
    monkeypatch.setattr(samples, "MAX_SAMPLE", 1000)
    with pytest.raises(ValueError, match=r"sample a is \d+ bytes, over the 1000-byte limit"):
        samples.regenerate(tmp_path)


def test_empty_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no scene files"):
        samples.regenerate(tmp_path)


def test_shipped_samples_are_within_limits():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "data_samples"
    scenes = samples.scene_files(root)
    kinds = set()
    for path in scenes:
        assert (root / path.stem / "experiment.toml").exists(), path.stem
        kinds.add(samples.read_scene(path).kind)
        assert samples.folder_size(root / path.stem) <= samples.MAX_SAMPLE
    assert kinds == {"pair", "plane", "inverted-pair"}
    assert samples.folder_size(root) <= samples.MAX_TOTAL
