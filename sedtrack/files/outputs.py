"""Output folders that never lose a file: one writer at a time, a manifest of what sedtrack
wrote, and stamps that vouch only for files in place (docs/architecture.md, "Folders").

- **Lock.** A writer holds :func:`folder_lock` on each output folder it writes: the lock
  file :data:`~sedtrack.files.names.LOCK_FILE` names its pid, host, start time and command,
  and is held with ``flock``, so a second writer is refused with those details (:class:`Busy`)
  and a holder that died, by any signal, leaves a stale lock that the next writer takes over.
- **Manifest.** :data:`~sedtrack.files.names.MANIFEST_FILE` lists every file sedtrack wrote
  in the folder with its hash.  A file is sedtrack's only while its content has a listed
  hash; only those are replaced or removed.  A file of the same name that is not (a user's
  file, or one of sedtrack's that someone edited) makes the step fail naming it
  (:class:`OutputConflict`), and any other file found in the folder stays (:func:`foreign`
  lists them).
- **Commit.** A step writes into a staging folder inside the output folder
  (:func:`run_step`); :func:`commit` then records the new files in the manifest, moves them
  into place, removes the step's earlier files that it no longer writes and writes the
  stamp last.  A kill at any point leaves whole files only, each one sedtrack's; a
  leftover staging folder is removed by the next writer.
- **Stamp.** The stamp of a step (:func:`stamp_of`) holds the hashes of its inputs, its
  settings, the sedtrack version and the hashes of the files it wrote; a rerun skips the
  step only when all match and every file it lists is in place with its hash
  (:func:`is_current`).

The lock is taken by the process that plans the work (``sedtrack run``'s main process,
``sedtrack track``), not by the workers it hands the steps to.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sedtrack import __version__
from sedtrack.files.io import file_digest, write_json, write_text
from sedtrack.files.names import LOCK_FILE, MANIFEST_FILE, OUTPUT_NAME, STAGING_PREFIX

#: The names sedtrack keeps in every output folder for itself (never outputs, never foreign).
OWN_NAMES = (LOCK_FILE, MANIFEST_FILE)
#: How long (s) a writer waits for the lock of a holder that has died to be released by
#: the worker processes it left, which end within moments (:func:`_flock`).
LOCK_GRACE_S = 10.0


class Busy(ValueError):
    """Another live sedtrack holds the lock of an output folder."""


class OutputConflict(ValueError):
    """An output would replace a file that sedtrack did not write."""


# -------------------------------------------------------------- outputs apart from inputs


def _relation(location: Path, folder: Path) -> str | None:
    """How an output location overlaps an experiment folder's inputs (resolved paths),
    or None when it does not: its own ``sedtrack/`` folder holds no input."""
    if location == folder:
        return "is"
    if folder.is_relative_to(location):
        return "contains"
    if location.is_relative_to(folder) and not location.is_relative_to(folder / OUTPUT_NAME):
        return "lies inside"
    return None


def check_outputs(
    outdirs: Mapping[Path, Path],
    others: Iterable[Path] = (),
    outside_inputs: Mapping[Path, Iterable[Path]] | None = None,
) -> None:
    """Refuse, before anything is written, outputs that would overlap inputs.

    ``outdirs`` maps each experiment folder to its output folder; ``others`` are further
    output locations (the batch folder); ``outside_inputs`` the input files of a folder
    that lie outside it (a camera file allowed outside).  An output location that is,
    contains or lies inside an experiment folder (other than that folder's own
    ``sedtrack/``), or contains an input outside it, and two folders sharing one output
    folder, are each a ValueError naming both paths.
    """
    folders = {f: f.resolve() for f in outdirs}
    locations = [(f, o, o.resolve()) for f, o in outdirs.items()]
    locations += [(None, o, Path(o).resolve()) for o in others]
    owners: dict[Path, Path] = {}
    for folder, out, real in locations:
        if folder is not None:
            if real in owners:
                raise ValueError(
                    f"{owners[real]} and {folder} would both write to {out}: two experiment "
                    "folders cannot share one output folder"
                )
            owners[real] = folder
        for other, other_real in folders.items():
            how = _relation(real, other_real)
            if how is not None:
                raise ValueError(
                    f"output folder {out} {how} the experiment folder {other}: sedtrack never "
                    "writes among an experiment's inputs; choose an output folder outside "
                    f"every experiment folder (or leave out -o to write into each one's "
                    f"{OUTPUT_NAME}/)"
                )
        for other, files in (outside_inputs or {}).items():
            for f in files:
                if Path(f).resolve().is_relative_to(real):
                    raise ValueError(
                        f"output folder {out} contains {f}, an input of {other}: choose an "
                        "output folder that holds none of the inputs"
                    )


# ------------------------------------------------------------------------------ the lock


def _holder(folder: Path) -> dict:
    return {
        "folder": str(folder),
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv else "",
    }


def _read_holder(fd: int) -> dict:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        data = json.loads(os.read(fd, 1 << 16) or b"{}")
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def describe(holder: Mapping) -> str:
    """A lock holder's record in words: pid, host, start time, command."""
    return (
        f"pid {holder.get('pid', '?')} on host {holder.get('host', '?')}, since "
        f"{holder.get('started', '?')} ({holder.get('command') or 'command unknown'})"
    )


def alive(pid) -> bool:
    """Whether process ``pid`` of this host runs (or may: one we may not signal)."""
    try:
        os.kill(int(pid), 0)
    except PermissionError:
        return True
    except (OSError, ValueError, TypeError, OverflowError):
        return False
    return True


def _flock(fd: int) -> None:
    """Take ``flock`` on ``fd`` or raise :class:`Busy` naming the holder.

    A holder of this host that has died while the lock is still held left worker
    processes (they inherit the lock and end within moments of it,
    :mod:`sedtrack.pipeline.batch`): wait up to :data:`LOCK_GRACE_S` for them.
    """
    deadline = time.monotonic() + LOCK_GRACE_S
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except OSError as err:
            if err.errno not in (errno.EAGAIN, errno.EACCES):
                raise
        holder = _read_holder(fd)
        orphans = holder.get("host") == socket.gethostname() and not alive(holder.get("pid"))
        if not orphans or time.monotonic() > deadline:
            ended = " (it has ended, but processes it started still hold the lock)"
            raise Busy(
                f"{holder.get('folder', 'the output folder')} is being written by another "
                f"sedtrack: {describe(holder)}{ended if orphans else ''}; wait for it to "
                "finish (or stop it), then run again"
            )
        time.sleep(0.05)


@contextmanager
def folder_lock(folder: str | os.PathLike) -> Iterator[dict | None]:
    """Hold the lock of the output folder ``folder`` (made when missing) while inside.

    Yields the record of a stale lock taken over (its holder died without releasing it;
    None when there was none).  Raises :class:`Busy` naming the holder (pid, host, start,
    command) when a live process holds it.  The lock is ``flock`` on
    :data:`~sedtrack.files.names.LOCK_FILE`, which the kernel releases whatever ends
    its holder; the file is removed on release, and ``folder`` too when this call made
    it and it is still empty.
    """
    folder = Path(folder)
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_FILE
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            _flock(fd)
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False  # its holder removed it after we opened it: lock the new one
        if same:
            break
        os.close(fd)
    try:
        stale = _read_holder(fd) or None
        record = json.dumps(_holder(folder)).encode()
        os.ftruncate(fd, 0)
        os.pwrite(fd, record, 0)
        yield stale
    finally:
        path.unlink(missing_ok=True)
        os.close(fd)
        if created:
            with suppress(OSError):
                folder.rmdir()  # made for the lock and left empty (its step failed)


# -------------------------------------------------------------------------- the manifest


def read_manifest(folder: Path) -> dict[str, list[str]]:
    """The manifest of ``folder``: each file sedtrack wrote (relative path) → its possible
    hashes (two while a commit moves it, one otherwise); empty when absent or unreadable."""
    try:
        data = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
        files = data["files"]
        return {str(k): [str(h) for h in v] for k, v in files.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _write_manifest(folder: Path, files: Mapping[str, Iterable[str]]) -> None:
    entries = {rel: sorted(set(h)) for rel, h in sorted(files.items())}
    write_json(folder / MANIFEST_FILE, {"files": entries})


def _digest(path: Path) -> str | None:
    """The hash of a regular file, None for anything else (missing, a folder, a device)."""
    try:
        if not path.is_file():
            return None
        return file_digest(path)
    except OSError:
        return None


def _text_digest(name: str, text: str) -> str:
    """:func:`~sedtrack.files.io.file_digest` of a file named ``name`` holding ``text``."""
    import hashlib

    return hashlib.sha256(name.encode() + text.encode("utf-8")).hexdigest()


def owns(folder: Path, rel: str, manifest: Mapping[str, list[str]] | None = None) -> bool:
    """True when ``folder/rel`` is a file sedtrack wrote and nobody changed since."""
    manifest = read_manifest(folder) if manifest is None else manifest
    digest = _digest(folder / rel)
    return digest is not None and digest in manifest.get(rel, ())


def foreign(folder: Path, ignore: Iterable[Path] = ()) -> list[str]:
    """The entries of ``folder`` that sedtrack did not write (files or folders, sorted):
    what it found there and left alone.  ``ignore``: paths of other output folders inside
    it (a batch folder holds its members' folders)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    manifest = read_manifest(folder)
    skip = [Path(p) for p in ignore]
    out = []
    for entry in sorted(folder.iterdir()):
        name = entry.name
        if name in OWN_NAMES or name.startswith(STAGING_PREFIX):
            continue
        if any(p == entry or p.is_relative_to(entry) for p in skip):
            continue
        if entry.is_dir() and not entry.is_symlink():
            inside = [p for p in entry.rglob("*") if not p.is_dir()]
            mine = all(owns(folder, p.relative_to(folder).as_posix(), manifest) for p in inside)
            if inside and mine:
                continue
        elif owns(folder, name, manifest):
            continue
        out.append(name + ("/" if entry.is_dir() else ""))
    return out


# ------------------------------------------------------------------------------ commits


def _files_under(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def clean_staging(folder: Path) -> None:
    """Remove the staging folders a killed writer left in ``folder``."""
    if folder.is_dir():
        for entry in folder.iterdir():
            if entry.name.startswith(STAGING_PREFIX) and entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)


@contextmanager
def staged(folder: str | os.PathLike) -> Iterator[Path]:
    """A fresh staging folder inside ``folder``, removed on leaving (whatever happens)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))
    try:
        yield staging
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def commit(
    folder: Path,
    staging: Path,
    stamp_name: str | None = None,
    stamp: Mapping[str, Any] | None = None,
    previous: Iterable[str] = (),
) -> list[str]:
    """Move every file of ``staging`` into ``folder``; return the files kept (see below).

    Each target must be absent or sedtrack's (:func:`owns`), else :class:`OutputConflict`
    names it and nothing moves.  ``previous`` are the files this step wrote last time:
    those it no longer writes are removed when they are still sedtrack's, and kept (and
    returned) when someone changed them.  With ``stamp_name``, the stamp ``stamp`` plus
    the new files' hashes (``"outputs"``) is written last.  The manifest lists the new
    content before any file moves, so an interrupted commit leaves only files it owns.
    """
    folder, staging = Path(folder), Path(staging)
    new = {rel: file_digest(staging / rel) for rel in _files_under(staging)}
    manifest = read_manifest(folder)
    targets = list(new) + ([stamp_name] if stamp_name else [])
    clash = [r for r in targets if (folder / r).exists() and not owns(folder, r, manifest)]
    if clash:
        raise OutputConflict(_conflict(folder, clash))
    stale = [r for r in previous if r not in new and (folder / r).exists()]
    removable = [r for r in stale if owns(folder, r, manifest)]
    kept = [r for r in stale if r not in removable]
    stamp_text = None
    if stamp_name is not None:
        stamp_text = json.dumps({**(stamp or {}), "outputs": new}, indent=2, sort_keys=True)
        stamp_text += "\n"
    final = {r: [h] for r, h in new.items()}
    if stamp_text is not None:
        final[stamp_name] = [_text_digest(stamp_name, stamp_text)]
    pending = {}
    for rel, hashes in final.items():
        now = _digest(folder / rel)
        pending[rel] = hashes + ([now] if now is not None and now in manifest.get(rel, ()) else [])
    untouched = {
        r: h for r, h in manifest.items() if r not in final and r not in kept and r not in removable
    }
    _write_manifest(folder, {**untouched, **{r: manifest[r] for r in removable}, **pending})
    for rel in new:
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / rel, folder / rel)
    for rel in removable:
        (folder / rel).unlink(missing_ok=True)
    if stamp_text is not None:
        write_text(folder / stamp_name, stamp_text)
    kept_now = {r: h for r, h in untouched.items() if (folder / r).exists()}
    _write_manifest(folder, {**kept_now, **final})
    return kept


def check_replaceable(folder: str | os.PathLike, names: Iterable[str]) -> None:
    """Raise :class:`OutputConflict` unless each of ``names`` in ``folder`` is absent or
    sedtrack's: the check :func:`commit` makes, made before the work that would end in it."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    clash = [n for n in names if (folder / n).exists() and not owns(folder, n, manifest)]
    if clash:
        raise OutputConflict(_conflict(folder, clash))


def _conflict(folder: Path, clash: Sequence[str]) -> str:
    return (
        f"{folder}: {', '.join(clash)}: not written by sedtrack (or changed since it "
        "was): sedtrack replaces only its own files; move them away, or write "
        "elsewhere with -o"
    )


def destination(staging: str | os.PathLike) -> Path:
    """The folder a step's files go to from its staging folder (which lies inside it), for
    a step that writes relative links; any other folder is its own destination."""
    staging = Path(staging)
    return staging.parent if staging.name.startswith(STAGING_PREFIX) else staging


def write_owned(folder: str | os.PathLike, name: str, write: Callable[[Path], Any]) -> Path:
    """Write one file ``folder/name`` with ``write(path)`` through a staging folder and
    :func:`commit` (so only a file of sedtrack's is ever replaced); return its path."""
    folder = Path(folder)
    with staged(folder) as staging:
        write(staging / name)
        commit(folder, staging)
    return folder / name


# ------------------------------------------------------------------------------- stamps


def stamp_of(inputs: Iterable[str | os.PathLike], settings: Mapping[str, Any]) -> dict:
    """The stamp of a step before it runs: its input files' hashes, its settings, the
    version (:func:`commit` adds the hashes of its outputs)."""
    return {
        "sedtrack": __version__,
        "inputs": {str(Path(p)): file_digest(p) for p in sorted(map(str, inputs))},
        "settings": json.loads(json.dumps(settings, sort_keys=True, default=str)),
    }


def read_stamp(path: str | os.PathLike) -> dict | None:
    """The stamp in ``path``, or None when absent or unreadable."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def is_current(folder: Path, recorded: Mapping | None, stamp: Mapping) -> bool:
    """True when the stamp ``recorded`` (read from ``folder``) equals ``stamp`` and every
    output it lists is in ``folder`` with its recorded hash."""
    if recorded is None or not isinstance(recorded.get("outputs"), dict):
        return False
    if any(recorded.get(k) != v for k, v in stamp.items()):
        return False
    return all(_digest(folder / rel) == h for rel, h in recorded["outputs"].items())


@dataclass(frozen=True)
class StepRun:
    """What :func:`run_step` did: ``ran`` (False: skipped as current), the step's return
    value (None when skipped) and the earlier outputs ``kept`` because someone changed them."""

    ran: bool
    result: Any = None
    kept: tuple[str, ...] = ()


def run_step(
    folder: str | os.PathLike,
    stamp_name: str,
    inputs: Iterable[str | os.PathLike],
    settings: Mapping[str, Any],
    step: Callable[[Path], Any],
    force: bool = False,
) -> StepRun:
    """Run ``step(staging)`` unless its stamp in ``folder`` is current (or ``force``), then
    :func:`commit` what it wrote in ``staging`` and the stamp.

    A step that raises leaves ``folder`` as it was.  The caller holds the folder's lock
    (:func:`folder_lock`).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    clean_staging(folder)
    stamp = stamp_of(list(inputs), settings)
    recorded = read_stamp(folder / stamp_name)
    if not force and is_current(folder, recorded, stamp):
        return StepRun(False)
    previous = list((recorded or {}).get("outputs") or {})
    with staged(folder) as staging:
        result = step(staging)
        kept = commit(folder, staging, stamp_name, stamp, previous)
    return StepRun(True, result, tuple(kept))
