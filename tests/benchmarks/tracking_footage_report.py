"""Tracking on recorded footage: each new stage's cost beside its accuracy →
``reports/accuracy/tracking_footage.md``.

Run ``python -m tests.benchmarks.tracking_footage_report [reports] [--baseline REF]``
(``REF`` a git revision of this repository, ``main`` by default: "today's pipeline",
exported with ``git archive`` and timed in the same run).  Three studies, one run, one
machine; every timing is a best of interleaved rounds, each in a fresh process, in
wall-clock and CPU seconds (CPU time is less moved by other processes' load):

* The 640 x 480 synthetic pair of reports/accuracy/tracking.md (mp4v, 300 frames): the
  whole per-camera pipeline of this code (the survey, then the tracking) against the
  baseline's in the same run (issue 14: the new stages may add at most 30 %).
* The shared clips (``../shared/real-video/``, tests/tracking/test_real_footage.py):
  bare decoding, the survey's stages (sampling, registration, background), the
  tracking, and the accuracy each stage buys (the ball within 1 px of the reference,
  the radius's standard deviation): this code as ``sedtrack track`` runs it, without
  registration, with one level around each disc (no per-pixel background), and the
  baseline's tracker.
* The blurred edge model: centre RMS, gap bias and time per frame of
  :func:`sedtrack.tracking.locate.locate` on the acceptance grid of issue 14 (radius 30
  px, blur 0-3 px, noise 0-8, discs apart and touching; tests/tracking/test_blur.py).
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

from tests.benchmarks.tracking_report import make_video
from tests.tracking.test_blur import _limit, _matched, _pair

ROOT = Path(__file__).resolve().parents[2]  # this checkout
REAL = ROOT.parents[1] / "shared" / "real-video"
if not REAL.is_dir():  # a worktree beside the main checkout
    REAL = Path("/work/shared/real-video")
#: clip -> (file, image aspect given, as tests/tracking/test_real_footage.py gives it).
CLIPS = {
    "glycerine_cylinder": ("glycerine_cylinder.avi", 1.26),
    "water_tank_handheld": ("water_tank_handheld.mp4", 1.0),
}

#: One round in a fresh process for the sedtrack at ``sys.argv[1]``: (wall, CPU) seconds
#: of bare decoding, of the survey (where the code has one) and of the tracking, the
#: survey's own stage times, and the tracks written to ``sys.argv[4]``.  ``sys.argv[3]``
#: is JSON: n, radius_px, aspect, marker, and the survey's keywords (``background``,
#: ``registration_mode``).  Only API that both versions have, the survey where present.
_ROUND = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import cv2
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import read_frames
try:
    from sedtrack.tracking.survey import survey
except ImportError:
    survey = None
path, opts, out = sys.argv[2], json.loads(sys.argv[3]), sys.argv[4]
times = {}

def timed(name, step):
    w0, c0 = time.perf_counter(), time.process_time()
    value = step()
    times[name] = (time.perf_counter() - w0, time.process_time() - c0)
    return value

def bare():
    cap = cv2.VideoCapture(path)
    while cap.read()[0]:
        pass
    cap.release()

timed("bare", bare)
settings = ViewSettings(radius_px=opts["radius_px"], n=opts["n"], marker=opts["marker"],
                        pixel_height=opts["aspect"])
stages, weights, background = {}, None, None
if survey is not None:
    found = timed("survey", lambda: survey(path, opts["n"], opts["radius_px"],
                                           aspect=opts["aspect"], **opts["survey"]))
    stages, weights, background = found.seconds, found.weights, found.background
frames = read_frames(path) if weights is None else read_frames(path, weights=weights)
tracks = timed("track", lambda: track_view(frames, settings, "side", background))
tracks.to_csv(out, index=False)
print(json.dumps({"times": times, "stages": stages}))
"""


def _round(root: Path, path: Path, opts: dict, out: Path) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _ROUND, str(root), str(path), json.dumps(opts), str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def timed_rounds(variants: dict, path: Path, rounds: int) -> dict:
    """{variant: {"times": {step: (wall, CPU) best of rounds}, "stages": {...},
    "tracks": DataFrame}} for ``variants`` {name: (root, opts)}, rounds interleaved."""
    runs: dict = {name: [] for name in variants}
    tracks = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            for name, (root, opts) in variants.items():
                out = Path(tmp) / f"{name}.csv"
                runs[name].append(_round(root, path, opts, out))
                tracks[name] = pd.read_csv(out)
    result = {}
    for name, rs in runs.items():
        best = {
            step: tuple(min(r["times"][step][i] for r in rs) for i in (0, 1))
            for step in rs[0]["times"]
        }
        stages = {k: min(r["stages"][k] for r in rs) for k in rs[0]["stages"]}
        result[name] = {"times": best, "stages": stages, "tracks": tracks[name]}
    return result


def baseline_tree(ref: str, into: Path) -> Path:
    """The files of git revision ``ref`` of this repository, exported into ``into``."""
    into.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", ref], capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def clip_scores(tracks: pd.DataFrame, ref: pd.DataFrame) -> tuple[float, float, int]:
    """(share of referenced frames with a usable row within 1 px, radius SD over those
    usable rows, referenced frames) as tests/tracking/test_real_footage.py scores."""
    m = ref.merge(tracks, on="frame", how="left", suffixes=("_ref", ""))
    m = m[np.isfinite(m.x_px_ref)]
    ok = (m.quality.fillna(1).astype(int) & 1 == 0) & np.isfinite(m.x_px) & (m.r_px > 0)
    d = np.hypot(m.x_px - m.x_px_ref, m.y_px - m.y_px_ref)
    within = float(((d <= 1.0) & ok).mean())
    sd = float(m.r_px[ok].std()) if ok.sum() > 1 else float("nan")
    return within, sd, len(m)


def blur_grid(frames_per_case: int = 4) -> list[tuple]:
    """(blur, noise, gap, centre RMS, gap bias, ms / frame, rows flagged) on the grid."""
    from sedtrack.tracking.locate import locate

    rows = []
    for blur in (0.0, 0.5, 1.0, 2.0, 3.0):
        for noise in (0.0, 3.0, 8.0):
            rng = np.random.default_rng(int(10 * blur + noise))  # as test_blur draws
            for gap in (25.0, 0.3):
                errs, gaps, flagged, cpu = [], [], 0, 0.0
                for k in range(frames_per_case):
                    frame, truth = _pair(rng, gap, blur, noise, k)
                    c0 = time.process_time()
                    df = locate(frame, 30.0)
                    cpu += time.process_time() - c0
                    got = _matched(df, truth)
                    errs.append(got - truth)
                    gaps.append(np.hypot(*(got[0] - got[1])) - np.hypot(*(truth[0] - truth[1])))
                    flagged += int((df.quality & ~8).ne(0).sum())
                rms = float(np.sqrt(np.nanmean(np.square(errs))))
                rows.append(
                    (
                        blur,
                        noise,
                        gap,
                        rms,
                        float(np.nanmean(gaps)),
                        1e3 * cpu / frames_per_case,
                        flagged,
                    )
                )
    return rows


def main(reports: Path, ref: str = "main", rounds: int = 3, clip_rounds: int = 1) -> Path:
    load = os.getloadavg()[0]
    lines = [
        "## Tracking on recorded footage: each new stage's cost beside its accuracy",
        "",
        f"Generated by `python -m tests.benchmarks.tracking_footage_report` on "
        f"{platform.machine()} with {os.cpu_count()} cores shared with other work (load "
        f"average {load:.1f} when the timing began), Python {platform.python_version()}, "
        f"OpenCV {cv2.__version__}.  Baseline: git revision `{ref}` of this repository "
        "(today's pipeline), exported and timed in the same run, its rounds interleaved "
        f"with ours; best of {rounds} rounds on the synthetic pair and {clip_rounds} on "
        "each clip, each in a fresh process.  Do not edit.",
        "",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        base = baseline_tree(ref, Path(tmp) / "baseline")
        lines += _synthetic(base, Path(tmp), rounds) + [""]
        lines += _clips(base, clip_rounds) + [""]
    lines += _blur_lines()
    out = reports / "accuracy" / "tracking_footage.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return out


def _synthetic(base: Path, tmp: Path, rounds: int) -> list[str]:
    video = tmp / "pair.mp4"
    make_video(video)
    opts = {"n": 2, "radius_px": 30.0, "aspect": 1.0, "marker": "stripe", "survey": {}}
    res = timed_rounds({"ours": (ROOT, opts), "baseline": (base, opts)}, video, rounds)
    o, b = res["ours"]["times"], res["baseline"]["times"]
    ours = [o["survey"][i] + o["track"][i] for i in (0, 1)]
    ratio = [ours[i] / b["track"][i] for i in (0, 1)]
    lines = [
        "### The synthetic pair against today's pipeline",
        "",
        "300 frames of mp4v 640 x 480 (reports/accuracy/tracking.md's rolling striped pair, "
        "radius 30 px, gap 0.4 px, noise 3).  The pipeline per camera: this code surveys "
        "the clip (a flat background: the first frame alone is read) and tracks; the "
        "baseline tracks.",
        "",
        "| code | step | wall (s) | CPU (s) | CPU vs bare decoding |",
        "|---|---|---|---|---|",
    ]
    for name, t in (("this code", o), ("baseline", b)):
        for step in ("bare", "survey", "track"):
            if step in t:
                lines.append(
                    f"| {name} | {step} | {t[step][0]:.2f} | {t[step][1]:.2f} | "
                    f"{t[step][1] / t['bare'][1]:.2f} |"
                )
    lines += [
        "",
        f"Survey plus tracking over the baseline's tracking, same run: {ratio[0]:.3f} (wall), "
        f"{ratio[1]:.3f} (CPU); the issue allows 1.30: "
        f"{'met' if max(ratio) <= 1.3 else 'not met'} in this run.",
    ]
    return lines


def _clips(base: Path, rounds: int) -> list[str]:
    lines = [
        "### The shared clips: each stage's cost and what it buys",
        "",
        "Scored as tests/tracking/test_real_footage.py scores (issue 14: within 1 px in "
        ">= 95 % of the referenced frames, radius SD <= 0.3 px).  Variants: this code as "
        "`sedtrack track` runs it (auto), without registration, with one level around each "
        "disc (no per-pixel background, so no registration nor colour choice either), and "
        "the baseline's tracker (one sphere, no radius hint).  Stage times are wall "
        "seconds of the survey's own clock (best of the rounds); the others (wall, CPU).",
        "",
        "| clip | variant | within 1 px | radius SD (px) | bare decoding (s) | sampling | "
        "registration | background | survey (s) | tracking (s) | survey + tracking CPU "
        "vs bare decoding |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, (file, aspect) in CLIPS.items():
        path = REAL / file
        if not path.is_file():
            lines.append(f"| {name} | absent: {path} not on this machine | | | | | | | | | |")
            continue
        ref = pd.read_csv(REAL / f"{name}_reference.csv")
        opts = {"n": 1, "radius_px": None, "aspect": aspect, "marker": None, "survey": {}}
        variants = {
            "auto": (ROOT, opts),
            "no registration": (ROOT, opts | {"survey": {"registration_mode": "none"}}),
            "one level": (ROOT, opts | {"survey": {"background": "level"}}),
            "baseline": (base, opts),
        }
        res = timed_rounds(variants, path, rounds)
        for variant, r in res.items():
            t, st = r["times"], r["stages"]
            within, sd, count = clip_scores(r["tracks"], ref)
            survey = t.get("survey", (0.0, 0.0))

            def stage(k, st=st):
                return f"{st[k]:.2f}" if k in st else "-"

            lines.append(
                f"| {name} | {variant} | {within:.1%} of {count} | {sd:.3f} | "
                f"{t['bare'][0]:.2f}, {t['bare'][1]:.2f} | {stage('sampling')} | "
                f"{stage('registration')} | {stage('background')} | "
                f"{survey[0]:.2f}, {survey[1]:.2f} | {t['track'][0]:.2f}, {t['track'][1]:.2f} | "
                f"{(survey[1] + t['track'][1]) / t['bare'][1]:.1f} |"
            )
    return lines


def _blur_lines() -> list[str]:
    rows = blur_grid()
    lines = [
        "### The blurred edge model on the acceptance grid",
        "",
        "Two discs of radius 30 px, contrast 160, drawn with exact area coverage, then "
        "blurred (Gaussian, sigma px), noise, 8 bits (tests/tracking/frames.py; the frames "
        "tests/tracking/test_blur.py draws), 4 frames a case, located whole-frame "
        "(`locate`, blur fitted).  Limits (issue 14): centre RMS 0.05 px for blur <= 1 px, "
        "0.1 px above; gap bias 0.05 px; no row flagged.",
        "",
        "| blur (px) | noise | discs | centre RMS (px) | gap bias (px) | CPU ms / frame | "
        "rows flagged | within the limits |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for blur, noise, gap, rms, bias, ms, flagged in rows:
        ok = rms <= _limit(blur) and abs(bias) <= 0.05 and flagged == 0
        case = "apart" if gap > 1 else "touching (0.3 px)"
        lines.append(
            f"| {blur:g} | {noise:g} | {case} | {rms:.4f} | {bias:+.4f} | {ms:.0f} | "
            f"{flagged} | {'yes' if ok else 'no'} |"
        )
    sharp = [r[5] for r in rows if r[0] == 0.0]
    for blur in (1.0, 3.0):
        cost = np.mean([r[5] for r in rows if r[0] == blur]) / np.mean(sharp)
        lines.append("")
        lines.append(f"Time per frame at blur {blur:g} px over the sharp frames': {cost:.2f}.")
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", nargs="?", default="reports", type=Path)
    parser.add_argument("--baseline", default="main", help="git revision timed beside this code")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--clip-rounds", type=int, default=1)
    a = parser.parse_args()
    print(main(a.reports, a.baseline, a.rounds, a.clip_rounds))
