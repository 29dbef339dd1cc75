"""Regenerate ``data_samples/``: ``python -m sedtrack.scenes.samples data_samples``
(``make samples``).

Each scene file ``NAME.toml`` in the folder (all but the fit settings ``fit.toml`` that
``sedtrack run`` reads, :mod:`sedtrack.fits.settings`) is simulated into the experiment folder
``NAME/`` beside it (replacing that folder), so the samples are always what their scene
files say.  The demo runs on them; tests render their own scenes.  Limits:
each sample ≤ 2 MB and all of them ≤ 10 MB; a sample over its limit is an error, named
with its size.
"""

from __future__ import annotations

import sys
from pathlib import Path

from sedtrack.files.names import FIT_FILE
from sedtrack.scenes.scene import read_scene
from sedtrack.scenes.simulate import simulate

MAX_SAMPLE = 2_000_000
MAX_TOTAL = 10_000_000


def folder_size(path: Path) -> int:
    """Bytes in the files under ``path``."""
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def scene_files(folder: str | Path) -> list[Path]:
    """The scene files of a samples folder: every ``*.toml`` but the fit settings."""
    return sorted(p for p in Path(folder).glob("*.toml") if p.name != FIT_FILE)


def regenerate(folder: str | Path) -> dict[str, int]:
    """Simulate every scene file in ``folder``; return each sample's size in bytes."""
    folder = Path(folder)
    scenes = scene_files(folder)
    if not scenes:
        raise ValueError(f"{folder}: no scene files (*.toml)")
    sizes = {}
    for path in scenes:
        out = simulate(
            read_scene(path), folder / path.stem, force=True, progress=sys.stderr.isatty()
        )
        sizes[path.stem] = folder_size(out) + path.stat().st_size
        if sizes[path.stem] > MAX_SAMPLE:
            raise ValueError(
                f"sample {path.stem} is {sizes[path.stem]} bytes, over the "
                f"{MAX_SAMPLE}-byte limit: shorten or shrink its scene"
            )
    if sum(sizes.values()) > MAX_TOTAL:
        raise ValueError(f"samples total {sum(sizes.values())} bytes, over {MAX_TOTAL}")
    return sizes


def main(argv: list[str] | None = None) -> int:
    """Regenerate the samples in the folder given (default ``data_samples``)."""
    argv = sys.argv[1:] if argv is None else argv
    sizes = regenerate(argv[0] if argv else "data_samples")
    for name, size in sizes.items():
        print(f"{name:24s} {size / 1e6:6.2f} MB")
    print(f"{'total':24s} {sum(sizes.values()) / 1e6:6.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
