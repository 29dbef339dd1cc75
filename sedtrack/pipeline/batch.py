"""The batch runner behind ``sedtrack run``: every experiment folder under a root, then the batch.

An *experiment folder* is a folder holding ``experiment.toml`` (docs/architecture.md,
"Folders").  Each one is dispatched on its ``kind`` to a *step*, a plain function
``step(folder, outdir, settings) -> dict`` taken from a registry (kind -> step), and
run on an injected :class:`concurrent.futures.Executor` (a local process pool by
default, or a Dask cluster's, :func:`scheduler_executor`).  After the members, a *batch
step* ``batch_step(results, batch_dir, settings) -> dict`` sees every member's result.

Guarantees:

- One folder's failure never stops the others: the exception is caught in the worker
  and reported with its reason; the exit status of ``sedtrack run`` is non-zero.  A
  worker process that dies outright (a crash in native code) breaks a process pool;
  the folders it took down are redone one by one in fresh processes, so only the
  culprit fails.
- Outputs go to ``<folder>/sedtrack/``, or with ``out`` to ``OUT/<folder relative to
  ROOT>/`` (``OUT/<folder name>/`` for the usual flat layout).
- Resumable: a member is skipped when the stamp of :func:`sedtrack.files.io.run_step`
  (hashes of its input files, its settings, the step's name, the sedtrack version)
  is current; the batch step's inputs are the members' stamps and summaries, so it
  is redone whenever any member's inputs or results change.
- No corrupt output after a kill: a member's step writes into a hidden staging folder
  that replaces the output folder only once the step has finished, and the stamp is
  written after that.  A visible output folder is therefore always one step's whole
  output; a leftover staging folder is removed by the next run.

The shared file system is assumed: with a Dask cluster, every worker must see ROOT and
OUT under the same paths.  Two runs must not work on the same outputs at once.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from sedtrack.files import io
from sedtrack.files.columns import summary_to_disk
from sedtrack.files.experiment import read_experiment
from sedtrack.files.names import (
    BATCH_REPORT,
    BATCH_STAMP,
    BATCH_SUMMARY_CSV,
    BATCH_SUMMARY_JSON,
    OUTPUT_NAME,
    STAMP_FILE,
    SUMMARY_FILE,
)
from sedtrack.files.progress import Progress, closing_summary, stage
from sedtrack.fits.settings import ModelFitSettings, find_fit_settings
from sedtrack.pipeline.folders import find_experiments, member_inputs, output_dir
from sedtrack.pipeline.steps import STEPS
from sedtrack.reporting.batch import batch_report, summary_table

Step = Callable[[Path, Path, Mapping[str, Any]], Mapping[str, Any]]
BatchStep = Callable[[Sequence["MemberResult"], Path, Mapping[str, Any]], Mapping[str, Any]]


@dataclass(frozen=True)
class MemberResult:
    """What became of one experiment folder.

    ``status`` is ``"ran"`` (the step ran and finished), ``"current"`` (skipped: its
    stamp was current) or ``"failed"`` (``reason`` says why).  ``summary`` is the
    step's returned dict (re-read from ``summary.json`` when skipped).
    """

    name: str
    folder: str
    outdir: str
    kind: str
    status: str
    reason: str = ""
    seconds: float = 0.0
    summary: Mapping[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True unless the member failed."""
        return self.status != "failed"


@dataclass(frozen=True)
class BatchResult:
    """The members' results, the batch step's result and the summary table (members);
    ``print(result)`` shows what ``sedtrack run`` prints: each folder's status, the batch
    step's, fit (c)'s, and where the summary table and the report are."""

    members: tuple[MemberResult, ...]
    batch: MemberResult
    table: pd.DataFrame
    batch_dir: Path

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
    """One member's work as shipped to a worker (picklable: plain fields only)."""

    name: str
    folder: str
    outdir: str
    kind: str
    step: Step
    settings: Mapping[str, Any]
    force: bool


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


def _staged(task: _Task) -> Callable[[], dict]:
    """The member's step run into a staging folder that then replaces ``outdir``."""
    outdir = Path(task.outdir)
    staging = outdir.with_name(f".{outdir.name}.partial")
    old = outdir.with_name(f".{outdir.name}.old")

    def step() -> dict:
        for leftover in (staging, old):
            shutil.rmtree(leftover, ignore_errors=True)
        staging.mkdir(parents=True)
        try:
            summary = task.step(Path(task.folder), staging, task.settings)
            if not isinstance(summary, Mapping):
                raise TypeError(f"the step returned {type(summary).__name__}, not a dict")
            summary = dict(summary)
            io.write_json(staging / SUMMARY_FILE, summary)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)  # a failed step leaves nothing
            raise
        if outdir.exists():
            os.replace(outdir, old)
        os.replace(staging, outdir)
        shutil.rmtree(old, ignore_errors=True)
        return summary

    return step


def _run_member(task: _Task) -> MemberResult:
    """Run one member in a worker; every exception becomes a failed result."""
    start = time.perf_counter()
    outdir = Path(task.outdir)
    base = dict(name=task.name, folder=task.folder, outdir=task.outdir, kind=task.kind)
    try:
        stamp = outdir / STAMP_FILE
        if task.force or _read_summary(outdir) is None:
            stamp.unlink(missing_ok=True)
        inputs = member_inputs(Path(task.folder), outdir)
        settings = {"kind": task.kind, "step": _step_name(task.step), "settings": task.settings}
        ran = io.run_step(stamp, inputs, settings, _staged(task))
        return MemberResult(
            **base,
            status="ran" if ran else "current",
            seconds=time.perf_counter() - start,
            summary=_read_summary(outdir) or {},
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
    stamp = batch_dir / BATCH_STAMP
    inputs = [Path(m.outdir) / f for m in members if m.ok for f in (STAMP_FILE, SUMMARY_FILE)]
    stamp_settings = {
        "step": _step_name(batch_step),
        "settings": settings,
        "members": [[m.name, m.kind, m.status == "failed", m.reason] for m in members],
    }
    holder: dict = {}

    def step() -> None:
        summary = dict(batch_step(members, batch_dir, settings))
        io.write_json(batch_dir / BATCH_SUMMARY_JSON, summary)
        holder.update(summary)

    try:
        if force:
            stamp.unlink(missing_ok=True)
        ran = io.run_step(stamp, inputs, stamp_settings, step)
        summary = holder if ran else json.loads((batch_dir / BATCH_SUMMARY_JSON).read_text())
        return MemberResult(
            **base,
            status="ran" if ran else "current",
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
    show_progress: bool = True,
) -> BatchResult:
    """Run every experiment folder under ``root``, then the batch step.

    Parameters
    ----------
    root : path
        The folder to search (it may itself be an experiment folder).
    out : path, optional
        Output root; members go to ``out/<folder relative to root>/``.  Default: each
        folder's own ``sedtrack/`` subfolder, the batch outputs to ``root/sedtrack/``.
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
    show_progress : bool
        Show the finished folders (:class:`sedtrack.files.progress.Progress`: a bar on a
        terminal, else a line per folder with the time left).

    Returns
    -------
    BatchResult
        Also writes the summary table to ``batch-summary.csv`` in the batch folder.
    """
    root = Path(root).resolve()
    out = Path(out).resolve() if out is not None else None
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs = {jobs}: must be at least 1")
    steps = default_steps() if steps is None else dict(steps)
    batch_step = batch_report if batch_step is None else batch_step
    settings = dict(settings or {})
    fit = find_fit_settings(root) if fit is None else fit
    batch_dir = out if out is not None else root / OUTPUT_NAME
    folders = find_experiments(root, exclude=[out] if out is not None else [])
    if not folders:
        raise ValueError(f"no experiment folders (holding experiment.toml) under {root}")

    tasks, results = [], []
    for folder in folders:
        name = folder.relative_to(root).as_posix() if folder != root else folder.name
        outdir = output_dir(folder, root, out)
        try:
            kind = read_experiment(folder).kind
        except (OSError, ValueError) as err:
            results.append(_failed(name, folder, outdir, "?", str(err)))
            continue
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

    progress = Progress(len(tasks) + len(results), "sedtrack run", "folder", show=show_progress)
    for r in results:  # failed before they ran: their experiment.toml, their kind
        progress.done(r.name, r.status, r.reason)
    with ExitStack() as stack:
        if executor is None and tasks:
            workers = min(jobs or os.cpu_count() or 1, len(tasks))
            executor = stack.enter_context(ProcessPoolExecutor(max_workers=workers))
        futures = {executor.submit(_run_member, t): t for t in tasks}
        lost = []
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
    # A worker process that died (a crash in native code, killed) breaks the whole pool
    # and every task still in it: redo those one by one, each in a fresh process, so only
    # the culprit fails.
    for task in sorted(lost, key=lambda t: t.name):
        with ProcessPoolExecutor(max_workers=1) as alone:
            try:
                results.append(alone.submit(_run_member, task).result())
            except Exception as err:
                results.append(_executor_failure(task, err))
        r = results[-1]
        progress.done(r.name, r.status, r.reason, r.seconds)
    progress.close()

    members = tuple(sorted(results, key=lambda r: r.name))
    batch_dir.mkdir(parents=True, exist_ok=True)
    with stage("sedtrack run: batch step (batch report, fit c)", show=show_progress):
        batch = _run_batch_step(
            batch_step, members, batch_dir, _with_fit(settings, fit, "batch"), force
        )
    table = summary_table(members)
    io.write_csv(batch_dir / BATCH_SUMMARY_CSV, summary_to_disk(table))
    return BatchResult(members=members, batch=batch, table=table, batch_dir=batch_dir)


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
