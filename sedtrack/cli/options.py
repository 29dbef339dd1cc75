"""One vocabulary for the ``sedtrack`` subcommands: the same option for the same thing.

- ``-o/--output``: where a command writes (a folder, or a file for the commands that
  write one); the deprecated spelling ``--out`` is accepted, with a deprecation message
  on stderr.
- ``-j/--jobs N``: local worker processes; the deprecated ``--workers`` likewise.
- ``--force``: redo or replace what already exists.
- ``--fit-settings FILE``: the model-fit settings (fit.toml).
- ``--accuracy fast|default|reference``: accuracy against time in every costly step
  (:mod:`sedtrack.files.accuracy` defines what each level sets).

Every ``sedtrack COMMAND --help`` ends with examples (:func:`examples`); the tests run
each one (tests/test_cli_examples.py), in order, in a copy of ``data_samples``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: Deprecated spelling -> the option that replaces it (kept for one release).
DEPRECATED = {"--out": "-o/--output", "--workers": "-j/--jobs"}

#: The examples of each command, in the order ``--help`` shows them (filled by register).
EXAMPLES: dict[str, tuple[str, ...]] = {}


class _Store(argparse._StoreAction):
    """``store``, and a one-line deprecation message when a deprecated spelling is used."""

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string in DEPRECATED:
            print(
                f"sedtrack {parser.prog.split()[-1]}: warning: {option_string} is deprecated "
                f"and will be removed; use {DEPRECATED[option_string]}",
                file=sys.stderr,
            )
        super().__call__(parser, namespace, values, option_string)


def add_output(p, help: str, *, required: bool = False, metavar: str = "OUT", type=Path) -> None:
    """``-o/--output`` (``args.output``); ``--out`` is its deprecated spelling."""
    p.add_argument(
        "-o",
        "--output",
        "--out",
        dest="output",
        action=_Store,
        metavar=metavar,
        type=type,
        required=required,
        default=None,
        help=f"{help} (--out: deprecated spelling)",
    )


def add_jobs(p, help: str, default: int | None = None) -> None:
    """``-j/--jobs N`` (``args.jobs``); ``--workers`` is its deprecated spelling."""
    p.add_argument(
        "-j",
        "--jobs",
        "--workers",
        dest="jobs",
        action=_Store,
        metavar="N",
        type=int,
        default=default,
        help=f"{help} (--workers: deprecated spelling)",
    )


def add_force(p, help: str) -> None:
    """``--force`` (``args.force``)."""
    p.add_argument("--force", action="store_true", help=help)


def add_accuracy(p, stages: str) -> None:
    """``--accuracy LEVEL`` (``args.accuracy``, default ``default``); ``stages`` names what
    it changes in this command (:mod:`sedtrack.files.accuracy`)."""
    from sedtrack.files.accuracy import DEFAULT, LEVELS

    p.add_argument(
        "--accuracy",
        choices=LEVELS,
        default=DEFAULT,
        help=f"accuracy against time (default: {DEFAULT}, the settings as given): {stages}",
    )


def examples(command: str, *lines: str) -> str:
    """The epilog of ``command``'s help: its examples, each a runnable command line
    (``# comments`` allowed), registered in :data:`EXAMPLES` for the tests."""
    EXAMPLES[command] = lines
    body = "\n".join(f"  {line}" for line in lines)
    return f"Examples (from a folder holding a copy of data_samples/):\n{body}\n"
