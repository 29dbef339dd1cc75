"""Never lose a user's data, never report a failure as success (issue 16): outputs apart
from inputs, one writer per output folder, stamps that vouch only for files in place,
kills and Ctrl-C, camera files that stay inside their folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.files import io, names, outputs
from sedtrack.files.outputs import Busy
from sedtrack.pipeline import batch
from sedtrack.pipeline.batch import _run_member, _Task, run_batch
from tests.batch.steps import (
    HOLD_ENV,
    echo_step,
    env_hold_step,
    warning_step,
    write_experiment_folder,
)

REPO = Path(__file__).resolve().parents[2]
STEPS = {"pair": echo_step}


def snapshot(tree: Path) -> dict[str, bytes]:
    """Every file under ``tree`` with its bytes."""
    return {p.relative_to(tree).as_posix(): p.read_bytes() for p in tree.rglob("*") if p.is_file()}


@pytest.fixture
def root(tmp_path):
    root = tmp_path / "root"
    for name, data in [("a", "1 2"), ("b", "3"), ("c", "4 5 6")]:
        write_experiment_folder(root / name, "pair", data)
        (root / name / "side.mkv").write_bytes(b"video of " + name.encode())
    return root


def run(root, out, **kw):
    kw.setdefault("jobs", 1)
    return run_batch(root, out, steps=STEPS, **kw)


def alive(pid: int) -> bool:
    """True while process ``pid`` runs (a zombie, dead but not reaped, does not count)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def wait_for(condition, what: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s  # generous: two busy shared cores
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


# ------------------------------------------------------------------ outputs apart from inputs


@pytest.mark.parametrize(
    "case",
    ["out is the root", "out is above the folder", "out inside an experiment folder"],
)
def test_an_output_among_the_inputs_is_refused_before_anything_is_written(root, case, capsys):
    # issue 16, 1: `run X/exp -o X` and `run ROOT -o ROOT` deleted the videos and exit 0
    target, out = {
        "out is the root": (root, root),
        "out is above the folder": (root / "a", root),
        "out inside an experiment folder": (root, root / "b" / "results"),
    }[case]
    before = snapshot(root)
    assert main(["run", str(target), "-o", str(out), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "the experiment folder" in err and "never writes among" in err
    assert snapshot(root) == before
    assert not (root / "b" / "results").exists()


def test_two_folders_with_one_name_go_to_two_output_folders_when_tracked(tmp_path, monkeypatch):
    # issue 16, 1: `sedtrack track ROOT -o OUT` wrote a/run1 and b/run1 to the same OUT/run1
    from sedtrack.tracking import run as tracking

    root, out = tmp_path / "root", tmp_path / "out"
    for parent in ("a", "b"):
        write_experiment_folder(root / parent / "run1", "pair", "1")
    dests = []

    def track_folder(folder, **kw):  # a stand-in: only where each folder goes counts here
        dests.append(kw["dest"])
        return {"warnings": [], "skipped": True}

    monkeypatch.setattr(tracking, "track_folder", track_folder)
    assert main(["track", str(root), "-o", str(out)]) == 0
    assert dests == [out / "a" / "run1", out / "b" / "run1"]


def test_two_folders_sharing_one_output_folder_are_an_error(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    with pytest.raises(ValueError, match="would both write to"):
        outputs.check_outputs({a: tmp_path / "out", b: tmp_path / "out"})


def test_files_sedtrack_did_not_write_stay_and_are_reported(root, tmp_path, capsys, monkeypatch):
    # issue 16, 1: files a user put in OUT/<name>/ or FOLDER/sedtrack/ were deleted on a rerun
    out = tmp_path / "out"
    assert not run(root, out).failed
    (out / "a" / "notes.txt").write_text("my notes")
    (root / "b" / "sedtrack").mkdir()
    (root / "b" / "sedtrack" / "mine.csv").write_text("x\n1\n")
    res = run(root, out, force=True)
    assert [m.status for m in res.members] == ["ran"] * 3
    assert (out / "a" / "notes.txt").read_text() == "my notes"
    assert res.members[0].foreign == ("notes.txt",)
    assert any("notes.txt" in n and "left alone" in n for n in res.notes)
    res = run(root, None, force=True)  # outputs inside each folder
    assert (root / "b" / "sedtrack" / "mine.csv").read_text() == "x\n1\n"
    assert res.members[1].foreign == ("mine.csv",)
    # the command says so on stderr
    monkeypatch.setattr(batch, "default_steps", lambda: dict(STEPS))
    capsys.readouterr()
    assert main(["run", str(root), "-o", str(out), "--jobs", "1", "--force"]) == 0
    assert "left alone, not written by sedtrack: notes.txt" in capsys.readouterr().err


def test_a_user_file_where_an_output_goes_fails_that_folder_and_is_kept(root, tmp_path):
    out = tmp_path / "out"
    (out / "b").mkdir(parents=True)
    (out / "b" / "result.csv").write_text("the user's own table\n")
    res = run(root, out)
    status = {m.name: (m.status, m.reason) for m in res.members}
    assert status["a"][0] == status["c"][0] == "ran"
    assert status["b"][0] == "failed" and "result.csv: not written by sedtrack" in status["b"][1]
    assert (out / "b" / "result.csv").read_text() == "the user's own table\n"
    assert not (out / "b" / names.STAMP_FILE).exists()


def test_an_output_a_step_no_longer_writes_is_removed_unless_someone_changed_it(tmp_path):
    folder = tmp_path / "out"
    writes = {"x.txt": "1", "y.txt": "2", "z.txt": "3"}

    def step(staging):
        for name, text in writes.items():
            (staging / name).write_text(text)

    outputs.run_step(folder, "stamp.json", [], {"k": 1}, step)
    (folder / "z.txt").write_text("edited by hand")
    writes.pop("y.txt")
    writes.pop("z.txt")
    run = outputs.run_step(folder, "stamp.json", [], {"k": 2}, step)
    assert run.ran and run.kept == ("z.txt",)
    assert not (folder / "y.txt").exists()  # sedtrack's, no longer written: removed
    assert (folder / "z.txt").read_text() == "edited by hand"  # changed: kept
    assert outputs.foreign(folder) == ["z.txt"]


# ------------------------------------------------------------------- one writer per output


def start_held(root: Path, out: Path, hold: Path, *extra: str) -> subprocess.Popen:
    """``sedtrack run ROOT -o OUT --jobs 1`` whose step pauses in the folders ``hold``
    names (:mod:`tests.batch.command`), in a session of its own."""
    return subprocess.Popen(
        [sys.executable, "-m", "tests.batch.command", "run", str(root), "-o", str(out)]
        + ["--jobs", "1", *extra],
        cwd=REPO,
        env={**os.environ, HOLD_ENV: str(hold)},
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def stop(proc: subprocess.Popen) -> None:
    """End a run this test started, and its workers, if they still run (its session's
    group, signalled only while its leader is alive: never a reused id)."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_a_second_run_is_refused_and_a_killed_one_is_finished_by_the_next(root, tmp_path):
    # issue 16, 2: two runs on one output, or a rerun after kill -9 of the main process,
    # left folders stamped current without their files; the orphaned workers ran on
    out, hold = tmp_path / "out", tmp_path / "hold"
    hold.write_text("b")
    proc = start_held(root, out, hold)
    pid_file = hold.with_suffix(".pid")
    try:
        wait_for(pid_file.exists, "the run never reached folder b")
        worker = int(pid_file.read_text())
        before = snapshot(out)
        with pytest.raises(Busy, match=rf"pid {proc.pid} on host .*; wait for it"):
            run(root, out)
        assert snapshot(out) == before  # the refused run wrote nothing
        os.kill(proc.pid, signal.SIGKILL)  # the main process only: its worker must end too
        proc.wait()
        wait_for(lambda: not alive(worker), "the worker outlived its main process", 10)
    finally:
        stop(proc)
    hold.unlink()
    res = run_batch(root, out, steps={"pair": env_hold_step}, jobs=1)  # the same command again
    assert not res.failed
    assert {m.name: m.status for m in res.members} == {"a": "current", "b": "ran", "c": "ran"}
    assert any("took over the lock left by pid" in n for n in res.notes)
    assert pd.read_csv(out / "b" / "result.csv")["twice"].tolist() == [6.0]
    assert not list(out.rglob(names.LOCK_FILE)) and not list(out.rglob(".sedtrack-partial-*"))


def test_a_rerun_checks_the_files_a_stamp_lists_before_skipping(root, tmp_path):
    # issue 16, 2: a stamp whose files were missing said "current" and was never repaired
    out = tmp_path / "out"
    run(root, out)
    (out / "a" / "result.csv").unlink()
    (out / "c" / "report.html").write_text("my edits")
    res = run(root, out)
    status = {m.name: (m.status, m.reason) for m in res.members}
    assert status["a"] == ("ran", "") and status["b"] == ("current", "")
    assert pd.read_csv(out / "a" / "result.csv")["twice"].tolist() == [2.0, 4.0]
    # a file of sedtrack's that someone changed is theirs now: kept, and the folder says why
    assert (
        status["c"][0] == "failed"
        and "report.html: not written by sedtrack (or changed" in (status["c"][1])
    )
    assert (out / "c" / "report.html").read_text() == "my edits"
    (out / "c" / "report.html").unlink()
    assert {m.status for m in run(root, out).members} == {"current", "ran"}
    assert "my edits" not in (out / "c" / "report.html").read_text()


def test_a_stamp_is_written_only_after_every_file_it_vouches_for(tmp_path, monkeypatch):
    folder = tmp_path / "out"

    def step(staging):
        for name in ("x.txt", "y.txt"):
            (staging / name).write_text(name)

    real = os.replace

    def replace_then_die(src, dst):
        if Path(dst).name == "y.txt":  # the second output: a kill in the middle of the commit
            raise KeyboardInterrupt
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace_then_die)
    with pytest.raises(KeyboardInterrupt):
        outputs.run_step(folder, "stamp.json", [], {}, step)
    monkeypatch.setattr(outputs.os, "replace", real)
    assert not (folder / "stamp.json").exists()
    assert outputs.owns(folder, "x.txt")  # what moved is sedtrack's: the rerun may replace it
    assert outputs.run_step(folder, "stamp.json", [], {}, step).ran
    assert outputs.run_step(folder, "stamp.json", [], {}, step).ran is False
    assert (folder / "y.txt").read_text() == "y.txt"


def test_a_member_whose_pool_broke_after_it_finished_counts_as_ran(root, tmp_path):
    # the flaky test_a_crashing_worker_takes_down_only_its_own_folder: a member that had
    # finished when a crash broke the pool was redone alone, found current, reported so
    out = tmp_path / "out"
    task = _Task("a", str(root / "a"), str(out / "a"), "pair", echo_step, {}, False, None)
    assert _run_member(task).status == "ran"
    assert _run_member(task).status == "ran"  # redone in the same run: its stamp is this run's
    later = replace(task, stamp_before=batch._identity(out / "a" / names.STAMP_FILE))
    assert _run_member(later).status == "current"
    # a rewritten stamp is told apart by its inode, not by the clock: the same bytes, the
    # same mtime, rewritten, still differ
    stamp = out / "a" / names.STAMP_FILE
    mtime = stamp.stat().st_mtime_ns
    io.write_text(stamp, stamp.read_text())
    os.utime(stamp, ns=(mtime, mtime))
    assert _run_member(later).status == "ran"


def test_ctrl_c_ends_the_run_in_one_line_with_status_130_and_the_rerun_finishes(root, tmp_path):
    # issue 16, 7: Ctrl-C printed a KeyboardInterrupt traceback and exited -2
    out, hold = tmp_path / "out", tmp_path / "hold"
    hold.write_text("b")
    proc = start_held(root, out, hold)
    try:
        wait_for(hold.with_suffix(".pid").exists, "the run never reached folder b")
        worker = int(hold.with_suffix(".pid").read_text())
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends its foreground group
        _, err = proc.communicate(timeout=60)
    finally:
        stop(proc)
    text = err.decode()
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text
    lines = [line for line in text.splitlines() if line.strip() and "sedtrack run:" not in line]
    assert lines == [
        "sedtrack: interrupted; nothing half-written is left: run the same command again to finish"
    ]
    wait_for(lambda: not alive(worker), "the worker outlived Ctrl-C", 10)
    hold.unlink()
    res = run_batch(root, out, steps={"pair": env_hold_step}, jobs=1)  # the same command again
    assert not res.failed and res.members[0].status == "current"
    assert pd.read_csv(out / "c" / "result.csv")["twice"].tolist() == [8.0, 10.0, 12.0]


# --------------------------------------------------------------------- inputs stay inside


def camera_file(folder: Path, value: str) -> None:
    toml = folder / "experiment.toml"
    toml.write_text(toml.read_text().replace('file = "side.mkv"', f"file = {json.dumps(value)}"))


def sedtrack(*args: str) -> subprocess.CompletedProcess:
    """The ``sedtrack`` command in a process of its own (a hang fails the test)."""
    return subprocess.run(
        [sys.executable, "-c", "import sys; from sedtrack.cli import main; sys.exit(main())"]
        + list(args),
        cwd=REPO,
        capture_output=True,
        timeout=120,  # before issue 16, reading /dev/zero never ended
    )


def reasons(out: Path) -> dict[str, str]:
    table = pd.read_csv(out / names.BATCH_SUMMARY_CSV, keep_default_na=False)
    return dict(zip(table["folder"], table["reason"], strict=True))


def test_a_camera_file_outside_its_folder_is_refused(root, tmp_path):
    # issue 16, 3: a camera file could name ../, absolute paths, devices; /dev/zero hung
    bad = {"a": "../b/side.mkv", "b": "/dev/zero", "c": "./sedtrack/x.mkv"}
    for name, value in bad.items():
        camera_file(root / name, value)
    assert sedtrack("run", str(root), "-o", str(tmp_path / "o"), "--jobs", "1").returncode == 1
    for name, why in reasons(tmp_path / "o").items():
        assert f"cameras.side.file = {bad[name]!r}" in why
        assert "must lie inside its experiment folder" in why


def test_devices_and_pipes_are_refused_even_where_outside_files_are_allowed(root, tmp_path):
    camera_file(root / "a", "/dev/zero")
    os.mkfifo(root / "b" / "side.fifo")
    camera_file(root / "b", "side.fifo")
    out = tmp_path / "o"
    assert (
        sedtrack("run", str(root), "-o", str(out), "--allow-outside", "--jobs", "1").returncode == 1
    )
    why = reasons(out)
    assert "not a regular file" in why["a"] and "not a regular file" in why["b"], why


def test_a_video_outside_the_folder_is_hashed_into_the_stamp_when_allowed(root, tmp_path):
    videos = tmp_path / "videos"
    videos.mkdir()
    (videos / "a.mkv").write_bytes(b"first take")
    camera_file(root / "a", str(videos / "a.mkv"))
    out = tmp_path / "out"
    assert not run(root, out, allow_outside=True).failed
    stamp = json.loads((out / "a" / names.STAMP_FILE).read_text())
    assert str(videos / "a.mkv") in stamp["inputs"]
    assert run(root, out, allow_outside=True).members[0].status == "current"
    (videos / "a.mkv").write_bytes(b"second take")  # a replaced video is a new input
    assert run(root, out, allow_outside=True).members[0].status == "ran"
    with pytest.raises(ValueError, match="contains .*a.mkv, an input of"):
        run(root, videos, allow_outside=True)  # and outputs never go where inputs are


def test_the_python_face_passes_allow_outside_on(root, tmp_path, monkeypatch):
    import sedtrack

    video = tmp_path / "a.mkv"
    video.write_bytes(b"elsewhere")
    camera_file(root / "a", str(video))
    monkeypatch.setattr(batch, "default_steps", lambda: dict(STEPS))
    refused = sedtrack.run(root, tmp_path / "o1", jobs=1)
    assert "must lie inside its experiment folder" in refused.members[0].reason
    assert not sedtrack.run(root, tmp_path / "o2", jobs=1, allow_outside=True).failed


# ------------------------------------------------------------------------------ odds and ends


def test_a_symlinked_experiment_folder_is_followed_and_a_duplicate_refused(root, tmp_path):
    # issue 16, 7: symlinked experiment folders were skipped silently
    elsewhere = tmp_path / "elsewhere"
    write_experiment_folder(elsewhere / "d", "pair", "7")
    (root / "d").symlink_to(elsewhere / "d")
    (root / "loop").symlink_to(root)  # a link back up is not searched twice
    res = run(root, tmp_path / "out")
    assert [m.name for m in res.members] == ["a", "b", "c", "d"] and not res.failed
    (root / "again").symlink_to(root / "a")
    with pytest.raises(ValueError, match="are the same experiment folder"):
        run(root, tmp_path / "out")


def test_run_prints_the_steps_warnings_under_its_own_name(root, monkeypatch, capsys):
    # issue 16, 7: `sedtrack run` printed tracking's warnings as "sedtrack track:"
    monkeypatch.setattr(batch, "default_steps", lambda: {"pair": warning_step})
    assert main(["run", str(root), "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert "sedtrack run: warning: a: a looks odd" in err and "sedtrack track" not in err


def test_batch_report_links_are_url_encoded(tmp_path):
    # issue 16, 7: a '#' in a folder name broke its link
    root = tmp_path / "root"
    write_experiment_folder(root / "run #1", "pair", "1")
    run(root, tmp_path / "out")
    page = (tmp_path / "out" / names.BATCH_REPORT).read_text()
    assert 'href="run%20%231/report.html"' in page
