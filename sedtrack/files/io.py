"""Safe file output: atomic writes, file hashes, where an experiment's outputs go.

docs/architecture.md, "Folders": writes are atomic (a temporary file in the same folder,
then an ``os.replace``), so a reader never sees half a file.  Results go to an experiment
folder's ``sedtrack/`` subfolder or to ``OUT/<folder name>/`` (:func:`output_folder`), and
result JSON is strict JSON (:func:`write_json`).  Locks, the manifest of what sedtrack
wrote and the stamps that mark a finished step are :mod:`sedtrack.files.outputs`'.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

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
    """SHA-256 of a file's name and bytes, or of a folder's regular files (names and bytes,
    sorted).

    Anything but a regular file or a folder (a device, a pipe, a socket: reading one may
    never end) is a ValueError naming it.
    """
    path = Path(path)
    if not (path.is_file() or path.is_dir()):
        what = "no such file" if not os.path.lexists(path) else "not a regular file or folder"
        raise ValueError(f"{path}: {what}: sedtrack reads only regular files")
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
