"""Chessboard corners' sub-pixel bias: ``python -m tests.benchmarks.corner_bias_report [OUT.md]``.

Why the pair scene's 95 % ellipsoids hold too few centres (tests/calibration/
test_pair_scene.py): the calibration's corners are biased by up to ~0.05 px as a function
of where a corner falls inside its pixel, and the pair scene's board (1 mm squares at
50 px/mm: 50.0 px) puts every corner of a view at the same phase, so the bias does not
average over a view.  Measured here on an axis-aligned 9 × 6 chessboard whose corners are
known exactly, moved through ten sub-pixel phases, drawn two ways:

- as the scene renderer draws (sedtrack.scenes.render.Camera): each pixel's exact area
  first, then ``cv2.GaussianBlur`` of σ 0.6 px on the pixels;
- as a lens and sensor form it: the continuous Gaussian blur of σ 0.6 px first (on a
  1/100 px grid), then each pixel's mean — the order a camera has.

Each image is rounded to 8 bits without noise and its corners found by
:func:`sedtrack.calibration.targets.detect` (``findChessboardCorners`` then
``cornerSubPix``), and by an independent refinement: a least-squares fit of the blurred
corner's model, ``m + h erf(d1/(√2 s)) erf(d2/(√2 s))`` over the detector's window,
averaged over 4 × 4 points a pixel (d1, d2 distances to the two edges).  Writes
reports/accuracy/corner_bias.md by default.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402
from scipy.special import erf  # noqa: E402

from sedtrack.calibration.targets import detect  # noqa: E402
from sedtrack.files.calibration import Target  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
H, W = 600, 800
SPACING_PX = 50.0
BLUR_PX = 0.6
FINE = 100  # sub-samples a pixel for the continuous blur
HALF = 11  # the model fit's half-window (px), the detector's at this spacing
SUB = (np.arange(4) + 0.5) / 4 - 0.5
TARGET = Target("chessboard", (9, 6), 1e-3)


def _pixels(f: np.ndarray, blur: bool) -> np.ndarray:
    """A 1-D function on the fine grid → pixel means, blurred first when ``blur``."""
    if blur:
        k = np.arange(-6 * BLUR_PX * FINE, 6 * BLUR_PX * FINE + 1) / FINE
        g = np.exp(-(k**2) / (2 * BLUR_PX**2))
        f = np.convolve(f, g / g.sum(), mode="same")
    return f.reshape(-1, FINE).mean(1)


def board(x0: float, y0: float, camera_order: bool) -> np.ndarray:
    """The 8-bit image of the board with its first inner corner at (x0, y0) px (module
    doc): the chessboard and its white margin are sums of products of a function of the
    column and one of the row, so blur and pixel means act on each factor alone."""
    xs = (np.arange(W * FINE) + 0.5) / FINE - 0.5
    ys = (np.arange(H * FINE) + 0.5) / FINE - 0.5
    a, b = np.floor((xs - x0) / SPACING_PX) % 2, np.floor((ys - y0) / SPACING_PX) % 2
    bx = ((xs >= x0 - SPACING_PX) & (xs < x0 + 9 * SPACING_PX)).astype(float)
    by = ((ys >= y0 - SPACING_PX) & (ys < y0 + 6 * SPACING_PX)).astype(float)

    def px(f):
        return _pixels(f, camera_order)

    chess = px(bx * a)[None, :] * px(by * (1 - b))[:, None]
    chess += px(bx * (1 - a))[None, :] * px(by * b)[:, None]
    level = 20 + 180 * (chess + 1 - px(bx)[None, :] * px(by)[:, None])
    level = level.astype(np.float32)
    if not camera_order:
        level = cv2.GaussianBlur(level, (0, 0), BLUR_PX, borderType=cv2.BORDER_REPLICATE)
    return np.clip(np.rint(level), 0, 255).astype(np.uint8)


def model_fit(image: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Corners (n, 2) refined by the blurred-corner model's least squares (module doc)."""
    img = image.astype(float)
    yy, xx = np.mgrid[-HALF : HALF + 1, -HALF : HALF + 1]
    sx, sy = (v.ravel()[None, :] for v in np.meshgrid(SUB, SUB))
    out = corners.copy()
    for k, (c0, r0) in enumerate(corners):
        ic, ir = round(c0), round(r0)
        patch = img[ir - HALF : ir + HALF + 1, ic - HALF : ic + HALF + 1].ravel()
        px, py = (xx + ic).ravel()[:, None] + sx, (yy + ir).ravel()[:, None] + sy

        def model(q, px=px, py=py):
            cx, cy, t1, t2, s, m, h = q
            d1 = -np.sin(t1) * (px - cx) + np.cos(t1) * (py - cy)
            d2 = -np.sin(t2) * (px - cx) + np.cos(t2) * (py - cy)
            return (m + h * erf(d1 / (np.sqrt(2) * s)) * erf(d2 / (np.sqrt(2) * s))).mean(1)

        lo, hi = np.percentile(patch, [5, 95])
        q0 = np.array([c0, r0, 0.0, np.pi / 2, 1.0, (lo + hi) / 2, (hi - lo) / 2])
        if np.sum((model(q0) - q0[5]) * (patch - q0[5])) < 0:  # which quadrants are bright
            q0[6] = -q0[6]
        fit = least_squares(
            lambda q, model=model, patch=patch: model(q) - patch,
            q0,
            x_scale=[0.1, 0.1, 0.01, 0.01, 0.1, 1, 1],
        )
        out[k] = fit.x[:2]
    return out


def bias(found: np.ndarray, x0: float, y0: float) -> np.ndarray:
    """Mean (column, row) error (px) of corners found on the board at (x0, y0)."""
    true = np.column_stack(
        [
            x0 + SPACING_PX * np.round((found[:, 0] - x0) / SPACING_PX),
            y0 + SPACING_PX * np.round((found[:, 1] - y0) / SPACING_PX),
        ]
    )
    return (found - true).mean(0)


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else ROOT / "reports" / "accuracy" / "corner_bias.md"
    cv2.setNumThreads(1)
    rows, worst = [], {}
    for phase in np.arange(10) / 10:
        x0, y0 = 200 + phase, 200 + phase / 2
        cells = []
        for order in (False, True):
            image = board(x0, y0, order)
            corners = detect(image, TARGET, "board").image_points
            for name, found in (("cornerSubPix", corners), ("fit", model_fit(image, corners))):
                e = bias(found, x0, y0)
                worst[order, name] = max(worst.get((order, name), 0.0), *np.abs(e))
                cells.append(f"{e[0]:+.4f}, {e[1]:+.4f}")
        rows.append(f"| {phase:.1f}, {phase / 2:.2f} | " + " | ".join(cells) + " |")
    lines = [
        "## Chessboard corners: sub-pixel bias",
        "",
        "Generated by `python -m tests.benchmarks.corner_bias_report` (its docstring says "
        "what is drawn and how).  Do not edit.  Mean error (column, row) in px of the 54 "
        "corners of a board whose corners all share one sub-pixel phase; no noise, 8 bits.",
        "",
        "| corner phase (col, row) px | renderer's order: cornerSubPix | renderer's order: "
        "model fit | camera's order: cornerSubPix | camera's order: model fit |",
        "|---|---|---|---|---|",
        *rows,
        "",
        "Largest |mean error| over the phases: "
        + "; ".join(
            f"{'camera' if o else 'renderer'}'s order, {n}: {v:.4f} px"
            for (o, n), v in worst.items()
        )
        + ".",
        "",
    ]
    out.write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
