"""The experiment folders under a root, where each one's outputs go, and what it reads.

An *experiment folder* is a folder holding ``experiment.toml``; its outputs go to its
``sedtrack/`` subfolder or, with an output root, to ``OUT/<folder relative to ROOT>/``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from sedtrack.files import io
from sedtrack.files.names import EXPERIMENT_FILE, OUTPUT_NAME


def find_experiments(root: str | os.PathLike, exclude: Sequence[Path] = ()) -> list[Path]:
    """Every folder under ``root`` (``root`` included) holding ``experiment.toml``, sorted.

    Output folders (named ``sedtrack``), hidden folders and the folders in ``exclude``
    are not searched, nor is the inside of an experiment folder (its frames).
    """
    root = Path(root).resolve()
    if not root.is_dir():
        raise ValueError(f"ROOT {str(root)!r} is not a folder")
    skip = {Path(p).resolve() for p in exclude}
    found = []
    for here, dirs, files in os.walk(root):
        if EXPERIMENT_FILE in files:
            found.append(Path(here))
            dirs[:] = []
            continue
        dirs[:] = [
            d
            for d in dirs
            if d != OUTPUT_NAME and not d.startswith(".") and (Path(here) / d) not in skip
        ]
    return sorted(found)


def output_dir(folder: Path, root: Path, out: Path | None) -> Path:
    """Where a member's outputs go: ``folder/sedtrack`` or ``out/<folder relative to root>``.

    ``root`` itself goes to ``out/<its name>`` (:func:`sedtrack.files.io.output_folder`).
    """
    rel = folder.relative_to(root)
    if out is None or not rel.parts:
        return io.output_folder(folder, out)
    return out / rel


def member_inputs(folder: Path, outdir: Path) -> list[Path]:
    """A member's inputs: the entries of its folder but hidden ones and its outputs."""
    return sorted(
        p
        for p in folder.iterdir()
        if not p.name.startswith(".")
        and p.name != OUTPUT_NAME
        and p != outdir
        and not outdir.is_relative_to(p)
    )
