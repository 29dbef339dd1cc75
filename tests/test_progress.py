"""Progress of long work (sedtrack.files.progress): lines off a terminal, a closing summary."""

from __future__ import annotations

import io
import re
import time

import pytest

from sedtrack.files import progress
from sedtrack.files.progress import Progress, closing_summary, iterate, stage, starting
from sedtrack.pipeline.batch import run_batch
from tests.batch.steps import echo_step, write_experiment_folder


def test_a_line_per_finished_task_with_elapsed_and_time_left():
    out = io.StringIO()
    with Progress(4, "work", "folder", out=out) as p:
        for name in "abcd":
            p.done(name, "ran", seconds=1.5)
        p.done("e", "failed", "no video")
    first, *lines = out.getvalue().splitlines()
    assert first == "work: 4 folders to do"  # at once: the first task may take a while
    assert len(lines) == 5
    assert lines[0].startswith("work: 1/4 folders: a ran in 1.5 s; elapsed ")
    # an estimate of the time left while tasks remain, none after the last one
    assert all("left" in line for line in lines[:3]) and "left" not in lines[3]
    assert "e failed (no video)" in lines[4]
    unknown = io.StringIO()
    Progress(None, "ensemble", "task", out=unknown)
    assert unknown.getvalue() == "ensemble: started\n"


def test_a_command_says_it_started_before_its_libraries_load(monkeypatch):
    out = io.StringIO()
    starting("sedtrack run", out=out)
    assert out.getvalue().startswith("sedtrack run: starting (loading ")

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(progress.sys, "stdout", Tty())
    starting("sedtrack run")  # on a terminal the bar follows: nothing
    assert progress.sys.stdout.getvalue() == ""


def test_time_left_is_elapsed_over_done_times_remaining(monkeypatch):
    clock = iter([0.0, 30.0])  # the start, then the first finished task 30 s later
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    out = io.StringIO()
    p = Progress(4, "work", "folder", out=out)
    p.done("a")
    assert "elapsed 30 s, about 1 min 30 s left" in out.getvalue()  # 30 s x 3 remaining


def test_iterate_prints_at_most_every_few_seconds_and_at_the_end(monkeypatch):
    ticks = iter(float(t) for t in range(100))  # one second per step
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(ticks))
    out = io.StringIO()
    assert list(iterate(range(30), 30, "side", "frame", out=out)) == list(range(30))
    lines = out.getvalue().splitlines()
    assert len(lines) == 30 // int(progress.EVERY_S) + 1  # every EVERY_S s, then the end
    assert re.match(r"side: 10/30 frames; elapsed 10 s, about 20 s left", lines[0])
    assert lines[-1].startswith("side: 30 frames in ")


def test_nothing_when_told_not_to_show():
    out = io.StringIO()
    Progress(2, "w", show=False, out=out).done("a")
    assert list(iterate([1, 2], 2, "w", show=False, out=out)) == [1, 2]
    with stage("w: step", show=False, out=out):
        pass
    assert out.getvalue() == ""


def test_stage_says_done_or_failed():
    out = io.StringIO()
    with stage("f: tracking", out=out):
        pass
    with pytest.raises(RuntimeError), stage("f: fits", out=out):
        raise RuntimeError("boom")
    done, failed = out.getvalue().splitlines()
    assert done.startswith("f: tracking: done in ") and failed.startswith("f: fits: failed after ")


def test_terminal_or_not_is_decided_by_stdout(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(progress.sys, "stdout", Tty())
    assert progress.on_terminal()
    with Progress(2, "w") as p:
        assert p.bar is not None  # a tqdm bar, on stderr
    monkeypatch.setattr(progress.sys, "stdout", io.StringIO())
    assert not progress.on_terminal()
    assert Progress(2, "w").bar is None


def test_closing_summary_counts_successes_and_gives_each_failure_its_reason():
    text = closing_summary(
        "sedtrack run", [("a", "ran", ""), ("b", "current", ""), ("c", "failed", "no video")]
    )
    assert text.splitlines() == [
        "sedtrack run: 2 of 3 succeeded (1 ran, 1 current), 1 failed",
        "  c: failed: no video",
    ]


def test_a_piped_batch_prints_a_line_per_folder_and_the_summary(tmp_path, capsys):
    root = tmp_path / "root"
    for name in ("a", "b", "c"):
        write_experiment_folder(root / name, "pair", "1")
    write_experiment_folder(root / "d", "pair", "fail")
    res = run_batch(
        root, tmp_path / "out", steps={"pair": echo_step}, settings={"log": str(tmp_path / "l")}
    )
    lines = capsys.readouterr().out.splitlines()  # capsys: stdout is not a terminal
    finished = [
        line for line in lines if line.startswith("sedtrack run: ") and "/4 folders" in line
    ]
    assert len(finished) == 4 and any(
        re.search(r"d failed in .*\(RuntimeError", line) for line in finished
    )
    assert any(line.startswith("sedtrack run: batch step") for line in lines)
    assert "sedtrack run: 3 of 4 succeeded (3 ran), 1 failed" in str(res)


def test_a_long_stage_is_not_silent(monkeypatch):
    monkeypatch.setattr(progress, "EVERY_S", 0.05)
    out = io.StringIO()
    with stage("f: fit (b)", out=out):
        time.sleep(0.3)  # longer than a few beats; the beats come from a thread
    lines = out.getvalue().splitlines()
    assert lines[-1].startswith("f: fit (b): done in ")
    assert len(lines) >= 3 and all("still running" in line for line in lines[:-1])
