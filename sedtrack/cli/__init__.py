"""The ``sedtrack`` command line.

Each subcommand lives in its own module under :mod:`sedtrack.cli` and
exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the handler.  This module only assembles them.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from sedtrack import __version__

#: Subcommand modules in :mod:`sedtrack.cli`, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "run",
    "simulate",
    "track",
    "calibrate",
    "compare",
    "roughness",
    "separation",  # the experiment
    "model",
    "ensemble",
    "hydro",  # the theory
)

DESCRIPTION = """\
Turn dual-camera video of two spheres settling through a viscous liquid into
trajectories, rotations and surface separations, and compare them with the
Zhao & Davis contact model for spheres with two scales of surface roughness.

Units: SI on the command line and in files, angles in degrees.
Run `sedtrack COMMAND --help` for the details of each command.

A first session:
  sedtrack simulate data_samples/pair_clean.toml -o my_pair   # synthetic experiment
  sedtrack track my_pair                                       # -> my_pair/sedtrack/
  sedtrack run data_samples -o demo                            # every folder + report
  sedtrack model --xi-L 0.06 --xi-S 0.012 --phi-L 45 --gamma 0.02 --lam 1 \\
                 --mu-f 0.15 --theta0 10 --beta0 0 --closure paper   # figure 4's events
"""


#: The exit status after Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="sedtrack",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"sedtrack {__version__}")
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"sedtrack.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sedtrack`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:  # Ctrl-C: one line, no traceback, the shell's status
        print(
            "sedtrack: interrupted; nothing half-written is left: run the same command "
            "again to finish",
            file=sys.stderr,
        )
        return INTERRUPTED
    except ValueError as err:  # bad input: say what and why, no traceback
        print(f"sedtrack: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # a file that cannot be read or written: name it
        where = f"{err.filename}: " if err.filename is not None else ""
        print(f"sedtrack: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
