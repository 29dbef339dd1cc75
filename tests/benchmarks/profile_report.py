"""Where ``sedtrack run data_samples`` and ``make demo`` spend their time, per folder and per
step: ``python -m tests.benchmarks.profile_report reports`` (``make profile``).

Each sample folder's step runs in this process under :mod:`cProfile` (one process, so the
times add up; the batch runs them on a pool), and the cumulative time of the functions that
make up a step is read from the profile: tracking, figure 13's fits, figure 14's fit (b), the
estimators of eqs. (3.1)/(3.2), the report.  The batch step (figure 15's fit (c)) is profiled
the same way.  The install of a fresh clone is timed too: a new virtual environment and
``pip install .`` with the package cache as it is.  Writes ``reports/accuracy/performance.md``.

``--rows-out FILE`` also writes the steps' times as JSON, labelled with ``--label`` (default
``git describe --always --dirty``); ``--before FILE`` (such a file,
from a run of the code a change started from, on the same machine in the same session)
adds a table of each step and part before and after, with their ratio.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import shutil
import subprocess
import sys
import tempfile
import time
import venv
from pathlib import Path

from sedtrack.files.experiment import read_experiment
from sedtrack.files.io import write_json, write_text
from sedtrack.files.names import STAMP_FILE
from sedtrack.fits.settings import find_fit_settings
from sedtrack.model.hydrodynamics import fast, table_cache
from sedtrack.pipeline import batch, steps

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "data_samples"

#: The parts of a step: (label, module, function) whose cumulative time is reported.
PARTS = (
    ("tracking", "sedtrack/tracking/run.py", "track_into"),
    ("fast-path tables", "model/hydrodynamics/fast.py", "_coefficients"),
    ("fits of figure 13", "sedtrack/pipeline/steps.py", "trajectory_fits"),
    ("fit (b), figure 14", "sedtrack/pipeline/steps.py", "pair_rotation_fit"),
    ("estimators (3.1), (3.2)", "sedtrack/estimators/workflow.py", "roughness"),
    ("estimators (3.1), (3.2)", "sedtrack/estimators/workflow.py", "separation"),
    ("reports", "sedtrack/reporting/pair.py", "write_pair_report"),
    ("reports", "sedtrack/reporting/estimates.py", "write_estimator_report"),
    ("fit (c), figure 15", "sedtrack/reporting/batch.py", "separation_section"),
)


def _parts(stats: pstats.Stats) -> dict[str, float]:
    """Cumulative seconds of each part, from a profile's table."""
    out: dict[str, float] = {}
    for (filename, _, name), (_, _, _, cumulative, _) in stats.stats.items():
        for label, module, function in PARTS:
            if name == function and filename.endswith(module):
                out[label] = out.get(label, 0.0) + cumulative
    return out


def profile_samples(work: Path) -> list[dict]:
    """Every sample folder's step, then the batch step, each profiled."""
    fit = find_fit_settings(SAMPLES)
    rows, results = [], []
    for folder in sorted(p for p in SAMPLES.iterdir() if (p / "experiment.toml").is_file()):
        kind = read_experiment(folder).kind
        outdir = work / folder.name
        outdir.mkdir(parents=True)
        settings = batch._with_fit({}, fit, kind, folder.name)
        prof = cProfile.Profile()
        start = time.perf_counter()
        prof.enable()
        summary = steps.STEPS[kind](folder, outdir, settings)
        prof.disable()
        total = time.perf_counter() - start
        rows.append(
            {"folder": folder.name, "kind": kind, "total_s": total, **_parts(pstats.Stats(prof))}
        )
        write_json(outdir / STAMP_FILE, {"inputs": {}})  # what the batch report reads of a stamp
        results.append(
            batch.MemberResult(folder.name, str(folder), str(outdir), kind, "ran", summary=summary)
        )
    prof = cProfile.Profile()
    start = time.perf_counter()
    prof.enable()
    batch.batch_report(results, work, batch._with_fit({}, fit, "batch"))
    prof.disable()
    rows.append(
        {
            "folder": "(batch step)",
            "kind": "batch",
            "total_s": time.perf_counter() - start,
            **_parts(pstats.Stats(prof)),
        }
    )
    return rows


def time_install(work: Path) -> float:
    """Seconds to make a virtual environment and ``pip install .`` into it."""
    env = work / "venv"
    start = time.perf_counter()
    venv.create(env, with_pip=True)
    subprocess.run(
        [str(env / "bin" / "python"), "-m", "pip", "install", "-q", str(REPO)],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def time_tables(lams=(0.1, 1.0, 10.0)) -> list[tuple[float, float, float]]:
    """(λ, seconds to build the fast path's table, seconds to read it from the disk cache),
    the cache being the folder of ``$SEDTRACK_CACHE_DIR``."""
    out = []
    for lam in lams:
        fast.fast_mobility.cache_clear()
        start = time.perf_counter()
        fast.build_fast_mobility(lam)
        built = time.perf_counter() - start
        fast.fast_mobility(lam)  # stores it
        fast.fast_mobility.cache_clear()
        start = time.perf_counter()
        fast.fast_mobility(lam)
        out.append((lam, built, time.perf_counter() - start))
    return out


def _before_after(rows: list[dict], before: dict, labels: list[str]) -> list[str]:
    """Lines of the before/after table: each step's total and parts in both runs."""
    old = {r["folder"]: r for r in before["rows"]}
    lines = [
        "",
        "## Before and after",
        "",
        f"The same profile of the code this change started from ({before['label']}), run "
        f"on this machine shortly before (load average then {before['load']:.1f}): seconds "
        "before → after, and their ratio.",
        "",
        "| folder | step | part | before (s) | after (s) | after / before |",
        "|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: -r["total_s"]):
        b = old.get(r["folder"])
        if b is None:
            continue
        for label in ["total_s", *labels]:
            if label in r and label in b and b[label] > 0.05:
                part = "whole step" if label == "total_s" else label
                lines.append(
                    f"| {r['folder']} | {r['kind']} | {part} | {b[label]:.2f} | "
                    f"{r[label]:.2f} | {r[label] / b[label]:.2f} |"
                )
    old_total = sum(r["total_s"] for r in before["rows"])
    new_total = sum(r["total_s"] for r in rows)
    lines += [
        "",
        f"All steps: {old_total:.1f} s before, {new_total:.1f} s after "
        f"(ratio {new_total / old_total:.2f}).",
    ]
    return lines


def write_report(
    reports: Path,
    install: bool = True,
    rows_out: Path | None = None,
    before: Path | None = None,
    label: str | None = None,
) -> Path:
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # A new user's first run: no table in the cache.
        os.environ[table_cache.CACHE_ENV] = str(tmp / "cache")
        rows = profile_samples(tmp / "run")
        tables = json.loads(  # in a fresh process: none of the step's in-memory caches
            subprocess.run(
                [
                    sys.executable,
                    "-c",
                    "import json, tests.benchmarks.profile_report as p; "
                    "print(json.dumps(p.time_tables()))",
                ],
                check=True,
                capture_output=True,
                text=True,
                cwd=REPO,
            ).stdout
        )
        t_install = time_install(tmp) if install else None
        shutil.rmtree(tmp / "run")
    labels = list(dict.fromkeys(label for label, _, _ in PARTS))
    lines = [
        "# Where the demo spends its time",
        "",
        "Generated by `python -m tests.benchmarks.profile_report reports` (`make profile`) on a "
        f"machine with {os.cpu_count()} CPUs: each `data_samples/` folder's step run in one "
        "process under cProfile, seconds of wall time per step and of the parts inside it "
        "(cumulative; a part absent from a step is blank).  The batch runs the folders on a "
        "process pool, so its wall time is about the total over the workers.  Load average "
        f"when it started: {load:.1f} (times stretch with it; compare shares, not seconds).",
        "",
        "| folder | kind | step total (s) | " + " | ".join(labels) + " |",
        "|---|---|---|" + "---|" * len(labels),
    ]
    for r in sorted(rows, key=lambda r: -r["total_s"]):
        cells = [f"{r[label]:.2f}" if label in r else "" for label in labels]
        lines.append(
            f"| {r['folder']} | {r['kind']} | {r['total_s']:.2f} | " + " | ".join(cells) + " |"
        )
    total = sum(r["total_s"] for r in rows)
    lines += ["", f"All steps together: {total:.1f} s of one core (an empty table cache)."]
    if rows_out is not None:
        label = (
            label
            or subprocess.run(
                ["git", "describe", "--always", "--dirty"], capture_output=True, text=True, cwd=REPO
            ).stdout.strip()
        )
        write_json(rows_out, {"label": label or "unknown", "load": load, "rows": rows})
    if before is not None:
        lines += _before_after(rows, json.loads(before.read_text()), labels)
    lines += [
        "",
        "## The fast path's tables",
        "",
        "Built once per λ per machine and then read from the disk cache "
        "(`sedtrack.model.hydrodynamics.table_cache`), the same bits either way:",
        "",
        "| λ | build (s) | read from the cache (s) | ratio |",
        "|---|---|---|---|",
    ]
    lines += [f"| {lam:g} | {b:.3f} | {r:.4f} | {b / r:.0f} |" for lam, b, r in tables]
    if t_install is not None:
        lines += [
            f"A fresh virtual environment and `pip install .` (package cache as it was): "
            f"{t_install:.0f} s."
        ]
    return write_text(reports / "accuracy" / "performance.md", "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("reports", nargs="?", default="reports")
    parser.add_argument("--no-install", action="store_true", help="do not time the install")
    parser.add_argument("--rows-out", type=Path, help="also write the steps' times here (JSON)")
    parser.add_argument("--label", help="what --rows-out's times are of (default: git describe)")
    parser.add_argument("--before", type=Path, help="steps' times of an earlier run (JSON)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.before is not None and not args.before.is_file():
        parser.error(f"--before {args.before}: no such file")
    print(
        write_report(
            Path(args.reports), not args.no_install, args.rows_out, args.before, args.label
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
