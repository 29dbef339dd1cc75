"""The fast path's per-λ coefficient tables kept on disk, so that each λ is built once per
machine rather than once per process; the same store keeps the paper closure's L1 per
(λ, γ) (:mod:`sedtrack.model.contact.hydro`).

A table is stored as ``<key>.npy`` (``numpy.save``, no pickles) under the cache folder,
the key a SHA-256 of λ (its exact binary value; and γ for L1), the series order, the
panel layout and the source of every module of the theory, so that any change to the
code that computes the tables makes a new key; a cached table is therefore bit for bit
the table a build would give.  Writes go to a temporary file renamed into place
(readers never see half a file; concurrent writers of one key write the same bytes).
A file that cannot be read or has the wrong shape is rebuilt and replaced.

Folder: ``$SEDTRACK_CACHE_DIR`` when set (``off`` turns the cache off), else
``$XDG_CACHE_HOME/sedtrack`` or ``~/.cache/sedtrack``; the tables live in its
``fast_mobility/`` (a few hundred kB per λ).  A folder that cannot be written only
costs the build.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import numpy as np

#: Environment variable naming the cache folder (``off``: no cache).
CACHE_ENV = "SEDTRACK_CACHE_DIR"
#: The theory's root folder: every module under it enters the key.
_THEORY = Path(__file__).resolve().parents[1]


def cache_folder() -> Path | None:
    """The folder holding the fast path's tables, or None when the cache is off."""
    chosen = os.environ.get(CACHE_ENV)
    if chosen is not None:
        return None if chosen.strip().lower() in ("off", "") else Path(chosen) / "fast_mobility"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "sedtrack" / "fast_mobility"


@lru_cache(maxsize=1)
def _source_digest() -> str:
    """SHA-256 over the theory's module sources (path and bytes, in sorted order)."""
    digest = hashlib.sha256()
    for path in sorted(_THEORY.rglob("*.py")):
        digest.update(path.relative_to(_THEORY).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def table_key(lam: float, terms: int, layout: tuple) -> str:
    """The file stem of one table: λ's exact value, the order, the layout, the sources."""
    text = f"{float(lam).hex()}|{int(terms)}|{layout!r}|{_source_digest()}"
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def cached_table(key: str, shape: tuple[int, ...], build: Callable[[], np.ndarray]) -> np.ndarray:
    """The table stored under ``key`` when readable with ``shape``, else ``build()`` (stored)."""
    folder = cache_folder()
    if folder is None:
        return build()
    path = folder / f"{key}.npy"
    try:
        table = np.load(path, allow_pickle=False)
        if table.shape == shape and table.dtype == np.float64:
            return table
    except (OSError, ValueError):
        pass
    table = build()
    _store(path, table)
    return table


def _store(path: Path, table: np.ndarray) -> None:
    """Write ``table`` to ``path`` through a temporary file in its folder (atomic rename)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        try:
            with os.fdopen(handle, "wb") as out:
                np.save(out, table, allow_pickle=False)
            os.replace(temporary, path)
        finally:
            if os.path.exists(temporary):
                os.unlink(temporary)
    except OSError:
        return
