"""Progress of long work, the same in every command (``run``, ``track``, ``simulate``,
``ensemble``).

Two displays, chosen by whether standard output is a terminal:

- on a terminal, a tqdm bar (on standard error) with the estimate of the time left;
- otherwise (a pipe, a log file, CI), one flushed line on standard output per finished
  task — its name, its status, its time, the elapsed time and an estimate of the time
  left (elapsed / done × remaining) — and, inside a long task, a line at most every
  :data:`EVERY_S` seconds.

:func:`starting` says a command has begun before its libraries load;
:class:`Progress` counts finished tasks (folders, cameras, ensemble tasks);
:func:`iterate` wraps a loop of many small steps (frames); :func:`stage` times one step
inside a task (tracking, fits, report); :func:`closing_summary` is the
closing "what succeeded, what failed and why" every command prints.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import TextIO

from tqdm import tqdm

#: Longest silence (s) inside a long task when standard output is not a terminal.
EVERY_S = 10.0


def on_terminal() -> bool:
    """True when standard output is a terminal (the bar), False for a pipe or file (lines)."""
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):  # replaced or closed stdout
        return False


def _seconds(s: float) -> str:
    """A duration for a person: ``42 s``, ``3 min 05 s``, ``1 h 02 min``."""
    s = max(0.0, s)
    if s < 60:
        return f"{s:.0f} s" if s >= 10 else f"{s:.1f} s"
    m, sec = divmod(int(round(s)), 60)
    if m < 60:
        return f"{m} min {sec:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


def _eta(elapsed: float, done: int, total: int | None) -> str:
    if not total or done <= 0 or done >= total:
        return ""
    return f", about {_seconds(elapsed / done * (total - done))} left"


def _line(text: str, out: TextIO | None = None) -> None:
    out = sys.stdout if out is None else out
    print(text, file=out, flush=True)


def starting(what: str, out: TextIO | None = None) -> None:
    """Off a terminal, one line at once: ``what`` has started and is loading its libraries
    (numpy, SciPy, OpenCV, matplotlib: seconds, more on a loaded machine, before the first
    progress line could be printed).  On a terminal nothing: the bar follows soon."""
    if out is not None or not on_terminal():
        _line(f"{what}: starting (loading numpy, SciPy, OpenCV, matplotlib)", out)


class Progress:
    """Finished tasks out of ``total``: ``done(name, status, reason)`` after each.

    ``what`` names the work (``"sedtrack run"``), ``unit`` one task (``"folder"``).  On a
    terminal a tqdm bar advances, each finished task written above it; otherwise a first
    line says how many tasks there are (``what: 7 folders to do``) and each call prints
    ``what: 3/7 folders: NAME STATUS in 12 s (reason); elapsed 40 s, about 53 s left``.
    ``show=False`` prints nothing.  Use as a context manager, or call :meth:`close`.
    """

    def __init__(
        self,
        total: int | None,
        what: str,
        unit: str = "step",
        *,
        show: bool = True,
        out: TextIO | None = None,
    ) -> None:
        self.total, self.what, self.unit, self.out = total, what, unit, out
        self.count = 0
        self.start = time.perf_counter()
        self.bar = None
        self.show = show
        if show and out is None and on_terminal():
            self.bar = tqdm(total=total, desc=what, unit=unit, dynamic_ncols=True)
        elif show:  # a line at once: the first task may take a while to finish
            _line(f"{what}: {f'{total} {unit}s to do' if total else 'started'}", out)

    def set_total(self, total: int) -> None:
        """The number of tasks, once it is known."""
        self.total = total
        if self.bar is not None:
            self.bar.total = total
            self.bar.refresh()

    def done(
        self, name: str, status: str = "done", reason: str = "", seconds=None, log: bool = True
    ) -> None:
        """One task finished: ``status`` in words, ``reason`` when it failed or was skipped,
        ``seconds`` what it took.  ``log=False``: on a terminal only the bar moves."""
        self.count += 1
        if not self.show:
            return
        took = "" if seconds is None else f" in {_seconds(seconds)}"
        why = f" ({reason})" if reason else ""
        if self.bar is not None:
            if log or status == "failed":
                self.bar.write(f"{self.what}: {name} {status}{took}{why}")
            self.bar.update(1)
            return
        elapsed = time.perf_counter() - self.start
        of = f"/{self.total}" if self.total else ""
        _line(
            f"{self.what}: {self.count}{of} {self.unit}s: {name} {status}{took}{why}; "
            f"elapsed {_seconds(elapsed)}{_eta(elapsed, self.count, self.total)}",
            self.out,
        )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def iterate(
    items: Iterable,
    total: int | None,
    what: str,
    unit: str = "step",
    *,
    show: bool = True,
    nested: bool = False,
    out: TextIO | None = None,
) -> Iterator:
    """Yield ``items`` while showing progress through them.

    On a terminal: a tqdm bar (``leave=False``), unless ``nested`` (an outer
    :class:`Progress` owns the terminal: nothing).  Otherwise a line at most every
    :data:`EVERY_S` seconds (``what: 120/600 frames; elapsed 10 s, about 40 s left``) and
    one at the end.  ``show=False``: the items, silently.
    """
    if not show:
        yield from items
        return
    if out is None and on_terminal():
        if nested:
            yield from items
        else:
            yield from tqdm(items, total=total, desc=what, unit=unit, leave=False)
        return
    start = last = time.perf_counter()
    n = 0
    of = f"/{total}" if total else ""
    for item in items:
        yield item
        n += 1
        now = time.perf_counter()
        if now - last >= EVERY_S:
            last = now
            elapsed = now - start
            _line(
                f"{what}: {n}{of} {unit}s; elapsed {_seconds(elapsed)}{_eta(elapsed, n, total)}",
                out,
            )
    _line(f"{what}: {n} {unit}s in {_seconds(time.perf_counter() - start)}", out)


def closing_summary(what: str, outcomes: Sequence[tuple[str, str, str]]) -> str:
    """The closing lines: how many succeeded, and each failure with its reason.

    ``outcomes`` are ``(name, status, reason)``; ``status == "failed"`` is a failure,
    any other status (``ran``, ``current``, ``tracked``…) a success, counted by status.
    """
    failed = [(n, r) for n, s, r in outcomes if s == "failed"]
    counts: dict[str, int] = {}
    for _, s, _ in outcomes:
        if s != "failed":
            counts[s] = counts.get(s, 0) + 1
    ok = sum(counts.values())
    detail = ", ".join(f"{v} {k}" for k, v in counts.items())
    lines = [
        f"{what}: {ok} of {len(outcomes)} succeeded"
        + (f" ({detail})" if detail else "")
        + (f", {len(failed)} failed" if failed else "")
    ]
    lines += [f"  {n}: failed: {r or 'no reason given'}" for n, r in failed]
    return "\n".join(lines)


@contextmanager
def stage(what: str, *, show: bool = True, out: TextIO | None = None) -> Iterator[None]:
    """A step inside a task (tracking, the fits, the report of one folder): off a
    terminal, ``what: still running, 20 s`` every :data:`EVERY_S` seconds while it runs
    (from a thread, so a long fit is not silent) and ``what: done in 42 s`` when it ends
    (``failed after`` when it raises); on a terminal (the outer bar owns it) or with
    ``show=False`` nothing."""
    if not show or (out is None and on_terminal()):
        yield
        return
    start = time.perf_counter()
    stop = threading.Event()

    def beat() -> None:
        while not stop.wait(EVERY_S):
            _line(f"{what}: still running, {_seconds(time.perf_counter() - start)}", out)

    heart = threading.Thread(target=beat, name=f"progress: {what}", daemon=True)
    heart.start()
    try:
        yield
    except BaseException:
        stop.set()
        heart.join()
        _line(f"{what}: failed after {_seconds(time.perf_counter() - start)}", out)
        raise
    stop.set()
    heart.join()
    _line(f"{what}: done in {_seconds(time.perf_counter() - start)}", out)
