"""Reading frames: any video OpenCV decodes, or a folder of images; optional fields.

Times come from the container (``CAP_PROP_POS_MSEC`` of each decoded frame), not a
nominal rate; a folder of images has no container, so its times are ``index / fps``.
Interlaced video (a camcorder's DV) can be split into its two fields, each half as
tall and half a frame period apart; a field's row ``i`` is frame row ``2 i + parity``.

Every failure raises :class:`VideoError` naming the file and the frame: a file that
cannot be opened (frame 0), a frame that cannot be decoded before the end the container
announces (a truncated or corrupt file), timestamps that run backwards.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp", ".pgm")


class VideoError(ValueError):
    """A video or frame folder that cannot be read; the message names file and frame."""


@dataclass(frozen=True)
class Frame:
    """One grey image: stream index, time (s), image, and where its rows sit.

    ``index`` counts frames (or fields) from 0 in the order read; a field's row ``i``
    is frame row ``row_step * i + parity`` (``row_step`` 1 and ``parity`` 0 for a
    whole frame).
    """

    index: int
    t: float
    image: np.ndarray
    parity: int = 0
    row_step: int = 1


def _grey(img: np.ndarray, weights=None) -> np.ndarray:
    """The luma (``cv2.COLOR_BGR2GRAY``), or with ``weights`` (blue, green, red) their
    combination as float32 (:mod:`~sedtrack.tracking.colour`)."""
    if img.ndim == 2:
        return img
    if img.shape[2] == 1:
        return img[:, :, 0]
    if weights is None:
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    out = cv2.transform(img[:, :, :3].astype(np.float32), np.asarray([weights], np.float32))
    return out if out.ndim == 2 else out[:, :, 0]


def image_files(folder: Path) -> list[Path]:
    """The image files of a frame folder, in name order."""
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)


def frame_count(path) -> int:
    """Frames the container (or folder) announces; 0 when unknown."""
    path = Path(path)
    if path.is_dir():
        return len(image_files(path))
    cap = cv2.VideoCapture(str(path))
    try:
        return max(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), 0) if cap.isOpened() else 0
    finally:
        cap.release()


def _from_folder(path: Path, fps: float | None) -> Iterator[tuple[float, np.ndarray]]:
    files = image_files(path)
    if not files:
        raise VideoError(f"{path}: frame 0: no image files ({', '.join(IMAGE_SUFFIXES)})")
    if not fps or fps <= 0:
        raise VideoError(f"{path}: a folder of frames needs the frame rate (fps > 0)")
    for i, f in enumerate(files):
        img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise VideoError(f"{f}: frame {i}: cannot be decoded as an image")
        yield i / fps, img


def _open(path: Path) -> cv2.VideoCapture:
    """The video, decoded in one thread where the backend allows it: the reading thread
    of :func:`read_frames` runs beside the tracking, and the decoder's own threads only
    compete with it for the cores (the decoded frames are the same)."""
    cap = cv2.VideoCapture(str(path), cv2.CAP_ANY, [cv2.CAP_PROP_N_THREADS, 1])
    return cap if cap.isOpened() else cv2.VideoCapture(str(path))


def _from_video(path: Path) -> Iterator[tuple[float, np.ndarray]]:
    if not path.is_file():
        raise VideoError(f"{path}: frame 0: no such file")
    cap = _open(path)
    if not cap.isOpened():
        raise VideoError(f"{path}: frame 0: cannot be opened as a video (corrupt or truncated?)")
    announced = max(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), 0)
    i, last = 0, -np.inf
    try:
        while True:
            ok, img = cap.read()
            if not ok:
                if i == 0 or i < announced:
                    raise VideoError(
                        f"{path}: frame {i}: cannot be decoded; the container announces "
                        f"{announced} frames (truncated or corrupt file?)"
                    )
                return
            t = cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0
            if not t > last:
                raise VideoError(f"{path}: frame {i}: timestamp {t} s does not increase")
            last = t
            yield t, img
            i += 1
    finally:
        cap.release()


def frame_period(path) -> float:
    """Nominal frame period (s) from the container, NaN when unknown."""
    cap = cv2.VideoCapture(str(path))
    try:
        fps = cap.get(cv2.CAP_PROP_FPS) if cap.isOpened() else 0.0
    finally:
        cap.release()
    return 1.0 / fps if fps > 0 else np.nan


def read_frames(
    path,
    fps: float | None = None,
    fields: str | None = None,
    prefetch: int = 8,
    weights: tuple[float, float, float] | None = None,
) -> Iterator[Frame]:
    """Grey frames (or fields) of a video file or image folder, with their times.

    Parameters
    ----------
    path : path-like
        Video file, or folder of image files (read in name order).
    fps : float, optional
        Frame rate of a folder of images (required for one); for a video it only
        sets the field spacing when the container does not state its rate.
    fields : {None, "top", "bottom"}
        Split interlaced frames into fields, the named one first in time.
    prefetch : int
        Frames decoded ahead in a background thread (0: decode in the caller).
    weights : (blue, green, red), optional
        The colour channels' weights of a grey frame (float32); default the luma
        (uint8, ``cv2.COLOR_BGR2GRAY``).
    """
    path = Path(path)
    if fields not in (None, "top", "bottom"):
        raise ValueError(f"fields: must be None, 'top' or 'bottom', got {fields!r}")
    source = _from_folder(path, fps) if path.is_dir() else _from_video(path)
    if fields is not None:
        period = 1.0 / fps if fps else (np.nan if path.is_dir() else frame_period(path))
        if not np.isfinite(period):
            raise VideoError(f"{path}: frame 0: the frame rate is needed to split fields")
    grey_source = ((t, _grey(img, weights)) for t, img in source)  # in the reading thread too
    stream = _prefetched(grey_source, prefetch) if prefetch > 0 else grey_source
    k = 0
    for t, grey in stream:
        if fields is None:
            yield Frame(k, t, grey)
            k += 1
            continue
        first = 0 if fields == "top" else 1
        for j, parity in enumerate((first, 1 - first)):
            yield Frame(k, t + 0.5 * period * j, grey[parity::2], parity, 2)
            k += 1


_END = object()


def _prefetched(source: Iterator, depth: int) -> Iterator:
    """Run ``source`` in a thread (OpenCV decodes without the GIL), ``depth`` items ahead."""
    q: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def work():
        try:
            for item in source:
                while not stop.is_set():
                    try:
                        q.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    return
            q.put(_END)
        except BaseException as err:  # handed to the consumer, re-raised there
            q.put(err)

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    try:
        while True:
            item = q.get()
            if item is _END:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        thread.join(timeout=5)


@dataclass(frozen=True)
class Clip:
    """What the container says of a video (or a frame folder): the decoded frame size
    (width, height, after any rotation the container asks for, which OpenCV applies),
    the nominal frame rate (0 unknown), the frames announced (0 unknown) and whether
    the frames are in colour."""

    size: tuple[int, int]
    fps: float
    count: int
    colour: bool


def clip_info(path) -> Clip:
    """The :class:`Clip` of ``path``, from its first frame (VideoError if none)."""
    path = Path(path)
    if path.is_dir():
        files = image_files(path)
        if not files:
            raise VideoError(f"{path}: frame 0: no image files ({', '.join(IMAGE_SUFFIXES)})")
        img = cv2.imread(str(files[0]), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise VideoError(f"{files[0]}: frame 0: cannot be decoded as an image")
        return Clip((img.shape[1], img.shape[0]), 0.0, len(files), _is_colour(img))
    if not path.is_file():
        raise VideoError(f"{path}: frame 0: no such file")
    cap = cv2.VideoCapture(str(path))
    try:
        ok, img = cap.read() if cap.isOpened() else (False, None)
        if not ok:
            raise VideoError(f"{path}: frame 0: cannot be decoded (corrupt or truncated?)")
        fps = cap.get(cv2.CAP_PROP_FPS)
        count = max(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), 0)
    finally:
        cap.release()
    return Clip((img.shape[1], img.shape[0]), fps if fps > 0 else 0.0, count, _is_colour(img))


def _is_colour(img: np.ndarray) -> bool:
    """Frames whose channels differ (a grey video decodes to three equal channels)."""
    if img.ndim == 2 or img.shape[2] == 1:
        return False
    return bool(np.any(img[:, :, 0] != img[:, :, 1]) or np.any(img[:, :, 1] != img[:, :, 2]))


def sample_frames(path, indices, fps: float | None = None) -> list[tuple[int, np.ndarray]]:
    """The frames (index, BGR or grey image as decoded) at sorted ``indices``, read in
    one pass (frames between are decoded, ``grab``, but not converted)."""
    path = Path(path)
    want = sorted(set(int(i) for i in indices))
    if path.is_dir():
        files = image_files(path)
        out = []
        for i in want:
            if i < len(files):
                img = cv2.imread(str(files[i]), cv2.IMREAD_UNCHANGED)
                if img is None:
                    raise VideoError(f"{files[i]}: frame {i}: cannot be decoded as an image")
                out.append((i, img))
        return out
    cap = _open(path)
    if not cap.isOpened():
        raise VideoError(f"{path}: frame 0: cannot be opened as a video (corrupt or truncated?)")
    out, i = [], 0
    try:
        for j in want:
            while i < j:
                if not cap.grab():
                    return out
                i += 1
            ok, img = cap.read()
            if not ok:
                return out
            out.append((j, img))
            i += 1
    finally:
        cap.release()
    return out
