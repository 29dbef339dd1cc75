"""The command line assembles and teaches."""

import subprocess
import sys

from sedtrack.cli import COMMANDS, main


def test_help_lists_every_command(capsys):
    try:
        main(["--help"])
    except SystemExit as exit_:
        assert exit_.code == 0
    out = capsys.readouterr().out
    assert "usage: sedtrack" in out
    for name in COMMANDS:
        assert name in out


def test_console_script_runs():
    done = subprocess.run(
        [sys.executable, "-m", "sedtrack", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0
    assert done.stdout.startswith("sedtrack ")


# --- a file where a folder is expected and a folder where a file is expected (review C1/C2)


def _error(capsys, argv):
    """Exit status and stderr of ``main(argv)``; a traceback would fail the test."""
    status = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return status, err


def test_file_given_as_experiment_folder(tmp_path, capsys):
    note = tmp_path / "notes.md"
    note.write_text("# not a folder\n")
    for command in ("roughness", "separation", "track", "run"):
        status, err = _error(capsys, [command, str(note)])
        assert status == 2, command
        assert str(note) in err and err.startswith("sedtrack: error:"), command


def test_folder_given_as_scene_or_pair_table(tmp_path, capsys):
    status, err = _error(capsys, ["simulate", str(tmp_path), "-o", str(tmp_path / "x")])
    assert status == 2 and f"{tmp_path}: not a regular file (a folder" in err
    status, err = _error(
        capsys,
        [
            "roughness",
            "--pair",
            str(tmp_path),
            "--t0",
            "1",
            "--t0-sigma",
            "0.1",
            "--radius-m",
            "0.003",
        ],
    )
    assert status == 2 and f"{tmp_path}: cannot read the pair table" in err


def test_unparsable_pair_table_names_the_file(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n1,2,3,4\n")  # pandas: "Expected 2 fields in line 3, saw 4"
    status, err = _error(
        capsys,
        ["roughness", "--pair", str(bad), "--t0", "1", "--t0-sigma", "0.1", "--radius-m", "0.003"],
    )
    assert status == 2 and f"{bad}: not a pair table CSV" in err


def test_os_error_in_a_command_names_the_file(tmp_path, capsys):
    folder = tmp_path / "exp"
    folder.mkdir()
    (folder / "experiment.toml").write_text('schema_version = 1\nkind = "nothing"\n')
    taken = tmp_path / "taken"
    taken.write_text("a file where the output folder should go\n")
    # the batch folder cannot be made: mkdir raises FileExistsError, cli.main reports it
    status, err = _error(capsys, ["run", str(folder), "-o", str(taken), "--jobs", "1"])
    assert status == 2 and err.startswith(f"sedtrack: error: {taken}: ")
