"""Trivial step functions injected into the batch runner by the tests in this folder.

They read ``data.txt`` (numbers; ``fail`` to raise; ``crash`` to kill the worker
process), write a CSV and a small report, and append the folder's name to the log file
named by ``settings["log"]`` (if given), so a test can count which folders a run
actually redid.  While the file named by ``settings["hold"]`` exists and names a
folder, that folder's step pauses halfway (after its first file), so a test can kill a
run in the middle of a step (see ``tests/batch/killable.py``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.batch import PAIR_TABLE
from sedtrack.io import write_csv
from sedtrack.report import EXPERIMENT_REPORT, Report
from sedtrack.schema import PAIR


def _log(settings, folder: Path) -> None:
    if "log" not in settings:
        return
    with open(settings["log"], "a", encoding="utf-8") as fh:
        fh.write(folder.name + "\n")


def _hold(settings, folder: Path) -> None:
    """Pause while the hold file names ``folder`` (at most a minute: never hang a test)."""
    hold = Path(settings["hold"]) if "hold" in settings else None
    deadline = time.monotonic() + 60
    while hold is not None and hold.exists() and folder.name in hold.read_text().split():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{hold} still holds {folder.name}")
        time.sleep(0.05)


def echo_step(folder: Path, outdir: Path, settings) -> dict:
    """Double the numbers of ``data.txt`` into ``result.csv``; fail on ``fail``."""
    _log(settings, folder)
    text = (folder / "data.txt").read_text()
    if text.startswith("fail"):
        raise RuntimeError(f"deliberate failure in {folder.name}")
    if text.startswith("crash"):
        os._exit(3)  # the worker process dies as in a crash of native code
    values = [float(v) for v in text.split()]
    df = pd.DataFrame({"x": values, "twice": [2 * v for v in values]})
    write_csv(outdir / "result.csv", df)
    _hold(settings, folder)
    rep = Report(f"experiment {folder.name}")
    rep.section("Result")
    rep.table(df)
    rep.provenance([folder / "data.txt"], settings)
    rep.write(outdir / EXPERIMENT_REPORT)
    return {"n": len(values), "total": float(sum(values))}


def pair_table_step(folder: Path, outdir: Path, settings) -> dict:
    """Write a pair table whose ξ is the folder's first number, at θ = 5°, 10°, …, 85°."""
    xi = float((folder / "data.txt").read_text().split()[0])
    theta = np.radians(np.arange(5.0, 90.0, 5.0) + 1.0)
    n = theta.size
    zeros = np.zeros(n)
    table = PAIR.validate(pd.DataFrame({
        "t": np.arange(n) / 30.0, "x1": zeros, "y1": zeros, "z1": zeros, "x2": zeros,
        "y2": zeros, "z2": zeros, "theta": theta, "gap": zeros, "xi": np.full(n, xi),
        "phi1": zeros, "phi2": zeros, "quality": np.zeros(n, dtype=np.int64)}))
    write_csv(outdir / PAIR_TABLE, table)
    return {"rows": n}
