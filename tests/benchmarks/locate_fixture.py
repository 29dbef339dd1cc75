"""The one-frame benchmark fixture of :func:`sedtrack.tracking.locate`: touching pairs.

Two shaded, striped spheres of radius 30 px, 1 px apart (centres 61 px apart), on a
360 x 240 frame: random sub-pixel centres, pair directions and stripe directions, a
lamp up and to the left (Lambert, ambient 0.35), drawn by
:func:`sedtrack.scenes.render.render_frame` (exact disc coverage, the surface averaged
over 5 x 5 points a pixel, 15 x 15 where a stripe's edge crosses), then Gaussian noise
and 8-bit quantisation.  ``python -m tests.benchmarks.locate_fixture`` writes
:data:`PATH`; the benchmark reads that file, so the frames do not depend on the
renderer of the day.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sedtrack.scenes.render import Disc, Surface, render_frame

PATH = Path(__file__).parent / "fixtures" / "touching_pair.npz"
SHAPE = (240, 360)
RADIUS = 30.0
GAP = 1.0
N_FRAMES = 8
NOISES = (0.0, 5.0)
BACKGROUND = 40.0
LEVELS = (220.0, 190.0)
LIGHT = (np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0]), 0.6)
#: Half-width of a stripe (sine of the half-angle) and its grey-level factor.
STRIPE = (0.125, 0.3)


def _frame(rng: np.random.Generator, noise: float):
    x1, y1 = 150.0 + rng.random(), 120.0 + rng.random()
    a = rng.uniform(-np.pi, np.pi)
    d = 2 * RADIUS + GAP
    x2, y2 = x1 + d * np.cos(a), y1 + d * np.sin(a)
    discs = []
    for (x, y), level in zip(((x1, y1), (x2, y2)), LEVELS, strict=True):
        t = rng.uniform(0, np.pi)
        normal = np.array([np.cos(t), np.sin(t), 0.3])
        stripe = (normal / np.linalg.norm(normal), *STRIPE)
        surface = Surface(stripes=(stripe,), light=LIGHT)
        discs.append(Disc(x, y, RADIUS, level=level, surface=surface))
    img = render_frame(SHAPE, discs, BACKGROUND, oversample=5)
    img = img + rng.normal(0.0, noise, SHAPE)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), np.array([[x1, y1], [x2, y2]])


def generate(seed: int = 19) -> dict[str, np.ndarray]:
    """{"frames": (noises, N_FRAMES, 240, 360) uint8, "truth": (noises, N_FRAMES, 2, 2)
    centres (column, row), "noise": the noise standard deviations}."""
    rng = np.random.default_rng(seed)
    frames, truth = [], []
    for noise in NOISES:
        pairs = [_frame(rng, noise) for _ in range(N_FRAMES)]
        frames.append([f for f, _ in pairs])
        truth.append([t for _, t in pairs])
    return {"frames": np.array(frames), "truth": np.array(truth), "noise": np.array(NOISES)}


def load(path: Path = PATH) -> dict[str, np.ndarray]:
    """The committed fixture (see :func:`generate`)."""
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


if __name__ == "__main__":
    PATH.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(PATH, **generate())
    print(PATH, PATH.stat().st_size, "bytes")
