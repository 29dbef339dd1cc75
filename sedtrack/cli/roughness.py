"""``sedtrack roughness``: hydrodynamic roughness δ0 from a sphere–plane fall (eq. 3.1)."""

from __future__ import annotations

import argparse

from sedtrack.cli import estimator_args
from sedtrack.cli.options import examples
from sedtrack.estimators import methods

DESCRIPTION = """\
Estimate the hydrodynamic roughness δ0 of a sphere that rested under a plane and fell
away after the vessel was inverted (the paper's eq. 3.1), from the experiment folder's
pair table (DIR/sedtrack/pair.csv) or a pair table given with --pair.

Three estimators, each with its 1σ split into tracking noise and the inversion
instant t0 (which cannot be fitted: give it, or it is read from experiment.toml):
  paper        eq. (3.1) from the times to fall one radius and one diameter
  lubrication  whole-track fit with the law U/U0 = δ/(a+δ) behind eq. (3.1)
  exact        whole-track fit with Brenner's (1961) exact mobility (recommended)
Eq. (3.1) is leading order in δ0/a and valid only for t_a < t_d < (2 + ln 2)·t_a; on
exact falls it is biased (its bias per δ0/a: reports/accuracy/estimators.md).

Rows whose quality flags spoil the centres (MISSING, BORDER, OCCLUDED, FIT, IDENTITY)
or that have no value are dropped first; the count is printed and kept in the results.
An estimator that refuses the track is reported and the others still run (the same
workflow as `sedtrack run`: sedtrack.estimators.workflow).

Results: printed, and written to DIR/sedtrack/roughness.json (or OUT/DIR-name/ with -o,
or beside the --pair file).
"""

EXAMPLES = examples(
    "roughness",
    "sedtrack run data_samples -o demo   # the pair tables: demo/*/pair.csv",
    "sedtrack roughness data_samples/plane_fall --pair demo/plane_fall/pair.csv "
    "-o roughness-results",
    "sedtrack roughness --pair demo/plane_fall/pair.csv --radius-m 3.18e-3 "
    "--t0 2.0 --t0-sigma 0.2 -o roughness-results",
)

METHODS = methods.ROUGHNESS_METHODS


def register(subparsers) -> None:
    """Add ``roughness`` to the ``sedtrack`` command line."""
    p = subparsers.add_parser(
        "roughness",
        help="roughness δ0 from a sphere-plane fall after inversion (eq. 3.1)",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--radius-m", type=float, default=None, help="sphere radius a (m)")
    p.add_argument(
        "--noise-m",
        type=float,
        default=None,
        help="tracking noise of the centre height (m; default: estimated)",
    )
    p.add_argument(
        "--u0-m-s",
        type=float,
        default=None,
        help="measured Stokes velocity U0 (m/s); fixes it in the fits (default free)",
    )
    estimator_args.add_common_arguments(p, "plane", METHODS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the estimators (:func:`sedtrack.estimators.workflow.roughness`), print them,
    write roughness.json."""
    from sedtrack.estimators import workflow
    from sedtrack.estimators.results import write_results
    from sedtrack.files.experiment import pick
    from sedtrack.files.names import ROUGHNESS_FILE
    from sedtrack.files.schema import load_pair

    chosen = estimator_args.parse_methods(args.methods, METHODS)
    known = estimator_args.command_inputs(args.folder, args.pair, "plane", "roughness")
    radius = pick("the sphere radius", args.radius_m, known.radius1_m, "--radius-m")
    t0, sigma_t0 = estimator_args.inversion(args, known)
    pair_path = estimator_args.pair_table_path(args)
    table = load_pair(pair_path)
    result = workflow.roughness(table, radius, t0, sigma_t0, chosen, args.noise_m, args.u0_m_s)
    estimator_args.report_outcome(result, radius, "δ0/a")
    outdir = estimator_args.output_folder(args.folder, args.pair, args.output)
    path = estimator_args.write_output(
        outdir,
        ROUGHNESS_FILE,
        args.folder,
        lambda dest: write_results(
            dest,
            result.estimates,
            radius,
            {
                "pair_table": str(pair_path),
                "radius_m": radius,
                "t0_s": t0,
                "sigma_t0_s": sigma_t0,
                "noise_m": args.noise_m,
                "u0_m_s": args.u0_m_s,
                **result.record(),
            },
        ),
    )
    print(f"written {path}")
    return 0
