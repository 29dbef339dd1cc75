"""``sedtrack compare DIR [SIM] [--model]``: overlay a tracked experiment and a simulation
of it, or the contact model with its fitted parameters."""

from __future__ import annotations

import argparse
from pathlib import Path

from sedtrack.cli.options import add_force, add_output, examples
from sedtrack.files.names import COMPARE_REPORT

DESCRIPTION = """\
Overlay what was measured in an experiment folder and what a simulation, or
the contact model with the parameters fitted to it, says should have happened,
and say how far apart they are.

DIR is an experiment folder that `sedtrack track DIR` or `sedtrack run` has
processed: its pair table is DIR/sedtrack/pair.csv (or DIR/pair.csv when DIR is
an output folder, e.g. OUT/NAME of `sedtrack run ROOT -o OUT`; or --pair FILE).
Compare it with either or both of
  SIM      a folder `sedtrack simulate SCENE.toml -o SIM` wrote (its truth.csv,
           the exact pair table of the scene) or such a truth.csv file; to
           compare with known parameters, write them into a scene file and
           simulate it;
  --model  the contact model run with figure 14's fit (b), read from the
           fits.json `sedtrack run` wrote beside the pair table (it needs fit
           settings with [contact] and [rotations]: `sedtrack run --help`); it
           runs from θ0 to θ = 90° on the lab clock t = t_c + T·a1/u1⁰, u1⁰
           from experiment.toml's viscosity, the contact instant t_c aligned
           with the track by θ (the time scale is not fitted: a wrong viscosity
           shows as a trend in the θ(t) residuals).

Each reference is interpolated at the measured instants (a simulation after
--time-offset; the model, aligned by θ, takes none); measured rows outside
its interval are not compared, rows whose quality flags spoil a quantity are
left out of it (rows without y, no top view, out of r1 − r2: the report
counts them).  The report is one self-contained HTML page: θ(t), ξ(θ), φ1(t),
φ2(t) and the heavy sphere's path relative to the light one overlaid, the
residuals against time, and per quantity (θ, φ1, φ2 in degrees, ξ, the gap
and r1 − r2 in µm) the rows compared, the bias, the RMS and the largest
residual, also printed here.

A simulation of the very scene a synthetic folder was rendered from leaves
residuals at the tracker's noise; a wrong scene (another β0 or friction) leaves
residuals orders of magnitude larger (tests/test_compare.py runs both on
data_samples/pair_contact).

To compare with a guess of the parameters, write them into a copy of the folder's
scene file, `sedtrack simulate` it, and give that folder as SIM.
"""

EXAMPLES = examples(
    "compare",
    "sedtrack track data_samples/pair_contact -o tracked",
    "sedtrack compare tracked/pair_contact data_samples/pair_contact",
    "sedtrack compare tracked/pair_contact data_samples/pair_contact -o guess.html --force",
    "sedtrack run data_samples -o demo      # reads data_samples/fit.toml",
    "sedtrack compare demo/pair_contact --model -o model.html   # run wrote compare.html",
)


def register(subparsers) -> None:
    """Add ``sedtrack compare``."""
    p = subparsers.add_parser(
        "compare",
        help="overlay a tracked experiment and a simulation, with residuals",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "dir",
        type=Path,
        help="experiment folder already tracked (or its output folder holding pair.csv)",
    )
    p.add_argument(
        "sim",
        type=Path,
        nargs="?",
        default=None,
        help="simulation folder (sedtrack simulate) or its truth.csv",
    )
    p.add_argument(
        "--model",
        action="store_true",
        help="also (or instead) compare with the contact model run with fit (b)'s "
        "parameters (fits.json beside the pair table)",
    )
    p.add_argument(
        "--pair",
        type=Path,
        default=None,
        help="the measured pair table, if not in DIR's output folder",
    )
    add_output(
        p,
        f"report to write (default: {COMPARE_REPORT} beside the pair table); "
        "an existing file is refused unless --force",
        metavar="FILE",
    )
    add_force(p, "replace an existing report")
    p.add_argument(
        "--time-offset",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="measured time of the simulation's t = 0 (default 0: the same "
        "clock, as for a folder rendered from the scene); SIM only: "
        "refused with --model alone, whose clock is aligned by θ",
    )
    p.set_defaults(func=_run)


def _run(args) -> int:
    from sedtrack.reporting.compare import (
        check_request,
        find_pair_table,
        load_inputs,
        write_compare_report,
    )
    from sedtrack.reporting.html import format_cell

    pair_path = find_pair_table(args.dir, args.pair)
    out = args.output if args.output is not None else pair_path.parent / COMPARE_REPORT
    check_request(out, args.force, args.sim is not None, args.time_offset)  # before the model
    inputs = load_inputs(args.dir, args.sim, pair_path, args.model)
    tables = write_compare_report(out, inputs, args.time_offset, args.force)
    for label, table in tables.items():
        width = max(len(q) for q in table["quantity"])
        print(f"measured − {label}")
        print(f"  {'quantity':<{width}}  unit  rows  {'bias':>11}  {'rms':>11}  {'max abs':>11}")
        for row in table.to_dict("records"):
            print(
                f"  {row['quantity']:<{width}}  {row['unit']:<4}  {row['rows']:>4}  "
                + "  ".join(f"{format_cell(row[k]):>11}" for k in ("bias", "rms", "max abs"))
            )
    print(f"report: {out}")
    return 0
