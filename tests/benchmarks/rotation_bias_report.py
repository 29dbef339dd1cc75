"""The tracked angles' scale bias, its causes and its fix → reports/fitting/rotation_bias.md.

``python -m tests.benchmarks.rotation_bias_report reports [--seeds N]`` (first in
``make coverage``; a few minutes on two cores).  Figure 14's fit saw φ1 0.13–0.16 %
large and φ2 0.13–0.18 % small on every noise seed of one rendered scene (issue 15).
A measured angle is a periodic function of the true one, so one image cannot hold a
scale error: over the tens of degrees a sphere turns during a contact, an error that
repeats wherever the stripe points the same way reads as one.  Two such errors are
measured here, each against a reference that reproduces the code before the fix:

- the moment estimator's hard cut at 0.8 r (:func:`hard_cut_angle`, the previous
  :func:`sedtrack.tracking.rotation.marker_angle`) against its smooth window;
- the renderer's 3 × 3 samples of a marker's edge (``MARKER_EDGE_SAMPLES = 3``) against
  15 × 15.

Then issue 15's touching pair (tests/benchmarks/rendered_rotation_study.py) rendered
and tracked, five seeds, both ways: the scale of φ1 and φ2 against the truth over the
contact (the slope of tracked against true angle).
"""

from __future__ import annotations

import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np

from sedtrack.files.io import write_text
from sedtrack.scenes import render
from sedtrack.tracking import rotation


def hard_cut_angle(
    frame, x, y, r, level, kind="stripe", noise=0.0, hide=(), pixel_height=1.0, shade=None
):
    """The marker angle as it was measured before issue 15: pixels inside 0.8 r, each
    weighing its departure from the disc's level beyond 3 noise (a reference)."""
    ri = 0.8 * r
    h = pixel_height
    j0, j1 = max(int(x - ri), 0), min(int(x + ri) + 2, frame.shape[1])
    i0, i1 = max(int(y - ri / h), 0), min(int(y + ri / h) + 2, frame.shape[0])
    if i1 <= i0 or j1 <= j0:  # the disc's centre lies outside the frame
        return np.nan
    patch = frame[i0:i1, j0:j1].astype(np.float32)
    jj = np.arange(j0, j1, dtype=np.float32)[None, :] - x
    ii = (np.arange(i0, i1, dtype=np.float32)[:, None] - y) * h
    inside = jj * jj + ii * ii < ri * ri
    for hx, hy, hr in hide:
        inside &= (jj + x - hx) ** 2 + ((ii / h + y - hy) * h) ** 2 > (hr + 1.0) ** 2
    expected = np.float32(level)
    if shade is not None:
        u, v = jj / np.float32(r), ii / np.float32(r)
        w = np.sqrt(np.maximum(1.0 - u * u - v * v, 0.0))
        expected = expected + np.maximum(shade[0] * u + shade[1] * v + shade[2] * w, 0.0)
    w = np.maximum(np.abs(patch - expected) - np.float32(3.0 * noise), 0.0) * inside
    if np.count_nonzero(w) < rotation.MIN_AREA * np.count_nonzero(inside):
        return np.nan
    sxx, syy, sxy = (w * jj * jj).sum(), (w * ii * ii).sum(), (w * jj * ii).sum()
    if math.hypot(sxx - syy, 2 * sxy) / (sxx + syy) < rotation.MIN_SIGNAL:
        return np.nan
    return (0.5 * math.atan2(2 * sxy, sxx - syy)) % math.pi


def _stripe(alpha, x, y, r):
    normal = (math.cos(alpha), -math.sin(alpha), 0.0)
    disc = render.Disc(
        x, y, r, r, 230.0, 0.0, render.Surface(((normal, math.sin(math.radians(7)), 0.35),))
    )
    img = render.render_frame((80, 100), [disc], 25.0, 3)
    return cv2.GaussianBlur(img.astype(np.float32), (0, 0), 0.8)


def pattern(angle_fn, samples: int) -> list[tuple[float, float, float]]:
    """(r, RMS, max) of the stripe angle's error over 180 directions, exact centre,
    noise-free, blur 0.8 px, at three sub-pixel centres and two radii (degrees)."""
    render.MARKER_EDGE_SAMPLES = samples
    out = []
    alphas = np.radians(np.arange(0.0, 180.0, 1.0))
    for r in (16.0, 12.7):
        errs = []
        for x, y in ((50.3, 40.6), (50.0, 40.0), (50.17, 40.71)):
            got = np.array([angle_fn(_stripe(a, x, y, r), x, y, r, 230.0) for a in alphas])
            errs.append(np.degrees(np.angle(np.exp(2j * (got + alphas - math.pi / 2))) / 2))
        e = np.concatenate(errs)
        out.append((r, float(np.sqrt(np.mean(e**2))), float(np.abs(e).max())))
    render.MARKER_EDGE_SAMPLES = 15
    return out


def scene_scales(args) -> tuple[float, float]:
    """(scale − 1 of φ1, of φ2) in per cent over the contact of one rendered seed, with
    the marker angle ``old`` (hard cut, 3 × 3 edges) or as now."""
    seed, old = args
    import shutil
    import tempfile

    import tomli_w

    from sedtrack.cli import main
    from sedtrack.files.schema import load_pair
    from tests.benchmarks.rendered_rotation_study import SCENE, angle_scales

    kept = render.MARKER_EDGE_SAMPLES, rotation.marker_angle
    if old:
        render.MARKER_EDGE_SAMPLES = 3
        rotation.marker_angle = hard_cut_angle
    work = Path(tempfile.mkdtemp())
    try:
        (work / "s.toml").write_text(tomli_w.dumps({**SCENE, "seed": seed}))
        assert main(["simulate", str(work / "s.toml"), "-o", str(work / "f")]) == 0
        if main(["track", str(work / "f")]) != 0:  # tracking failed: shown as nan
            return (np.nan, np.nan)
        scales = angle_scales(
            load_pair(work / "f" / "sedtrack" / "pair.csv"), load_pair(work / "f" / "truth.csv")
        )
        return tuple(100 * v for v in scales)
    finally:
        render.MARKER_EDGE_SAMPLES, rotation.marker_angle = kept
        shutil.rmtree(work, ignore_errors=True)


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("reports", nargs="?", default="reports")
    p.add_argument("--seeds", type=int, default=5, help="noise seeds 1 … N of the scene")
    args = p.parse_args(argv)
    reports = Path(args.reports)
    lines = [
        "# The tracked rotation angles' scale bias: causes and fix",
        "",
        "Generated by `tests/benchmarks/rotation_bias_report.py`; do not edit.",
        "",
        " ".join(__doc__.split("\n\n")[1].split()),
        "",
        "## A stripe at every direction (noise-free, exact centre; degrees)",
        "",
        "| estimator | marker edges | r (px) | RMS error | max error |",
        "|---|---|---|---|---|",
    ]
    for label, fn in (
        ("hard cut at 0.8 r (before)", hard_cut_angle),
        ("smooth window (now)", rotation.marker_angle),
    ):
        for samples in (3, 15):
            for r, rms, mx in pattern(fn, samples):
                lines.append(f"| {label} | {samples} × {samples} | {r:g} | {rms:.3f} | {mx:.3f} |")
    lines += [
        "",
        "## Issue 15's touching pair, rendered and tracked (scale − 1 over the contact, %)",
        "",
        "| seed | φ1 before | φ2 before | φ1 now | φ2 now |",
        "|---|---|---|---|---|",
    ]
    seeds = range(1, args.seeds + 1)
    with ProcessPoolExecutor(2) as pool:
        old = list(pool.map(scene_scales, [(s, True) for s in seeds]))
        new = list(pool.map(scene_scales, [(s, False) for s in seeds]))
    for s, (a1, a2), (b1, b2) in zip(seeds, old, new, strict=True):
        lines.append(f"| {s} | {a1:+.3f} | {a2:+.3f} | {b1:+.3f} | {b2:+.3f} |")
    both = np.hstack([np.array(old, dtype=float), np.array(new, dtype=float)])
    both = both[np.isfinite(both).all(axis=1)]
    if len(both) > 1:
        cells = [
            f"{m:+.3f} ± {d:.3f}" for m, d in zip(both.mean(0), both.std(0, ddof=1), strict=True)
        ]
        lines.append(
            f"| mean ± SD ({len(both)} seeds tracked both ways) | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        "A seed whose tracking collapses or fails (identities swapped, radii wrong: issue 14) "
        "shows nan.  What is left now is the default angle-scale systematic of fit (b), "
        "`angle_scale_sigma_frac` (sedtrack/fits/settings.py).",
        "",
    ]
    write_text(reports / "fitting" / "rotation_bias.md", "\n".join(lines))
    print(reports / "fitting" / "rotation_bias.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
