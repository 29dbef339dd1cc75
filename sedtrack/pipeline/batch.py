"""The batch runner behind ``sedtrack run``: every experiment folder under a root, then the batch.

An *experiment folder* is a folder holding ``experiment.toml`` (docs/architecture.md,
"Folders").  Each one is dispatched on its ``kind`` to a *step*, a plain function
``step(folder, outdir, settings) -> dict`` taken from a registry (kind -> step), and
run on an injected :class:`concurrent.futures.Executor` (a local process pool by
default, or a Dask cluster's, :func:`scheduler_executor`).  After the members, a *batch
step* ``batch_step(results, batch_dir, settings) -> dict`` sees every member's result.
Both write into a staging folder inside their output folder
(:func:`sedtrack.files.outputs.destination` names the folder it goes to).

Guarantees:

- Outputs never overlap inputs: outputs go to ``<folder>/sedtrack/``, or with ``out``
  to ``OUT/<folder relative to ROOT>/`` (``OUT/<folder name>/`` for the usual flat
  layout), and a plan in which an output folder is, contains or lies inside an
  experiment folder, or two folders share one, is refused before anything is written
  (:func:`sedtrack.pipeline.folders.plan_outputs`).  Only files sedtrack wrote (its
  manifest lists them) are replaced or removed; anything else found in an output folder
  stays and is reported (:attr:`MemberResult.foreign`).
- One writer per output folder: the main process holds the lock of every output
  folder of the run (:func:`sedtrack.files.outputs.folder_lock`); a second run on any of
  them is refused, naming the holder.
- One folder's failure never stops the others: the exception is caught in the worker
  and reported with its reason; the exit status of ``sedtrack run`` is non-zero.  A
  step that finishes but could not do what it was asked (a fit the settings ask for
  failed) says so in its summary (:data:`sedtrack.files.names.FAILED_KEY`, the
  reason): its folder is failed too, with its outputs kept (they show why), and stays
  failed when a rerun finds its stamp current.  A
  worker process that dies outright (a crash in native code) breaks a process pool;
  the folders it took down are redone one by one in fresh processes, so only the
  culprit fails.
- Resumable: a member is skipped when its stamp (hashes of its input files, its
  settings, the step's name, the sedtrack version) is current and every output it
  lists is in place with its hash (:func:`sedtrack.files.outputs.run_step`); the batch
  step's inputs are the members' stamps and summaries, so it is redone whenever any
  member's inputs or results change.
- No corrupt output after a kill: a step's files move into place only once it has
  finished, and its stamp is written after them.  Worker processes end when the main
  process ends, whatever ends it (they watch their parent); Ctrl-C stops the workers
  and raises KeyboardInterrupt.  Rerunning the same command finishes the work.

The shared file system is assumed: with a Dask cluster, every worker must see ROOT and
OUT under the same paths (and a Ctrl-C leaves the cluster's running tasks to finish).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd

from sedtrack.files import io, outputs
from sedtrack.files.accuracy import DEFAULT
from sedtrack.files.columns import summary_to_disk
from sedtrack.files.experiment import camera_files, read_experiment
from sedtrack.files.names import (
    BATCH_REPORT,
    BATCH_STAMP,
    BATCH_SUMMARY_CSV,
    BATCH_SUMMARY_JSON,
    FAILED_KEY,
    OUTPUT_NAME,
    STAMP_FILE,
    SUMMARY_FILE,
)
from sedtrack.files.outputs import check_outputs
from sedtrack.files.progress import Progress, closing_summary, stage
from sedtrack.fits.settings import ModelFitSettings, find_fit_settings
from sedtrack.pipeline.folders import find_experiments, member_inputs, output_dir
from sedtrack.pipeline.steps import (
    ALLOW_OUTSIDE,
    STEPS,
    accuracy_settings,
    allows_outside,
    with_accuracy,
)
from sedtrack.reporting.batch import batch_report, summary_table

Step = Callable[[Path, Path, Mapping[str, Any]], Mapping[str, Any]]
BatchStep = Callable[[Sequence["MemberResult"], Path, Mapping[str, Any]], Mapping[str, Any]]

#: The files the batch step and the runner write into the batch folder.
BATCH_FILES = (BATCH_REPORT, BATCH_STAMP, BATCH_SUMMARY_CSV, BATCH_SUMMARY_JSON)
#: How often (s) a worker process checks that the main process still runs.
WATCH_S = 0.2


@dataclass(frozen=True)
class MemberResult:
    """What became of one experiment folder.

    ``status`` is ``"ran"`` (the step ran and finished), ``"current"`` (skipped: its
    stamp was current) or ``"failed"`` (``reason`` says why).  ``summary`` is the
    step's returned dict (re-read from ``summary.json`` when skipped).  ``foreign`` lists
    what the step found in its output folder that sedtrack did not write, and left there.
    """

    name: str
    folder: str
    outdir: str
    kind: str
    status: str
    reason: str = ""
    seconds: float = 0.0
    summary: Mapping[str, Any] = field(default_factory=dict)
    foreign: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True unless the member failed."""
        return self.status != "failed"


@dataclass(frozen=True)
class BatchResult:
    """The members' results, the batch step's result and the summary table (members);
    ``print(result)`` shows what ``sedtrack run`` prints: each folder's status, the batch
    step's, fit (c)'s, and where the summary table and the report are.  ``notes`` are
    what the run found and left alone, and the stale locks it took over."""

    members: tuple[MemberResult, ...]
    batch: MemberResult
    table: pd.DataFrame
    batch_dir: Path
    notes: tuple[str, ...] = ()

    @property
    def failed(self) -> list[MemberResult]:
        """The members (and the batch step) that failed."""
        return [r for r in self.members + (self.batch,) if not r.ok]

    def __str__(self) -> str:
        with pd.option_context("display.max_colwidth", 100, "display.width", 200):
            lines = [
                self.table[["folder", "kind", "status", "seconds", "reason"]].to_string(index=False)
            ]
        batch = self.batch
        lines.append(
            f"\nbatch step: {batch.status}" + (f" ({batch.reason})" if batch.reason else "")
        )
        if batch.ok:
            lines.append(f"fit (c): {batch.summary.get('separations status', 'not run')}")
        lines.append(
            closing_summary("sedtrack run", [(r.name, r.status, r.reason) for r in self.members])
        )
        lines.append(f"summary: {self.batch_dir / BATCH_SUMMARY_CSV}")
        if batch.ok:
            lines.append(f"report:  {self.batch_dir / BATCH_REPORT}")
        return "\n".join(lines)


@dataclass(frozen=True)
class _Task:
    """One member's work as shipped to a worker (picklable: plain fields only).
    ``stamp_before`` is the :func:`_identity` of the member's stamp when the run took the
    lock: a stamp that is no longer that one was written by this run."""

    name: str
    folder: str
    outdir: str
    kind: str
    step: Step
    settings: Mapping[str, Any]
    force: bool
    stamp_before: tuple[int, int, int] | None = None


def default_steps() -> dict[str, Step]:
    """The registry of the kinds whose science exists: kind -> step
    (:mod:`sedtrack.pipeline.steps`).

    A kind missing here is reported by :func:`run_batch` as failed with the reason
    "no step for kind ... yet".
    """
    return dict(STEPS)


def _step_name(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def _read_summary(outdir: Path) -> dict | None:
    try:
        return json.loads((outdir / SUMMARY_FILE).read_text())
    except (OSError, ValueError):
        return None


def _identity(path: Path) -> tuple[int, int, int] | None:
    """Which writing of ``path`` is there: (device, inode, mtime in ns); None when absent.

    Every write is a new file renamed over the existing one (:func:`sedtrack.files.io.write_text`),
    made while that one still exists, so a rewritten file never keeps its inode: the
    test does not depend on the clock's resolution.
    """
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_mtime_ns)


def _run_member(task: _Task) -> MemberResult:
    """Run one member in a worker; every exception becomes a failed result."""
    start = time.perf_counter()
    outdir, folder = Path(task.outdir), Path(task.folder)
    base = dict(name=task.name, folder=task.folder, outdir=task.outdir, kind=task.kind)

    def step(staging: Path) -> dict:
        summary = task.step(folder, staging, task.settings)
        if not isinstance(summary, Mapping):
            raise TypeError(f"the step returned {type(summary).__name__}, not a dict")
        summary = dict(summary)
        io.write_json(staging / SUMMARY_FILE, summary)
        return summary

    try:
        inputs = member_inputs(folder, outdir, allows_outside(task.settings))
        settings = {
            "kind": task.kind,
            "step": _step_name(task.step),
            "settings": _stamped(task.settings),
        }
        run = outputs.run_step(outdir, STAMP_FILE, inputs, settings, step, task.force)
        # a member whose pool broke after it had finished is redone and found current:
        # it ran all the same, in this run (its stamp is not the one found at the start)
        ran = run.ran or _identity(outdir / STAMP_FILE) != task.stamp_before
        summary = _read_summary(outdir) or {}
        return MemberResult(
            **base,
            status="failed" if summary.get(FAILED_KEY) else ("ran" if ran else "current"),
            reason=str(summary.get(FAILED_KEY) or ""),
            seconds=time.perf_counter() - start,
            summary=summary,
            foreign=tuple(outputs.foreign(outdir)) if run.ran else (),
        )
    except Exception as err:  # one folder's failure never stops the others
        return MemberResult(
            **base,
            status="failed",
            reason=f"{type(err).__name__}: {err}",
            seconds=time.perf_counter() - start,
        )


def _run_batch_step(
    batch_step: BatchStep,
    members: Sequence[MemberResult],
    batch_dir: Path,
    settings: Mapping[str, Any],
    force: bool,
) -> MemberResult:
    """The batch step, stamped by the members' stamps and summaries."""
    start = time.perf_counter()
    base = dict(name="(batch)", folder="", outdir=str(batch_dir), kind="batch")
    inputs = [Path(m.outdir) / f for m in members if m.ok for f in (STAMP_FILE, SUMMARY_FILE)]
    stamp_settings = {
        "step": _step_name(batch_step),
        "settings": _stamped(settings),
        "members": [[m.name, m.kind, m.status == "failed", m.reason] for m in members],
    }

    def step(staging: Path) -> dict:
        summary = dict(batch_step(members, staging, settings))
        io.write_json(staging / BATCH_SUMMARY_JSON, summary)
        return summary

    try:
        run = outputs.run_step(batch_dir, BATCH_STAMP, inputs, stamp_settings, step, force)
        summary = (
            run.result if run.ran else json.loads((batch_dir / BATCH_SUMMARY_JSON).read_text())
        )
        return MemberResult(
            **base,
            status="failed" if summary.get(FAILED_KEY) else ("ran" if run.ran else "current"),
            reason=str(summary.get(FAILED_KEY) or ""),
            seconds=time.perf_counter() - start,
            summary=summary,
        )
    except Exception as err:
        return MemberResult(
            **base,
            status="failed",
            reason=f"{type(err).__name__}: {err}",
            seconds=time.perf_counter() - start,
        )


def _executor_failure(task: _Task, err: BaseException) -> MemberResult:
    reason = (
        "its worker process died (a crash or a kill)"
        if isinstance(err, BrokenProcessPool)
        else f"the executor could not run it: {type(err).__name__}: {err}"
    )
    return _failed(task.name, task.folder, task.outdir, task.kind, reason)


def _failed(name, folder, outdir, kind, reason) -> MemberResult:
    """A member that failed outside its step (its experiment.toml, its kind, its worker)."""
    return MemberResult(
        name=name, folder=str(folder), outdir=str(outdir), kind=kind, status="failed", reason=reason
    )


def _with_fit(settings: dict, fit: ModelFitSettings, step: str, folder: str | None = None) -> dict:
    """``settings`` plus the fit settings ``step`` on ``folder`` reads (none: unchanged)."""
    sections = fit.for_step(step, folder)
    return settings if sections is None else {**settings, "fit": sections}


def _stamped(settings: Mapping[str, Any]) -> Mapping[str, Any]:
    """``settings`` as a stamp holds them: the fit settings as their record."""
    fit = settings.get("fit")
    return settings if fit is None else {**settings, "fit": fit.record()}


def _watch_parent(parent: int, stop) -> None:
    """A worker's watch: end the process when its parent is gone or ``stop`` is set."""
    while not stop.wait(WATCH_S):
        if os.getppid() != parent:
            break
    os._exit(1)


def _worker_init(main_pid: int, stop) -> None:
    """Set up a local pool's worker: Ctrl-C is the main process's to handle, and the
    worker ends within :data:`WATCH_S` of the main process's end (any signal, SIGKILL
    too) or of its ``stop``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    if parent != main_pid and not outputs.alive(main_pid):
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent, stop), daemon=True).start()


@contextmanager
def _local_pool(workers: int):
    """A process pool whose workers end with the main process (:func:`_worker_init`) and,
    on an exception here (Ctrl-C among them), at once, their tasks abandoned."""
    stop = multiprocessing.get_context().Event()
    pool = ProcessPoolExecutor(
        max_workers=workers, initializer=_worker_init, initargs=(os.getpid(), stop)
    )
    try:
        yield pool
    except BaseException:
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _collect(
    executor: Executor, tasks: Sequence[_Task], results: list, progress: Progress
) -> list[_Task]:
    """Run ``tasks`` on ``executor`` into ``results``, each finished one shown by
    ``progress``; return those a broken pool lost (those it took down, and those it
    refused because it broke while they were handed in)."""
    futures, lost = {}, []
    for t in tasks:
        try:
            futures[executor.submit(_run_member, t)] = t
        except BrokenProcessPool:
            lost.append(t)
    try:
        for fut in as_completed(futures):
            try:
                results.append(fut.result())
            except BrokenProcessPool:
                lost.append(futures[fut])
                continue
            except Exception as err:  # the executor could not run it (pickling, a lost worker)
                results.append(_executor_failure(futures[fut], err))
            r = results[-1]
            progress.done(r.name, r.status, r.reason, r.seconds)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    return lost


def run_batch(
    root: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    steps: Mapping[str, Step] | None = None,
    batch_step: BatchStep | None = None,
    settings: Mapping[str, Any] | None = None,
    executor: Executor | None = None,
    jobs: int | None = None,
    force: bool = False,
    fit: ModelFitSettings | None = None,
    allow_outside: bool = False,
    show_progress: bool = True,
    accuracy: str = DEFAULT,
) -> BatchResult:
    """Run every experiment folder under ``root``, then the batch step.

    Parameters
    ----------
    root : path
        The folder to search (it may itself be an experiment folder).
    out : path, optional
        Output root; members go to ``out/<folder relative to root>/``.  Default: each
        folder's own ``sedtrack/`` subfolder, the batch outputs to ``root/sedtrack/``.
        It may not be, contain or lie inside an experiment folder (ValueError).
    steps : mapping kind -> step, optional
        The registry; default :func:`default_steps`.  A step is a picklable function
        ``step(folder, outdir, settings) -> dict`` that writes only into ``outdir``.
    batch_step : callable, optional
        ``batch_step(members, batch_dir, settings) -> dict``; default: the batch report
        (:func:`batch_report`).
    settings : mapping, optional
        JSON-serialisable settings handed to every step and recorded in the stamps.
    executor : concurrent.futures.Executor, optional
        Where the members run; default a local ``ProcessPoolExecutor(max_workers=jobs)``,
        shut down on return.  An injected executor is left running.
    jobs : int, optional
        Worker processes of the default pool (default: the number of CPUs).
    force : bool
        Redo every step even when its stamp is current.
    fit : ModelFitSettings, optional
        The model-fit settings (:mod:`sedtrack.fits.settings`); default ``ROOT/fit.toml``
        when it exists, else none (the fits that need them are skipped, saying so).
        Each step gets the sections it reads as ``settings["fit"]``
        (:meth:`~sedtrack.fits.settings.ModelFitSettings.for_step`), so they are in its
        stamp: a changed section reruns the steps that read it (a pair folder that
        ``[rotations] folders`` does not match keeps only that fact), and a rerun pair
        step tracks again.
    allow_outside : bool
        Let camera files lie outside their experiment folder (they are hashed into the
        stamp like any input; the output folders may not contain them).  Without it, a
        folder whose camera file lies outside it fails before its step runs, as does one
        whose camera file is a device or a pipe
        (:func:`sedtrack.files.experiment.camera_file`).
    show_progress : bool
        Show the finished folders (:class:`sedtrack.files.progress.Progress`: a bar on a
        terminal, else a line per folder with the time left).
    accuracy : str
        ``fast``, ``default`` or ``reference`` (:mod:`sedtrack.files.accuracy`): the
        tracking's background, fit (b)'s starts and profiles and fit (c)'s ensemble grid
        (:func:`~sedtrack.pipeline.steps.with_accuracy`); in the stamps unless ``default``.

    Returns
    -------
    BatchResult
        Also writes the summary table to ``batch-summary.csv`` in the batch folder.

    Raises
    ------
    ValueError
        Outputs that would overlap inputs, another run holding an output folder
        (:class:`sedtrack.files.outputs.Busy`), batch files that are not sedtrack's.
    """
    root = Path(root).resolve()
    out = Path(out).resolve() if out is not None else None
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs = {jobs}: must be at least 1")
    steps = default_steps() if steps is None else dict(steps)
    batch_step = batch_report if batch_step is None else batch_step
    settings = (
        dict(settings or {})
        | ({ALLOW_OUTSIDE: True} if allow_outside else {})
        | accuracy_settings(accuracy)
    )
    fit = with_accuracy(find_fit_settings(root) if fit is None else fit, accuracy)
    batch_dir = out if out is not None else root / OUTPUT_NAME
    folders = find_experiments(root, exclude=[out] if out is not None else [])
    if not folders:
        raise ValueError(f"no experiment folders (holding experiment.toml) under {root}")

    tasks, results, outdirs, outside = [], [], {}, {}
    for folder in folders:
        name = folder.relative_to(root).as_posix() if folder != root else folder.name
        outdir = outdirs[folder] = output_dir(folder, root, out)
        try:
            kind = read_experiment(folder).kind
        except (OSError, ValueError) as err:
            results.append(_failed(name, folder, outdir, "?", str(err)))
            continue
        try:  # camera files outside the folder (unless allowed) and devices: before any step
            cameras = camera_files(folder, allow_outside)
        except (OSError, ValueError) as err:
            results.append(_failed(name, folder, outdir, kind, str(err)))
            continue
        outside[folder] = [c for c in cameras if not c.is_relative_to(folder)]
        if kind not in steps:
            results.append(_failed(name, folder, outdir, kind, f"no step for kind {kind!r} yet"))
            continue
        tasks.append(
            _Task(
                name,
                str(folder),
                str(outdir),
                kind,
                steps[kind],
                _with_fit(settings, fit, kind, folder.name),
                force,
            )
        )
    check_outputs(outdirs, [batch_dir], outside)

    notes = []
    progress = Progress(len(tasks) + len(results), "sedtrack run", "folder", show=show_progress)
    for r in results:  # failed before they ran: their experiment.toml, their kind
        progress.done(r.name, r.status, r.reason)
    with ExitStack() as held:
        for where in sorted({batch_dir, *(Path(t.outdir) for t in tasks)}):
            stale = held.enter_context(outputs.folder_lock(where))
            if stale:
                notes.append(f"{where}: took over the lock left by {outputs.describe(stale)}")
        outputs.check_replaceable(batch_dir, BATCH_FILES)
        tasks = [replace(t, stamp_before=_identity(Path(t.outdir) / STAMP_FILE)) for t in tasks]
        with ExitStack() as stack:
            if executor is None and tasks:
                workers = min(jobs or os.cpu_count() or 1, len(tasks))
                executor = stack.enter_context(_local_pool(workers))
            lost = _collect(executor, tasks, results, progress) if tasks else []
        # A worker process that died (a crash in native code, killed) breaks the whole pool
        # and every task still in it: redo those one by one, each in a fresh process, so
        # only the culprit fails (one that had finished is found current, and "ran").
        for task in sorted(lost, key=lambda t: t.name):
            with _local_pool(1) as alone:
                try:
                    results.append(alone.submit(_run_member, task).result())
                except Exception as err:
                    results.append(_executor_failure(task, err))
            r = results[-1]
            progress.done(r.name, r.status, r.reason, r.seconds)
        progress.close()

        members = tuple(sorted(results, key=lambda r: r.name))
        with stage("sedtrack run: batch step (batch report, fit c)", show=show_progress):
            batch = _run_batch_step(
                batch_step, members, batch_dir, _with_fit(settings, fit, "batch"), force
            )
        table = summary_table(members)
        outputs.write_owned(
            batch_dir, BATCH_SUMMARY_CSV, lambda p: io.write_csv(p, summary_to_disk(table))
        )
    ignore = [Path(m.outdir) for m in members]
    for m in members:
        if m.foreign:
            notes.append(f"{m.outdir}: left alone, not written by sedtrack: {', '.join(m.foreign)}")
    if batch.status == "ran":
        left = outputs.foreign(batch_dir, ignore)
        if left:
            notes.append(f"{batch_dir}: left alone, not written by sedtrack: {', '.join(left)}")
    return BatchResult(
        members=members, batch=batch, table=table, batch_dir=batch_dir, notes=tuple(notes)
    )


@contextmanager
def scheduler_executor(address: str, timeout_s: float = 30.0):
    """Yield a Dask cluster's executor, ``distributed.Client(address).get_executor()``.

    Needs the optional ``dask`` extra; the client is closed on exit.  A scheduler that
    cannot be reached within ``timeout_s`` is a ``ValueError`` naming the address.
    """
    try:
        from distributed import Client
    except ImportError as err:
        raise ValueError("--scheduler needs the dask extra: pip install 'sedtrack[dask]'") from err
    try:
        client = Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as err:
        raise ValueError(f"--scheduler {address}: cannot reach the scheduler ({err})") from err
    with client:
        # pure=False: two members never share one result because their arguments look alike
        executor = client.get_executor(pure=False)
        try:
            yield executor
        finally:
            executor.shutdown()
