"""The batch runner: dispatch, resumability, failure isolation, kills, and a Dask cluster."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from concurrent.futures import Executor, Future
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.files import names
from sedtrack.files.experiment import KINDS
from sedtrack.pipeline import batch
from sedtrack.pipeline.batch import default_steps, run_batch, scheduler_executor
from tests.batch.steps import comparable, echo_step, pair_table_step, write_experiment_folder

REPO = Path(__file__).resolve().parents[2]
STEPS = {"pair": echo_step}


def visible(folder: Path) -> list[str]:
    """The names in ``folder`` but hidden ones (sedtrack's lock, manifest, staging)."""
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


def calls(log: Path) -> list[str]:
    return sorted(log.read_text().split()) if log.exists() else []


@pytest.fixture
def root(tmp_path):
    root = tmp_path / "root"
    for name, data in [("a", "1 2"), ("b", "3"), ("c", "4 5 6")]:
        write_experiment_folder(root / name, "pair", data)
    return root


def run(root, out, log, **kw):
    return run_batch(root, out, steps=STEPS, settings={"log": str(log)}, jobs=2, **kw)


def test_outputs_summary_and_second_run_skips(root, tmp_path):
    log, out = tmp_path / "log", tmp_path / "out"
    first = run(root, out, log)
    assert [m.status for m in first.members] == ["ran"] * 3
    assert first.batch.status == "ran" and not first.failed
    assert calls(log) == ["a", "b", "c"]
    back = pd.read_csv(out / "c" / "result.csv")
    assert back["twice"].tolist() == [8.0, 10.0, 12.0]
    table = pd.read_csv(out / names.BATCH_SUMMARY_CSV)
    assert table["folder"].tolist() == ["a", "b", "c"]
    assert table.loc[table.folder == "c", "total"].item() == 15.0
    assert (out / names.BATCH_REPORT).exists()

    second = run(root, out, log)
    assert [m.status for m in second.members] == ["current"] * 3
    assert second.batch.status == "current"
    assert calls(log) == ["a", "b", "c"]  # nothing redone
    # a skipped member's summary is read back from its output folder
    assert second.members[2].summary == {"n": 3, "total": 15.0}


def test_changed_input_or_settings_reruns(root, tmp_path):
    log, out = tmp_path / "log", tmp_path / "out"
    run(root, out, log)
    (root / "b" / "data.txt").write_text("7")
    again = run(root, out, log)
    assert {m.name: m.status for m in again.members} == {"a": "current", "b": "ran", "c": "current"}
    assert again.batch.status == "ran"  # a member changed, so the batch step is redone
    assert pd.read_csv(out / "b" / "result.csv")["twice"].tolist() == [14.0]
    with open(root / "a" / "experiment.toml", "a") as fh:
        fh.write("# edited\n")
    assert [m.status for m in run(root, out, log).members] == ["ran", "current", "current"]
    assert [m.status for m in run(root, out, log, force=True).members] == ["ran"] * 3
    changed = run_batch(root, out, steps=STEPS, settings={"log": str(log), "k": 1}, jobs=1)
    assert [m.status for m in changed.members] == ["ran"] * 3
    assert calls(log) == sorted(["a", "b", "c", "b", "a", "a", "b", "c", "a", "b", "c"])


def test_default_outputs_inside_each_folder_and_inputs_untouched(root, tmp_path):
    log = tmp_path / "log"
    before = {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    first = run(root, None, log)
    assert not first.failed
    assert (root / "a" / "sedtrack" / "result.csv").exists()
    assert (root / "sedtrack" / names.BATCH_SUMMARY_CSV).exists()
    assert all(p.read_bytes() == b for p, b in before.items())
    # the outputs inside a folder are not its inputs: the rerun is current
    assert [m.status for m in run(root, None, log).members] == ["current"] * 3


def test_one_failure_does_not_stop_the_others(root, tmp_path, monkeypatch, capsys):
    write_experiment_folder(root / "d", "pair", "fail")
    write_experiment_folder(root / "e", "plane", "1")  # no step registered for it
    bad = root / "f"
    bad.mkdir()
    toml = (root / "a" / "experiment.toml").read_text().replace('"pair"', '"sphere"')
    (bad / "experiment.toml").write_text(toml)
    log, out = tmp_path / "log", tmp_path / "out"
    res = run(root, out, log)
    status = {m.name: (m.status, m.reason) for m in res.members}
    assert [status[n][0] for n in "abc"] == ["ran"] * 3
    assert status["d"] == ("failed", "RuntimeError: deliberate failure in d")
    assert status["e"] == ("failed", "no step for kind 'plane' yet")
    assert status["f"][0] == "failed" and "kind = 'sphere'" in status["f"][1]
    assert not (out / "d").exists()  # a failed step leaves no output folder (nor staging)
    assert res.batch.ok and res.batch.summary["failed"] == 3
    page = (out / names.BATCH_REPORT).read_text()
    assert "deliberate failure in d" in page and "no step for kind &#x27;plane&#x27; yet" in page

    # the command itself: the table names every failure and the exit status is 1
    monkeypatch.setattr(batch, "default_steps", lambda: dict(STEPS))
    capsys.readouterr()
    assert main(["run", str(root), "-o", str(out), "--jobs", "1"]) == 1
    printed = capsys.readouterr()
    assert "deliberate failure in d" in printed.out
    assert "3 failed: d, e, f" in printed.err


def test_a_crashing_worker_takes_down_only_its_own_folder(root, tmp_path):
    write_experiment_folder(root / "b2", "pair", "crash")
    res = run(root, tmp_path / "out", tmp_path / "log")
    status = {m.name: (m.status, m.reason) for m in res.members}
    assert status.pop("b2") == ("failed", "its worker process died (a crash or a kill)")
    assert {s for s, _ in status.values()} == {"ran"}
    assert pd.read_csv(tmp_path / "out" / "c" / "result.csv")["x"].tolist() == [4.0, 5.0, 6.0]


class _BreaksAfterTheOthersFinish(Executor):
    """A pool whose crashing worker broke it just after every other member had finished,
    before their results came back: each member's work is done (its files and stamp
    written), yet every future reports the broken pool.  The race that made the test above
    flaky, made certain."""

    def submit(self, fn, task):
        if (Path(task.folder) / "data.txt").read_text() != "crash":
            fn(task)
        fut = Future()
        fut.set_exception(BrokenProcessPool("a worker process died"))
        return fut


def test_members_that_had_finished_when_the_pool_broke_count_as_ran(root, tmp_path):
    write_experiment_folder(root / "b2", "pair", "crash")
    out, log = tmp_path / "out", tmp_path / "log"
    res = run_batch(
        root, out, steps=STEPS, settings={"log": str(log)}, executor=_BreaksAfterTheOthersFinish()
    )
    status = {m.name: (m.status, m.reason) for m in res.members}
    assert status.pop("b2") == ("failed", "its worker process died (a crash or a kill)")
    assert status == {n: ("ran", "") for n in "abc"}
    assert calls(log) == ["a", "b", "b2", "c"]  # redone alone, each was found current
    assert pd.read_csv(out / "c" / "result.csv")["x"].tolist() == [4.0, 5.0, 6.0]
    # and a member current before the run is still reported so
    assert {m.name: m.status for m in run(root, out, log).members} == {
        "a": "current",
        "b": "current",
        "b2": "failed",
        "c": "current",
    }


def test_batch_report_is_a_short_index_linking_each_folder(root, tmp_path):
    out = tmp_path / "out"
    res = run_batch(root, out, steps={"pair": pair_table_step}, jobs=1)
    assert not res.failed
    page = (out / names.BATCH_REPORT).read_text()
    assert "Folders, their status and key numbers" in page
    # the index has five columns; the full summary is collapsed below it
    index = page[page.index("Folders, their status") :].split("</table>")[0]
    assert index.count("<th>") == 5
    assert "<details><summary>Every summary value of every folder" in page
    # no fit settings: fit (c) is skipped, and the report says why
    assert "figure 15&#x27;s fit (c, separations) not run: no fit settings" in page
    assert res.batch.summary["separations status"].startswith("skipped: ")


def test_kinds_without_a_step_say_so(tmp_path):
    for k in KINDS:
        write_experiment_folder(tmp_path / "root" / k, k, "1")
    res = run_batch(tmp_path / "root", tmp_path / "out", steps={}, jobs=1)
    assert {m.kind: m.reason for m in res.members} == {
        k: f"no step for kind {k!r} yet" for k in KINDS
    }
    assert set(default_steps()) <= set(KINDS)


def test_bad_root_and_jobs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="no experiment folders"):
        run_batch(tmp_path, steps=STEPS)
    with pytest.raises(ValueError, match="not a folder"):
        run_batch(tmp_path / "missing", steps=STEPS)
    with pytest.raises(ValueError, match="jobs = 0"):
        run_batch(tmp_path, steps=STEPS, jobs=0)


@pytest.mark.slow
def test_killed_run_restarts_without_corruption_or_redoing(root, tmp_path):
    log, out, hold = tmp_path / "log", tmp_path / "out", tmp_path / "hold"
    hold.write_text("b")  # folder b's step pauses after writing its first file
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.batch.killable", str(root), str(out), str(log), str(hold)],
        cwd=REPO,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60  # generous: two busy shared cores
        while not list((out / "b").glob(f"{names.STAGING_PREFIX}*/result.csv")):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the batch never reached folder b"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its worker process
        proc.wait()
    assert calls(log) == ["a", "b"]
    # a finished, whole and stamped; b was killed mid-step and shows nothing half-written
    # (c's folder was made for its lock)
    assert visible(out) == ["a", "b", "c"] and visible(out / "b") == visible(out / "c") == []
    assert visible(out / "a") == sorted(
        ["result.csv", "report.html", names.SUMMARY_FILE, names.STAMP_FILE]
    )
    assert pd.read_csv(out / "a" / "result.csv")["twice"].tolist() == [2.0, 4.0]

    hold.unlink()
    res = run_batch(root, out, steps=STEPS, settings={"log": str(log), "hold": str(hold)}, jobs=1)
    assert {m.name: m.status for m in res.members} == {"a": "current", "b": "ran", "c": "ran"}
    assert calls(log) == ["a", "b", "b", "c"]  # a is not redone
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [
            "a",
            "b",
            "c",
            names.BATCH_REPORT,
            names.BATCH_SUMMARY_CSV,
            names.BATCH_SUMMARY_JSON,
            names.BATCH_STAMP,
            names.MANIFEST_FILE,
        ]
    )  # no lock left
    assert sorted(p.name for p in (out / "b").iterdir()) == sorted(
        ["result.csv", "report.html", names.SUMMARY_FILE, names.STAMP_FILE, names.MANIFEST_FILE]
    )  # the killed step's staging folder is gone
    assert pd.read_csv(out / "b" / "result.csv")["twice"].tolist() == [6.0]


def test_dask_cluster_gives_the_same_outputs_as_the_local_pool(root, tmp_path, monkeypatch):
    from distributed import LocalCluster

    write_experiment_folder(root / "d", "pair", "fail")  # failures travel back from the cluster too
    monkeypatch.setattr(batch, "default_steps", lambda: dict(STEPS))
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert main(["run", str(root), "-o", str(local), "--jobs", "2"]) == 1
    # a real scheduler on loopback TCP (not the in-process transport), workers as threads
    with LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        assert (
            main(["run", str(root), "-o", str(remote), "--scheduler", cluster.scheduler_address])
            == 1
        )
    mine, theirs = comparable(local), comparable(remote)
    assert "c/result.csv" in mine and "batch-report.html" in mine
    assert mine == theirs


def test_an_unreachable_scheduler_and_conflicting_options_are_errors(root, capsys):
    with socket.socket() as sock:  # a loopback port that nothing listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    with pytest.raises(ValueError, match="cannot reach the scheduler"):
        with scheduler_executor(f"tcp://127.0.0.1:{port}", timeout_s=1.0):
            pass
    assert main(["run", str(root), "--scheduler", "tcp://127.0.0.1:1", "--jobs", "2"]) == 2
    assert "--jobs" in capsys.readouterr().err
