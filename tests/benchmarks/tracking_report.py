"""Tracking: method against error against time → ``reports/accuracy/tracking.md``.

Run ``python -m tests.benchmarks.tracking_report [reports] [--baseline ROOT]``;
``test_tracking_bench.py`` times the same functions under pytest-benchmark.  Two studies,
one run, one machine:

* Centre error and time per frame of three locators on the same exactly drawn frames
  (tests/tracking/frames.py: radius 30 px, contrast 160, noise 5, striped markers),
  isolated and touching (gap 0.3 px): ours (:func:`sedtrack.tracking.locate`),
  ``cv2.HoughCircles`` (HOUGH_GRADIENT_ALT, its sub-pixel variant) and
  ``trackpy.locate`` when the ``bench`` extra is installed.
* Whole-pipeline speed (decode, locate, link, markers) as a ratio to bare decoding
  (``cv2.VideoCapture.read``) of the same MPEG-4 (mp4v) 640 x 480 file, each the best
  of several interleaved rounds so that load from other processes hits both alike;
  with ``--baseline ROOT`` the pipeline of another checkout (the code before a change)
  is timed in the same run, its rounds interleaved with ours.
* :func:`sedtrack.tracking.locate` on one frame of the touching-pair fixture
  (tests/benchmarks/locate_fixture.py): its time and centre error against the whole
  search (:func:`sedtrack.tracking.locate.find_discs`, which was ``locate``'s only
  route before the quick one and is still what a clip's whole-frame searches run),
  rounds interleaved in one process.
* ``sedtrack track`` on data_samples/pair_camcorder against its truth: top-view
  identities, the synchronisation offset, the pair table's errors.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sedtrack.files.columns import read_table
from sedtrack.files.quality import Quality
from sedtrack.tracking.locate import as_frame, find_discs, locate, quick_discs
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.run import track_folder
from sedtrack.tracking.video import read_frames
from tests.benchmarks import locate_fixture
from tests.tracking.frames import Disc, draw, pair_sequence
from tests.tracking.sample_truth import SAMPLE, misnamed, top_truth, true_offset

N_VIDEO = 300
ROOT = Path(__file__).resolve().parents[2]  # this checkout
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
        discs = [
            Disc(x1, y1, 30, 200, "stripe", rng.uniform(0, 180)),
            Disc(x2, y2, 30, 200, "stripe", rng.uniform(0, 180)),
        ]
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
    c = cv2.HoughCircles(
        frame,
        cv2.HOUGH_GRADIENT_ALT,
        dp=1.0,
        minDist=40,
        param1=100,
        param2=0.8,
        minRadius=25,
        maxRadius=35,
    )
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
        rms = float(np.sqrt(np.nanmean(e**2) * 2)) if found else np.nan
        out[name] = (rms, float(np.nanmax(np.hypot(e[..., 0], e[..., 1]))), found, 1e3 * dt)
    return out


def whole_search(frame):
    """The whole search of one frame (``locate`` before its quick route): a DataFrame."""
    return as_frame(find_discs(frame, locate_fixture.RADIUS))


def quick_locate(frame):
    """:func:`locate` as a user calls it on one frame."""
    return locate(frame, locate_fixture.RADIUS)


ONE_FRAME = {"locate (quick route, whole search where it declines)": quick_locate}
ONE_FRAME_BASE = "whole search (find_discs: locate before this change)"
ONE_FRAME[ONE_FRAME_BASE] = whole_search


def one_frame_study(rounds: int = 5) -> dict:
    """Per method: best-of-``rounds`` CPU and wall ms per frame over the fixture's
    frames (each round times every method over all frames, methods interleaved) and
    the centre RMS (px, per coordinate) at each noise level; and how many frames the
    quick route answered itself."""
    load = os.getloadavg()[0]
    fx = locate_fixture.load()
    frames = fx["frames"].reshape(-1, *locate_fixture.SHAPE)
    truth = fx["truth"].reshape(-1, 2, 2)
    per_noise = len(fx["frames"][0])
    cpu = {name: [] for name in ONE_FRAME}
    wall = {name: [] for name in ONE_FRAME}
    errs = {}
    for fn in ONE_FRAME.values():
        fn(frames[0])  # warm-up
    for _ in range(rounds):
        for name, fn in ONE_FRAME.items():
            w0, c0 = time.perf_counter(), time.process_time()
            got = [fn(f) for f in frames]
            cpu[name].append((time.process_time() - c0) / len(frames))
            wall[name].append((time.perf_counter() - w0) / len(frames))
            errs[name] = np.array(
                [_error(g[["x", "y"]].to_numpy(), t) for g, t in zip(got, truth, strict=True)]
            )
    answered = sum(quick_discs(f, locate_fixture.RADIUS) is not None for f in frames)
    out = {"answered": answered, "frames": len(frames), "noise": fx["noise"], "methods": {}}
    out["load"] = load
    for name in ONE_FRAME:
        e = errs[name].reshape(len(fx["noise"]), per_noise, 2, 2)
        rms = [float(np.sqrt(np.nanmean(e[i] ** 2))) for i in range(len(fx["noise"]))]
        worst = [float(np.nanmax(np.hypot(e[i, ..., 0], e[i, ..., 1]))) for i in range(len(e))]
        out["methods"][name] = (1e3 * min(cpu[name]), 1e3 * min(wall[name]), rms, worst)
    return out


def one_frame_lines(study: dict, rounds: int) -> list[str]:
    """The lines of the one-frame section."""
    base = study["methods"][ONE_FRAME_BASE]
    noises = ", ".join(f"{n:g}" for n in study["noise"])
    lines = [
        "",
        "### One frame: locate on touching pairs",
        "",
        f"The fixture tests/benchmarks/fixtures/touching_pair.npz "
        f"({study['frames']} frames, tests/benchmarks/locate_fixture.py): 360 x 240, two "
        "shaded, striped spheres of radius 30 px 1 px apart, sharp, noise "
        f"{noises} grey levels (half the frames each).  Both methods run in this process, "
        f"their rounds interleaved; best of {rounds} rounds (load average "
        f"{study['load']:.1f} when they began).  RMS per coordinate, against the centres "
        "drawn.",
        "",
        "| method | CPU ms / frame | wall ms / frame | speed-up (CPU) | "
        + " | ".join(f"centre RMS, noise {n:g} (px)" for n in study["noise"])
        + " | "
        + " | ".join(f"worst, noise {n:g} (px)" for n in study["noise"])
        + " |",
        "|---|---|---|---|" + "---|" * (2 * len(study["noise"])),
    ]
    for name, (cpu, wall, rms, worst) in study["methods"].items():
        lines.append(
            f"| {name} | {cpu:.2f} | {wall:.2f} | {base[0] / cpu:.2f} | "
            + " | ".join(f"{v:.4f}" for v in rms)
            + " | "
            + " | ".join(f"{v:.4f}" for v in worst)
            + " |"
        )
    quick = study["methods"][next(iter(ONE_FRAME))][0]
    lines += [
        "",
        f"The quick route answered {study['answered']} of {study['frames']} frames itself; "
        "the others went on to the whole search (their time is in the first row).  The "
        f"issue asks for at least 3x and at most 5 ms a frame: {base[0] / quick:.1f}x "
        f"({'met' if base[0] / quick >= 3 else 'not met'}), {quick:.1f} ms CPU "
        f"({'met' if quick <= 5 else 'not met'}) in this run.",
    ]
    return lines


#: One round of the speed study in a fresh process, for the sedtrack found at
#: ``sys.argv[1]`` (this checkout, or an older one to compare with): (wall, CPU)
#: seconds of bare decoding, of the whole pipeline and of tracking alone (frames
#: decoded beforehand), as JSON.  Only public API that every version has.
_ROUND = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import cv2
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import read_frames
from sedtrack.files.columns import read_table
path = sys.argv[2]

def bare():
    cap = cv2.VideoCapture(path)
    while cap.read()[0]:
        pass
    cap.release()

decoded = list(read_frames(path))
steps = {"bare": bare,
         "full": lambda: track_view(read_frames(path), ViewSettings(radius_px=30.0)),
         "alone": lambda: track_view(decoded, ViewSettings(radius_px=30.0))}
out = {}
for name, step in steps.items():
    w0, c0 = time.perf_counter(), time.process_time()
    step()
    out[name] = (time.perf_counter() - w0, time.process_time() - c0)
print(json.dumps(out))
"""


def _round(root: Path, path: Path) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _ROUND, str(root), str(path)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def speed(path: Path, rounds: int = 3, baseline: Path | None = None) -> dict:
    """Best-of-``rounds`` (wall, CPU) seconds of bare decoding, the whole pipeline and
    tracking alone, each round in a fresh process: {"ours": {step: (wall, CPU)}}, and
    with ``baseline`` (the root of another checkout) {"baseline": ...} too, its rounds
    interleaved with ours so that load from other processes hits both alike.  CPU time
    (the process, all threads) is less moved by other processes' load than the wall
    clock on a shared machine."""
    roots = {"ours": ROOT} | ({"baseline": Path(baseline)} if baseline else {})
    runs = {name: [] for name in roots}
    for _ in range(rounds):
        for name, root in roots.items():
            runs[name].append(_round(root, path))
    return {
        name: {step: tuple(min(r[step][i] for r in rs) for i in (0, 1)) for step in rs[0]}
        for name, rs in runs.items()
    }


def pipeline_error(tracks, truth) -> float:
    """Centre RMS (px, per coordinate) of the pipeline's tracks against the truth."""
    errs = []
    for _, g in tracks.groupby("track"):
        g = g.sort_values("frame")
        xy = g[["x_px", "y_px"]].to_numpy()
        t = truth[g.frame.to_numpy()]
        e = min((xy - t[:, 0:2], xy - t[:, 2:4]), key=lambda d: np.nanmean(d**2))
        errs.append(e)
    return float(np.sqrt(np.nanmean(np.square(np.concatenate(errs)))))


def camcorder_study() -> list[str]:
    """Lines of the pair_camcorder section (empty when the sample is not there)."""
    if not (SAMPLE / "experiment.toml").exists():
        return []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = track_folder(SAMPLE, tmp, progress=False, force=True)
        seconds = time.perf_counter() - t0
        tracks = read_table(Path(tmp) / SAMPLE.name / "tracks.csv")
        pair = read_table(Path(tmp) / SAMPLE.name / "pair.csv")
    top = top_truth(tracks)
    undecided = (top.quality & int(Quality.IDENTITY)) > 0
    located = np.isfinite(top.x_px)
    wrong = int((misnamed(top) & ~undecided).sum())
    period = 1 / 29.97
    tau, true = summary["time_offset_fit_s"], true_offset(top)
    truth = read_table(SAMPLE / "truth.csv").drop_duplicates("t").sort_values("t")
    m = pd.merge_asof(
        pair.sort_values("t"),
        truth,
        on="t",
        suffixes=("", "_true"),
        direction="nearest",
        tolerance=1e-3,
    )  # mp4 times: ms-rounded
    clean = (m.quality & ~int(Quality.CONTACT)) == 0
    scale = 5400.0  # side camera column px per metre (pixel aspect 0.9)
    rms = {
        c: float(np.sqrt(np.mean(((m[c] - m[c + "_true"]) * scale)[clean] ** 2)))
        for c in ("x1", "z1", "x2", "z2", "gap")
    }
    theta = float(np.sqrt(np.mean(np.degrees(m.theta - m.theta_true)[clean] ** 2)))
    depth = (m.quality & int(Quality.DEPTH)) > 0
    n_frames = sum(summary["frames"].values())
    return [
        "",
        "### The camcorder sample (data_samples/pair_camcorder), tracked whole",
        "",
        "Shaded, blurred, interlaced (fields), pixel aspect 0.9, mp4v; the top camera "
        "20 ms late and dropping a frame that its constant-rate timestamps hide.  Seen "
        "from above the spheres overlap for most of the run.  Truth: truth.csv and "
        "truth_frames.csv (every frame's true instant).",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| top-view rows located | {int(located.sum())} of {len(top)} |",
        f"| located top rows named the sphere they are further from | {wrong} "
        f"({int((undecided & located).sum())} more flagged IDENTITY) |",
        f"| time offset from x, beyond experiment.toml's | {tau * 1e3:.1f} ms |",
        f"| true offset (median over frames) | {true * 1e3:.1f} ms |",
        f"| offset error | {(tau - true) * 1e3:+.1f} ms = {(tau - true) / period:+.2f} frame |",
        f"| pair rows unflagged (CONTACT aside) | {clean.mean():.1%} of {len(m)} |",
        "| centre RMS x1, z1, x2, z2 (side px) | "
        + ", ".join(f"{rms[c]:.3f}" for c in ("x1", "z1", "x2", "z2"))
        + " |",
        f"| gap RMS (side px) | {rms['gap']:.3f} |",
        f"| theta RMS | {theta:.3f} deg |",
        f"| DEPTH rows (a top sphere hidden or unsampled): theta, gap in the run's plane "
        f"| {int(depth.sum())} |",
        f"| sedtrack track, whole folder | {n_frames / seconds:.0f} frames or fields / s "
        f"({seconds:.1f} s) |",
        "",
        "Top-view names come from the side view through x after synchronisation "
        "(sedtrack/tracking/crossview.py); the offset leaves out discs overlapping "
        "another deeper than half a radius (beyond 3/4 of a radius the front disc's x is "
        "biased by the shading of the disc behind, 0.1-0.4 px here; below, 0.03 px RMS).",
    ]


def speed_lines(times: dict, n: int, label: str | None) -> list[str]:
    """The rows of the pipeline-against-decoding table (and, with a baseline, how much
    faster the whole pipeline and tracking alone are now)."""
    names = {"ours": "this code"} | ({"baseline": label} if "baseline" in times else {})
    steps = {
        "bare": "bare decoding (cv2.VideoCapture.read)",
        "full": "whole pipeline",
        "alone": "tracking alone (frames decoded beforehand)",
    }
    lines = [
        "| code | step | frames / s (wall) | ratio to bare decoding (wall) | ratio (CPU time) |",
        "|---|---|---|---|---|",
    ]
    for key, name in names.items():
        t = times[key]
        for step, what in steps.items():
            lines.append(
                f"| {name} | {what} | {n / t[step][0]:.0f} | "
                f"{t['bare'][0] / t[step][0]:.2f} | {t['bare'][1] / t[step][1]:.2f} |"
            )
    if "baseline" in times:
        b, o = times["baseline"], times["ours"]
        lines += [
            "",
            "Speed-up over the baseline, same run: whole pipeline "
            f"{b['full'][0] / o['full'][0]:.2f}x (wall), {b['full'][1] / o['full'][1]:.2f}x "
            f"(CPU); tracking alone {b['alone'][0] / o['alone'][0]:.2f}x (wall), "
            f"{b['alone'][1] / o['alone'][1]:.2f}x (CPU).",
        ]
    return lines


def main(
    reports: Path, baseline: Path | None = None, label: str | None = None, rounds: int = 3
) -> Path:
    tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"sedtrack_bench_{os.getpid()}.mp4"
    truth = make_video(tmp)
    try:
        load = os.getloadavg()[0]
        times = speed(tmp, rounds, baseline)
        n = bare_decode(tmp)
        err_video = pipeline_error(pipeline(tmp), truth)
    finally:
        tmp.unlink(missing_ok=True)
    t_bare, t_full = times["ours"]["bare"], times["ours"]["full"]
    tables = {gap: method_table(still_frames(gap)) for gap in (25.0, 0.3)}
    one_frame = one_frame_study(rounds)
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
        case = "apart (gap 25 px)" if gap > 1 else "touching (gap 0.3 px)"
        for name, (rms, worst, found, ms) in table.items():
            lines.append(
                f"| {name} | {case} | {rms:.4f} | {worst:.3f} | {found:.2f} | "
                f"{ms:.2f} | {ms / ref:.2f} |"
            )
    if trackpy is None:
        lines += [
            "",
            "trackpy is not installed (it is the `bench` extra: "
            "`pip install -e '.[bench]'`), so its row is missing from this run.",
        ]
    lines += (
        [
            "",
            "### Whole pipeline against bare decoding of the same file",
            "",
            f"{n} frames of MPEG-4 Part 2 (mp4v) 640 x 480 (a rolling striped pair, radius "
            "30 px, gap 0.4 px, noise 3).  Pipeline = decode (one decoder thread) and grey in a "
            "read-ahead thread, locate or refine, link, marker angles.  Each round runs bare "
            "decoding, the whole pipeline and tracking alone in a fresh process; best of "
            f"{rounds} rounds each"
            + (", the baseline's rounds interleaved with ours." if baseline else "."),
            "",
            *speed_lines(times, n, label or (str(baseline) if baseline else None)),
            "",
            f"Centre RMS of the pipeline on this lossy file: {err_video:.4f} px per coordinate "
            "(mp4v's compression, not the fit, dominates; lossless input gives the accuracies "
            "of the first table).  The issue asks for a whole-pipeline ratio of at least 0.50"
            f" (wall clock): {'met' if t_bare[0] / t_full[0] >= 0.5 else 'not met'} in this "
            "run.  Whole-frame "
            "search (the first table's ms / frame) runs only on the first frame and when "
            "re-fitting from the predicted circles fails; every other frame is a re-fit.",
        ]
        + one_frame_lines(one_frame, rounds)
        + camcorder_study()
    )
    out = reports / "accuracy" / "tracking.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", nargs="?", default="reports", type=Path)
    parser.add_argument(
        "--baseline",
        type=Path,
        help="root of another checkout whose pipeline is timed beside this one",
    )
    parser.add_argument("--label", help="how the report names the baseline")
    parser.add_argument("--rounds", type=int, default=3)
    a = parser.parse_args()
    print(main(a.reports, a.baseline, a.label, a.rounds))
