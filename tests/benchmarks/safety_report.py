"""What locks, manifests and output hashes cost ``sedtrack run data_samples``, against the
code before them, in one run: ``python -m tests.benchmarks.safety_report reports [BASE [REPEATS]]``
(``-`` for the default BASE).

The base (default: where this branch left main, ``git merge-base HEAD main``) is exported
with ``git archive`` into a temporary folder (its ``model/`` linked in as the package's ``model``,
as its setup.py maps it) and run with the same interpreter and packages, first on
``sys.path``.  Each repeat runs both codes on ``data_samples`` into a fresh output folder
(a full run), then again into the same folder (a rerun that finds every folder current:
there the stamps' input and output hashes are most of the work), the order of the two
codes alternating between repeats so that a change in the machine's load touches both.
The table gives the median wall time and the median CPU time of the processes (the run
and its workers: less disturbed by other jobs on a shared machine), and their ratios to
the base.  That ratio holds every change since the base, not only the machinery; so the
machinery is also timed alone, in the same run (:func:`machinery_seconds`): what locks,
manifests and output hashes do for a full run, replayed on the finished output folders,
as a fraction of the full run's time.  Writes ``reports/accuracy/safety.md``.
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sedtrack.files import outputs
from sedtrack.files.io import file_digest, write_json, write_text
from sedtrack.files.names import MANIFEST_FILE

REPO = Path(__file__).resolve().parents[2]
REPEATS = 3
#: The issue's budget: locks, manifests and hash checks add at most this to a full run.
BUDGET = 0.02
RUN = "import sys; from sedtrack.cli import main; sys.exit(main())"


def merge_base() -> str:
    """The commit where this branch left main."""
    out = subprocess.run(
        ["git", "-C", str(REPO), "merge-base", "HEAD", "main"],
        check=True,
        capture_output=True,
        text=True,
    )
    return out.stdout.strip()[:12]


def head() -> str:
    """The working tree's commit, with "+ changes" when it holds uncommitted ones."""
    git = ["git", "-C", str(REPO)]
    commit = subprocess.run(
        [*git, "rev-parse", "--short=12", "HEAD"], check=True, capture_output=True, text=True
    ).stdout.strip()
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--untracked-files=no"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    return commit + (" + changes" if dirty else "")


def _export(base: str, into: Path) -> Path:
    """The code of ``base`` in ``into``, importable as ``sedtrack`` with its theory."""
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", base], check=True, capture_output=True
    ).stdout
    into.mkdir()
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    (into / "sedtrack" / "model").symlink_to(into / "model")
    return into


def _timed(path: Path, out: Path, cwd: Path) -> tuple[float, float]:
    """Wall and CPU seconds (the run and its worker processes) of one ``sedtrack run``."""
    env = {**os.environ, "PYTHONPATH": str(path), "OPENBLAS_NUM_THREADS": "1"}
    env |= {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", RUN, "run", str(REPO / "data_samples"), "-o", str(out)],
        cwd=cwd,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def machinery_seconds(out: Path) -> tuple[float, float]:
    """Wall and CPU seconds of the work locks, manifests and output hashes add to a full run
    that wrote ``out``, done again on its output folders: in each, take and release the
    lock, write the manifest twice (a commit writes it before and after moving the files)
    and hash every file twice (the commit hashes its new files, the check for files that
    sedtrack did not write hashes what it finds; a rerun's check of a stamp's outputs
    hashes them once more, less than this)."""
    folders = sorted({p.parent for p in out.rglob(MANIFEST_FILE)})
    wall, cpu = time.perf_counter(), time.process_time()
    for folder in folders:
        with outputs.folder_lock(folder):
            manifest = outputs.read_manifest(folder)
            for _ in range(2):
                write_json(folder / MANIFEST_FILE, {"files": manifest})
            for _ in range(2):
                for rel in manifest:
                    if (folder / rel).is_file():
                        file_digest(folder / rel)
    return time.perf_counter() - wall, time.process_time() - cpu


def measure(
    base: str, repeats: int = REPEATS
) -> tuple[dict[tuple[str, str], list[tuple[float, float]]], list[tuple[float, float]]]:
    """(code, run) -> [(wall s, CPU s)] for each repeat, run "full" or "rerun"; and the
    :func:`machinery_seconds` of each repeat's full run of the working tree."""
    times: dict[tuple[str, str], list[tuple[float, float]]] = {}
    machinery = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        codes = {"now": REPO, f"base {base}": _export(base, tmp / "base")}
        for k in range(repeats):
            order = list(codes.items())
            for name, path in order if k % 2 == 0 else order[::-1]:
                out = tmp / f"out-{k}-{name.split()[0]}"
                times.setdefault((name, "full"), []).append(_timed(path, out, tmp))
                if name == "now":
                    machinery.append(machinery_seconds(out))
                times.setdefault((name, "rerun"), []).append(_timed(path, out, tmp))
                shutil.rmtree(out)
    return times, machinery


def write_report(reports: Path, base: str | None = None, repeats: int = REPEATS) -> Path:
    base = base or merge_base()
    measured = head()  # before the runs: a commit made meanwhile is not what ran
    times, machinery = measure(base, repeats)
    med = {
        key: tuple(statistics.median(t[i] for t in v) for i in (0, 1)) for key, v in times.items()
    }
    lines = [
        "## Safety: what locks, manifests and output hashes cost `sedtrack run data_samples`",
        "",
        f"Generated by `python -m tests.benchmarks.safety_report reports` on {sys.platform}, "
        f"{os.cpu_count()} cores shared with other jobs, Python {sys.version.split()[0]}; "
        f"{repeats} repeat(s), each running the working tree (at {measured}) and the base "
        f"commit {base} (where it left main) in alternating order: a full run into a fresh "
        "folder, then a "
        "rerun into the same folder (every folder current).  Median wall time and median CPU "
        "time (the run and its worker processes), and their ratios to the base.  Do not edit.",
        "",
        "| run | code | wall (s) | CPU (s) | wall / base | CPU / base |",
        "|---|---|---|---|---|---|",
    ]
    for run in ("full", "rerun"):
        ref = med[(f"base {base}", run)]
        for name in ("now", f"base {base}"):
            wall, cpu = med[(name, run)]
            lines.append(
                f"| {run} | {name} | {wall:.2f} | {cpu:.2f} | {wall / ref[0]:.3f} | "
                f"{cpu / ref[1]:.3f} |"
            )
    now, old = times[("now", "full")], times[(f"base {base}", "full")]
    full_cpu = med[("now", "full")][1] / med[(f"base {base}", "full")][1] - 1
    full_wall = med[("now", "full")][0] / med[(f"base {base}", "full")][0] - 1
    spread = [t[1] / b[1] - 1 for t, b in zip(now, old, strict=True)]
    alone = [m[i] / t[i] for m, t in zip(machinery, now, strict=True) for i in (0, 1)]
    share = max(alone)
    verdict = "met" if share <= BUDGET else "not met"
    lines += [
        "",
        f"Full run: {full_cpu:+.1%} CPU and {full_wall:+.1%} wall against the base; per "
        f"repeat (CPU) {', '.join(f'{s:+.1%}' for s in spread)}.  This counts every change "
        "since the base (the checks of experiment.toml and of the tracked geometry too) and "
        "the noise of a shared machine.",
        "",
        "The machinery alone, replayed on each full run's output folders (a lock, two "
        "manifest writes and two hashes of every file per folder): "
        + ", ".join(f"{m[0] * 1e3:.1f} ms wall, {m[1] * 1e3:.1f} ms CPU" for m in machinery)
        + f"; at most {share:.2%} of its run's wall or CPU time.  The issue's budget, "
        f"≤ {BUDGET:.0%} added to a full run: {verdict}.  The rerun hashes every input and, "
        "now, every output of each current folder besides: its ratio is the cost of those "
        "checks on a run that does no other work.",
        "",
    ]
    return write_text(reports / "accuracy" / "safety.md", "\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.benchmarks.safety_report [REPORTS [BASE [REPEATS]]]``."""
    argv = sys.argv[1:] if argv is None else argv
    reports = Path(argv[0] if argv else "reports")
    base = argv[1] if len(argv) > 1 and argv[1] != "-" else None
    repeats = int(argv[2]) if len(argv) > 2 else REPEATS
    print(write_report(reports, base, repeats))
    return 0


if __name__ == "__main__":
    sys.exit(main())
