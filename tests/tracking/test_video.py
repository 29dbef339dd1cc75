"""Reading video and frame folders; errors that name the file and the frame."""

import cv2
import numpy as np
import pytest

from sedtrack.tracking.video import VideoError, frame_count, read_frames


def _write(path, n=20, fourcc="MJPG", fps=29.97, shape=(48, 64)):
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, shape[::-1])
    assert vw.isOpened()
    for i in range(n):
        vw.write(cv2.cvtColor(np.full(shape, 10 * i % 250, np.uint8), cv2.COLOR_GRAY2BGR))
    vw.release()
    return path


@pytest.mark.parametrize("prefetch", [0, 4])
def test_times_come_from_the_container(tmp_path, prefetch):
    path = _write(tmp_path / "v.avi")
    frames = list(read_frames(path, prefetch=prefetch))
    assert len(frames) == frame_count(path) == 20
    t = np.array([f.t for f in frames])
    np.testing.assert_allclose(t, np.arange(20) / 29.97, atol=1e-6)  # AVI: exact rate
    assert frames[3].image.ndim == 2 and frames[3].image.dtype == np.uint8


def test_fields_split_with_half_frame_times(tmp_path):
    path = _write(tmp_path / "v.avi", n=4)
    fields = list(read_frames(path, fields="bottom"))
    assert [f.parity for f in fields[:2]] == [1, 0] and fields[0].row_step == 2
    assert fields[1].t - fields[0].t == pytest.approx(0.5 / 29.97, rel=1e-6)
    assert fields[0].image.shape == (24, 64)


def test_truncated_video_names_file_and_frame(tmp_path):
    path = _write(tmp_path / "v.avi", n=40)
    data = path.read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(VideoError, match=r"cut\.avi: frame \d+: cannot be decoded"):
        list(read_frames(cut))


def test_unreadable_video_names_file_and_frame_zero(tmp_path):
    junk = tmp_path / "side.mp4"
    junk.write_bytes(np.random.default_rng(0).bytes(4000))
    with pytest.raises(VideoError, match=r"side\.mp4: frame 0"):
        list(read_frames(junk))
    with pytest.raises(VideoError, match=r"missing\.mkv: frame 0: no such file"):
        list(read_frames(tmp_path / "missing.mkv"))


def test_frame_folder_with_a_corrupt_image(tmp_path):
    folder = tmp_path / "side"
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f"{i:06d}.png"), np.full((16, 16), i, np.uint8))
    frames = list(read_frames(folder, fps=25.0))
    assert [f.t for f in frames] == [0.0, 0.04, 0.08]
    (folder / "000003.png").write_bytes(b"not a png")
    with pytest.raises(VideoError, match=r"000003\.png: frame 3"):
        list(read_frames(folder, fps=25.0))
    with pytest.raises(VideoError, match="frame rate"):
        list(read_frames(folder))
