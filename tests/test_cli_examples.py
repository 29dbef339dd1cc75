"""One CLI vocabulary: every ``--help`` ends with examples, the examples run, and the old
spellings of renamed options still work with a deprecation message."""

from __future__ import annotations

import shlex
import shutil
from pathlib import Path

import pytest

from sedtrack.cli import COMMANDS, build_parser, main
from sedtrack.cli.options import EXAMPLES

REPO = Path(__file__).resolve().parents[1]
build_parser()  # registers every command's examples
#: The order the examples run in: each may use what an earlier one wrote.
ORDER = (
    "simulate",
    "track",
    "run",
    "compare",
    "roughness",
    "separation",
    "model",
    "hydro",
    "ensemble",
)


def help_of(command: str) -> str:
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    return sub.format_help()


@pytest.mark.parametrize("command", COMMANDS)
def test_every_help_ends_with_its_examples(command):
    lines = help_of(command).rstrip().splitlines()
    examples = EXAMPLES[command]
    assert examples, command
    assert lines[-len(examples) :] == [f"  {e}" for e in examples]
    assert all(e.startswith(f"sedtrack {command} ") or e.startswith("sedtrack ") for e in examples)
    assert any(e.startswith(f"sedtrack {command} ") for e in examples)


#: Commands whose examples need what data_samples/ does not hold, and why.
NOT_RUN = {
    "calibrate": "needs a calibration folder of target views; data_samples holds none "
    "(tests/calibration renders its own)",
}


def test_the_examples_cover_every_command():
    assert sorted(ORDER + tuple(NOT_RUN)) == sorted(COMMANDS)


@pytest.mark.parametrize(
    ("argv", "dest", "value", "new"),
    [
        (["simulate", "s.toml", "--out", "d"], "output", Path("d"), "-o/--output"),
        (["run", "root", "--out", "d"], "output", Path("d"), "-o/--output"),
        (["compare", "dir", "--out", "r.html"], "output", Path("r.html"), "-o/--output"),
        (["roughness", "dir", "--out", "d"], "output", Path("d"), "-o/--output"),
        (["separation", "dir", "--out", "d"], "output", Path("d"), "-o/--output"),
    ],
)
def test_old_spellings_work_and_say_they_are_deprecated(argv, dest, value, new, capsys):
    args = build_parser().parse_args(argv)
    assert getattr(args, dest) == value
    err = capsys.readouterr().err
    assert f"warning: --out is deprecated and will be removed; use {new}" in err


def test_workers_is_now_jobs(capsys):
    base = shlex.split(
        "ensemble --xi-L 0.03 --xi-S 0.005 --phi-L 29 --gamma 0.02 --lam 1 --mu-f 0.2 -o x.csv"
    )
    assert build_parser().parse_args(base + ["--workers", "3"]).jobs == 3
    assert "--workers is deprecated" in capsys.readouterr().err
    assert build_parser().parse_args(base + ["-j", "2"]).jobs == 2
    assert capsys.readouterr().err == ""  # the new spelling: no message


def test_same_options_for_the_same_things():
    for command in ("run", "simulate", "track", "compare", "roughness", "separation", "ensemble"):
        assert "-o OUT, --output OUT" in help_of(command).replace("FILE", "OUT").replace(
            "DIR", "OUT"
        ), command
    for command in ("run", "ensemble"):
        assert "-j N, --jobs N" in help_of(command)
    for command in ("run", "simulate", "track", "compare"):
        assert "--force" in help_of(command)


@pytest.mark.slow
def test_every_documented_example_runs(tmp_path, monkeypatch):
    shutil.copytree(REPO / "data_samples", tmp_path / "data_samples")
    monkeypatch.chdir(tmp_path)
    for command in ORDER:  # NOT_RUN's are left out, saying why
        for line in EXAMPLES[command]:
            argv = shlex.split(line, comments=True)
            assert argv[0] == "sedtrack"
            assert main(argv[1:]) == 0, line
    assert (tmp_path / "my_pair" / "truth.csv").is_file()
    assert (tmp_path / "demo" / "batch-report.html").is_file()
    assert (tmp_path / "guess.html").is_file()
    assert (tmp_path / "averages.png").is_file() and (tmp_path / "path.png").is_file()
