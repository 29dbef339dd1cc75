"""The experiment folders under a root, where each one's outputs go, and what it reads.

An *experiment folder* is a folder holding ``experiment.toml``; its outputs go to its
``sedtrack/`` subfolder or, with an output root, to ``OUT/<folder relative to ROOT>/``.
:func:`plan_outputs` refuses a plan that would write among an experiment's inputs or give
two folders one output folder, before anything is written.

Symbolic links to folders are followed: an experiment folder reached through a link is
run under the link's name (its outputs go to ``LINK/sedtrack/`` or ``OUT/LINK/``); one
reached twice (a link and its target both under ROOT) is an error, and a link back to a
folder already searched (a loop) is not searched again.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from sedtrack.files import io
from sedtrack.files.experiment import camera_files
from sedtrack.files.names import EXPERIMENT_FILE, OUTPUT_NAME
from sedtrack.files.outputs import check_outputs


def find_experiments(root: str | os.PathLike, exclude: Sequence[Path] = ()) -> list[Path]:
    """Every folder under ``root`` (``root`` included) holding ``experiment.toml``, sorted.

    Output folders (named ``sedtrack``), hidden folders and the folders in ``exclude``
    are not searched, nor is the inside of an experiment folder (its frames).  Links to
    folders are followed (module docstring); the same experiment folder reached by two
    paths is a ValueError naming both.
    """
    root = Path(root).resolve()
    if not root.is_dir():
        raise ValueError(f"ROOT {str(root)!r} is not a folder")
    skip = {Path(p).resolve() for p in exclude}
    found: dict[Path, Path] = {}  # real path -> path under root
    searched: set[Path] = set()
    for here, dirs, files in os.walk(root, followlinks=True):
        path, real = Path(here), Path(here).resolve()
        if real in searched and real not in found:
            dirs[:] = []  # a link back to a folder already searched
            continue
        searched.add(real)
        if EXPERIMENT_FILE in files:
            if real in found:
                raise ValueError(
                    f"{path} and {found[real]} are the same experiment folder (through a "
                    "symbolic link): it would be run twice; remove one of them from ROOT"
                )
            found[real] = path
            dirs[:] = []
            continue
        dirs[:] = sorted(
            d
            for d in dirs
            if d != OUTPUT_NAME and not d.startswith(".") and (path / d).resolve() not in skip
        )
    return sorted(found.values())


def output_dir(folder: Path, root: Path, out: Path | None) -> Path:
    """Where a member's outputs go: ``folder/sedtrack`` or ``out/<folder relative to root>``.

    ``root`` itself goes to ``out/<its name>`` (:func:`sedtrack.files.io.output_folder`).
    """
    rel = folder.relative_to(root)
    if out is None or not rel.parts:
        return io.output_folder(folder, out)
    return out / rel


def plan_outputs(
    folders: Sequence[Path], root: Path, out: Path | None, batch_dir: Path | None = None
) -> dict[Path, Path]:
    """Each folder's output folder (:func:`output_dir`), checked by
    :func:`sedtrack.files.outputs.check_outputs` with the batch folder ``batch_dir`` as a
    further location."""
    outdirs = {f: output_dir(f, root, out) for f in folders}
    check_outputs(outdirs, [batch_dir] if batch_dir is not None else [])
    return outdirs


def member_inputs(folder: Path, outdir: Path, allow_outside: bool = False) -> list[Path]:
    """A member's inputs: the entries of its folder but hidden ones and its outputs, and its
    camera files wherever they are (:func:`sedtrack.files.experiment.camera_files`).

    Every input is hashed into the member's stamp; one that is not a regular file or a
    folder (a device, a pipe) is refused there (:func:`sedtrack.files.io.file_digest`).
    """
    entries = {
        p
        for p in folder.iterdir()
        if not p.name.startswith(".")
        and p.name != OUTPUT_NAME
        and p != outdir
        and not outdir.is_relative_to(p)
    }
    try:
        cameras = camera_files(folder, allow_outside)
    except ValueError:
        cameras = []  # the step reads experiment.toml itself and says what is wrong
    return sorted(entries | {c for c in cameras if c.exists()})
