"""What the estimator commands (``sedtrack roughness``, ``sedtrack separation``) share: the
arguments, the pair table and known values they read, where results go, what they print.

The pair table is ``DIR/sedtrack/pair.csv`` (written by the tracking step) or any CSV in
the :data:`sedtrack.files.schema.PAIR` columns given with ``--pair``.  Every value the
estimators take from ``experiment.toml`` (:func:`sedtrack.files.experiment.known_values`)
can be given on the command line instead, and a value that is neither in the file nor
given is refused with a message naming the option to use.

The inversion instant t0 is ``inversion_s``.  The file records no uncertainty for it, so
σ_t0 defaults to one frame period of the side camera (the instant is known to the frame
it was recorded in); without a folder (``--pair`` alone) it must be given with
``--t0-sigma``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from sedtrack.cli.options import add_output
from sedtrack.files.names import OUTPUT_NAME, PAIR_TABLE

if TYPE_CHECKING:
    from sedtrack.files.experiment import Known


def add_common_arguments(p, kind: str, methods: tuple[str, ...]) -> None:
    """The arguments both commands share: DIR, --pair, t0 and its σ, --methods, -o."""
    p.add_argument(
        "folder",
        metavar="DIR",
        type=Path,
        nargs="?",
        default=None,
        help=f"experiment folder (kind = {kind})",
    )
    p.add_argument(
        "--pair",
        metavar="FILE",
        type=Path,
        default=None,
        help="pair table CSV (default DIR/sedtrack/pair.csv)",
    )
    p.add_argument("--t0", type=float, default=None, help="inversion instant t0 (s)")
    p.add_argument(
        "--t0-sigma",
        type=float,
        default=None,
        help="1σ uncertainty of the inversion instant t0 (s); default: one frame period of "
        "DIR's side camera (experiment.toml); required with --pair and no DIR",
    )
    p.add_argument(
        "--methods",
        default=",".join(methods),
        help=f"comma-separated subset of {','.join(methods)} (default all)",
    )
    add_output(p, "output root: results go to OUT/<DIR name>/ (default DIR/sedtrack/)")


def inversion(args, known: Known) -> tuple[float, float]:
    """(t0, σ_t0) from the command line or experiment.toml."""
    from sedtrack.files.experiment import pick

    t0 = pick("the inversion instant t0", args.t0, known.t0_s, "--t0")
    sigma = pick("the uncertainty of t0", args.t0_sigma, known.sigma_t0_s, "--t0-sigma")
    return t0, sigma


def pair_table_path(args) -> Path:
    """--pair, else DIR/sedtrack/pair.csv."""
    return args.pair or args.folder / OUTPUT_NAME / PAIR_TABLE


def parse_methods(text: str, allowed: tuple[str, ...]) -> list[str]:
    """The ``--methods`` list, refused if empty or naming an unknown estimator."""
    methods = [m.strip() for m in text.split(",") if m.strip()]
    unknown = sorted(set(methods) - set(allowed))
    if unknown or not methods:
        raise ValueError(f"--methods: unknown {unknown}, choose from {', '.join(allowed)}")
    return methods


def command_inputs(folder: Path | None, pair: Path | None, kind: str, command: str) -> Known:
    """Check that a folder or a pair table is given; the folder's known values and kind."""
    if folder is None and pair is None:
        raise ValueError("give an experiment folder DIR or a pair table with --pair")
    from sedtrack.files.experiment import known_values

    known = known_values(folder)
    if known.kind is not None and known.kind != kind:
        raise ValueError(f"{folder}: kind = {known.kind!r}; {command} needs kind {kind!r}")
    return known


def output_folder(folder: Path | None, pair: Path | None, out: Path | None) -> Path:
    """Where results go: :func:`sedtrack.files.io.output_folder` of DIR, else OUT, else
    beside --pair."""
    if folder is not None:
        from sedtrack.files.io import output_folder as experiment_outputs

        return experiment_outputs(folder, out)
    if out is not None:
        return out
    assert pair is not None
    return pair.parent


def write_output(outdir: Path, name: str, folder: Path | None, write) -> Path:
    """Write ``outdir/name`` with ``write(path)`` as sedtrack writes every output: never
    among the experiment folder's inputs, under the output folder's lock, replacing only a
    file sedtrack wrote (:mod:`sedtrack.files.outputs`); return its path."""
    from sedtrack.files import outputs

    if folder is not None:
        outputs.check_outputs({Path(folder): outdir})
    with outputs.folder_lock(outdir):
        return outputs.write_owned(outdir, name, write)


def report_outcome(outcome, scale_m: float | None, symbol: str) -> None:
    """Print an :class:`~sedtrack.estimators.workflow.Outcome`: its estimates, the rows
    dropped by their quality flags and each failure (on stderr).

    Raises ValueError with every reason when no estimator succeeded.
    """
    from sedtrack.estimators.results import (
        failure_notes,
        format_estimate,
        require_estimates,
        rows_note,
    )

    require_estimates(outcome)
    for e in outcome.estimates.values():
        print(format_estimate(e, scale_m, symbol))
    print(rows_note(outcome))
    for line in failure_notes(outcome):
        print(line, file=sys.stderr)
