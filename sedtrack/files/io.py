"""Safe file output: atomic writes and the stamps that mark a finished step.

docs/architecture.md, "Folders": writes are atomic (a temporary file in the same folder,
then an ``os.replace``), inputs are never overwritten, and a *stamp* holding the hash
of a step's inputs, settings and the sedtrack version marks the step as finished, so
a rerun skips what is current and redoes what is not.  Results go to an experiment
folder's ``sedtrack/`` subfolder or to ``OUT/<folder name>/`` (:func:`output_folder`), and
result JSON is strict JSON (:func:`write_json`).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sedtrack import __version__
from sedtrack.files.names import OUTPUT_NAME


def output_folder(folder: str | os.PathLike, out: str | os.PathLike | None = None) -> Path:
    """Where an experiment folder's outputs go: ``folder/sedtrack`` or ``OUT/<folder name>``.

    The name is the resolved folder's, so ``.`` and ``..`` give the real folder name and
    never write straight into ``OUT`` or above it.
    """
    folder = Path(folder)
    if out is None:
        return folder / OUTPUT_NAME
    return Path(out) / folder.resolve().name


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    On an exception the temporary file is removed and ``path`` is untouched, so a
    reader never sees half a file.  ``suffix`` (default: ``path``'s own) matters for
    writers that choose a format from the file name, such as OpenCV's VideoWriter.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.",
        suffix=suffix if suffix is not None else path.suffix,
        dir=path.parent,
    )
    os.close(fd)
    tmp = Path(tmp)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the mode a plain open would
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_csv(path: str | os.PathLike, df: pd.DataFrame) -> Path:
    """Write a DataFrame as CSV (no index, full float precision) atomically."""
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.17g")
    return Path(path)


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as strict JSON (indented, sorted keys) atomically; return the path.

    NaN and ±inf, which JSON cannot hold, become ``null``; numpy scalars become Python
    numbers; any other value JSON cannot hold is a TypeError.
    """
    text = json.dumps(_strict(obj), indent=2, sort_keys=True, allow_nan=False)
    return write_text(path, text + "\n")


def _strict(obj: Any) -> Any:
    """``obj`` with numpy scalars as Python ones and non-finite floats as None."""
    if isinstance(obj, Mapping):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def file_digest(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """SHA-256 of a file's bytes, or of a folder's files (names and bytes, sorted)."""
    path = Path(path)
    h = hashlib.sha256()
    files: Iterable[Path] = (
        sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    )
    for f in files:
        h.update(str(f.relative_to(path) if path.is_dir() else f.name).encode())
        with open(f, "rb") as fh:
            while block := fh.read(chunk):
                h.update(block)
    return h.hexdigest()


def stamp_of(inputs: Iterable[str | os.PathLike], settings: Mapping[str, Any]) -> dict:
    """The stamp of a step: hashes of its input files, its settings, the version."""
    return {
        "sedtrack": __version__,
        "inputs": {str(Path(p)): file_digest(p) for p in sorted(map(str, inputs))},
        "settings": json.loads(json.dumps(settings, sort_keys=True, default=str)),
    }


def is_current(stamp_file: str | os.PathLike, stamp: dict) -> bool:
    """True when ``stamp_file`` exists and records exactly ``stamp``."""
    try:
        return json.loads(Path(stamp_file).read_text()) == stamp
    except (OSError, ValueError):
        return False


def run_step(
    stamp_file: str | os.PathLike,
    inputs: Iterable[str | os.PathLike],
    settings: Mapping[str, Any],
    step: Callable[[], Any],
) -> bool:
    """Run ``step()`` unless its stamp is current; write the stamp after it succeeds.

    Returns True when the step ran, False when it was skipped as current.  The stamp
    is written last, so a step killed midway is redone on the next run.
    """
    inputs = list(inputs)
    stamp = stamp_of(inputs, settings)
    if is_current(stamp_file, stamp):
        return False
    step()
    write_text(stamp_file, json.dumps(stamp, indent=2, sort_keys=True) + "\n")
    return True
