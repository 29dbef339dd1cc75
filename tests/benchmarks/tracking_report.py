"""Tracking: method against error against time → ``reports/accuracy/tracking.md``.

Run ``python -m tests.benchmarks.tracking_report [reports]``; ``test_tracking_bench.py``
times the same functions under pytest-benchmark.  Two studies, one run, one machine:

* Centre error and time per frame of three locators on the same exactly drawn frames
  (tests/tracking/frames.py: radius 30 px, contrast 160, noise 5, striped markers),
  isolated and touching (gap 0.3 px): ours (:func:`sedtrack.tracking.locate`),
  ``cv2.HoughCircles`` (HOUGH_GRADIENT_ALT, its sub-pixel variant) and
  ``trackpy.locate`` when the ``bench`` extra is installed.
* Whole-pipeline speed (decode, locate, link, markers) as a ratio to bare decoding
  (``cv2.VideoCapture.read``) of the same MPEG-4 (mp4v) 640 x 480 file, each the best
  of several interleaved rounds so that load from other processes hits both alike.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from sedtrack.tracking.locate import locate
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import read_frames
from tests.tracking.frames import Disc, draw, pair_sequence

N_VIDEO = 300
N_STILL = 20
SHAPE = (480, 640)

try:  # the `bench` extra
    import trackpy
except ImportError:  # pragma: no cover - depends on the environment
    trackpy = None


def make_video(path: Path) -> np.ndarray:
    """The benchmark video (mp4v, 640 x 480, 300 frames of a rolling striped pair)."""
    frames, truth = pair_sequence(N_VIDEO, gap=0.4, noise=3.0, shape=SHAPE, seed=1)
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, SHAPE[::-1])
    for f in frames:
        vw.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    vw.release()
    return truth


def still_frames(gap: float, seed: int = 0):
    """Frames of two striped discs (radius 30, noise 5) at random sub-pixel positions."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(N_STILL):
        x1, y1 = 250 + rng.random(), 200 + rng.random()
        a = rng.uniform(-np.pi, np.pi)
        x2, y2 = x1 + (60 + gap) * np.cos(a), y1 + (60 + gap) * np.sin(a)
        discs = [Disc(x1, y1, 30, 200, "stripe", rng.uniform(0, 180)),
                 Disc(x2, y2, 30, 200, "stripe", rng.uniform(0, 180))]
        out.append((draw(SHAPE, discs, 40, 5.0, 100 + k), np.array([[x1, y1], [x2, y2]])))
    return out


def bare_decode(path: Path) -> int:
    """Frames decoded by OpenCV alone."""
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


def pipeline(path: Path):
    """The whole per-camera pipeline on ``path``: its tracks table."""
    return track_view(read_frames(path), ViewSettings(radius_px=30.0))


def ours(frame):
    return locate(frame, 30.0)[["x", "y"]].to_numpy()


def hough(frame):
    c = cv2.HoughCircles(frame, cv2.HOUGH_GRADIENT_ALT, dp=1.0, minDist=40, param1=100,
                         param2=0.8, minRadius=25, maxRadius=35)
    return np.full((2, 2), np.nan) if c is None else c[0, :2, :2].astype(float)


def trackpy_locate(frame):
    f = trackpy.locate(frame, 61, minmass=1e4, topn=2)
    return f[["x", "y"]].to_numpy(float) if len(f) else np.full((2, 2), np.nan)


METHODS = {"ours (sedtrack.tracking.locate)": ours, "cv2.HoughCircles (GRADIENT_ALT)": hough}
if trackpy is not None:
    METHODS["trackpy.locate (diameter 61)"] = trackpy_locate


def _error(got, truth):
    got = np.asarray(got, float).reshape(-1, 2)
    if len(got) < 2:
        got = np.vstack([got, np.full((2 - len(got), 2), np.nan)])
    got = got[:2]
    e1 = np.nansum((got - truth) ** 2, axis=1)
    e2 = np.nansum((got[::-1] - truth) ** 2, axis=1)
    best = got if e1.sum() <= e2.sum() else got[::-1]
    return best - truth


def method_table(frames):
    """{method: (centre RMS px, worst px, found fraction, ms per frame)}."""
    out = {}
    for name, fn in METHODS.items():
        fn(frames[0][0])  # warm-up
        t0 = time.perf_counter()
        errs = [_error(fn(f), truth) for f, truth in frames]
        dt = (time.perf_counter() - t0) / len(frames)
        e = np.array(errs)
        found = np.isfinite(e).all(axis=2).mean()
        rms = float(np.sqrt(np.nanmean(e ** 2) * 2)) if found else np.nan
        out[name] = (rms, float(np.nanmax(np.hypot(e[..., 0], e[..., 1]))), found, 1e3 * dt)
    return out


def speed(path: Path, rounds: int = 3):
    """Best-of-``rounds`` seconds of bare decoding, of the whole pipeline, and of the
    pipeline on frames already decoded (tracking alone), interleaved."""
    decoded = list(read_frames(path))
    bare, full, alone = [], [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        bare_decode(path)
        bare.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        tracks = pipeline(path)
        full.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        track_view(decoded, ViewSettings(radius_px=30.0))
        alone.append(time.perf_counter() - t0)
    return min(bare), min(full), min(alone), tracks


def pipeline_error(tracks, truth) -> float:
    """Centre RMS (px, per coordinate) of the pipeline's tracks against the truth."""
    errs = []
    for _, g in tracks.groupby("track"):
        g = g.sort_values("frame")
        xy = g[["x_px", "y_px"]].to_numpy()
        t = truth[g.frame.to_numpy()]
        e = min((xy - t[:, 0:2], xy - t[:, 2:4]), key=lambda d: np.nanmean(d ** 2))
        errs.append(e)
    return float(np.sqrt(np.nanmean(np.square(np.concatenate(errs)))))


def main(reports: Path) -> Path:
    tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"sedtrack_bench_{os.getpid()}.mp4"
    truth = make_video(tmp)
    try:
        load = os.getloadavg()[0]
        t_bare, t_full, t_alone, tracks = speed(tmp)
        n = bare_decode(tmp)
        err_video = pipeline_error(tracks, truth)
    finally:
        tmp.unlink(missing_ok=True)
    tables = {gap: method_table(still_frames(gap)) for gap in (25.0, 0.3)}
    lines = [
        "## Tracking: centre error against time, and the pipeline against bare decoding",
        "",
        f"Generated by `python -m tests.benchmarks.tracking_report` on {platform.machine()} "
        f"with {os.cpu_count()} cores shared with other work (load average {load:.1f} when "
        f"the timing began), Python {platform.python_version()}, OpenCV "
        f"{cv2.__version__}.  Do not edit.",
        "",
        "### Locators on the same frames",
        "",
        f"{N_STILL} frames of 640 x 480 each: two striped discs of radius 30 px, contrast "
        "160 grey levels, Gaussian noise 5, random sub-pixel centres and directions, drawn "
        "with exact area coverage (tests/tracking/frames.py).  RMS is per coordinate; "
        "'found' the fraction of spheres reported.",
        "",
        "| method | discs | centre RMS (px) | worst (px) | found | ms / frame | time vs ours |",
        "|---|---|---|---|---|---|---|",
    ]
    for gap, table in tables.items():
        ref = table["ours (sedtrack.tracking.locate)"][3]
        label = "apart (gap 25 px)" if gap > 1 else "touching (gap 0.3 px)"
        for name, (rms, worst, found, ms) in table.items():
            lines.append(f"| {name} | {label} | {rms:.4f} | {worst:.3f} | {found:.2f} | "
                         f"{ms:.2f} | {ms / ref:.2f} |")
    if trackpy is None:
        lines += ["", "trackpy is not installed (it is the `bench` extra: "
                  "`pip install -e '.[bench]'`), so its row is missing from this run."]
    lines += [
        "",
        "### Whole pipeline against bare decoding of the same file",
        "",
        f"{n} frames of MPEG-4 Part 2 (mp4v) 640 x 480 (a rolling striped pair, radius "
        "30 px, gap 0.4 px, noise 3).  Pipeline = decode in a read-ahead thread, grey, "
        "locate or refine, link, marker angles.  Best of 3 interleaved rounds each.",
        "",
        "| step | frames / s | ratio to bare decoding |",
        "|---|---|---|",
        f"| bare decoding (cv2.VideoCapture.read) | {n / t_bare:.0f} | 1.00 |",
        f"| whole pipeline | {n / t_full:.0f} | {t_bare / t_full:.2f} |",
        f"| tracking alone (frames decoded beforehand) | {n / t_alone:.0f} | "
        f"{t_bare / t_alone:.2f} |",
        "",
        f"Centre RMS of the pipeline on this lossy file: {err_video:.4f} px per coordinate "
        "(mp4v's compression, not the fit, dominates; lossless input gives the accuracies "
        "of the first table).  The issue asks for a whole-pipeline ratio of at least 0.50"
        f": {'met' if t_bare / t_full >= 0.5 else 'not met'} in this run.  Whole-frame "
        "search (the first table's ms / frame) runs only on the first frame and when "
        "re-fitting from the predicted circles fails; every other frame is a re-fit.",
    ]
    out = reports / "accuracy" / "tracking.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return out


if __name__ == "__main__":
    print(main(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
