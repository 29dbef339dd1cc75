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
