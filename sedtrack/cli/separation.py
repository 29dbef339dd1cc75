"""``sedtrack separation``: nominal separation ξ0 of an inverted pair (eq. 3.2)."""

from __future__ import annotations

import argparse

from sedtrack.cli import estimator_args
from sedtrack.cli.options import examples
from sedtrack.estimators import methods

DESCRIPTION = """\
Estimate the nominal separation ξ0 = 2δ0/(a1 + a2) of two spheres at the instant the
vessel was inverted (heavy sphere below), from the fall apart that follows (the paper's
eq. 3.2, corrected: ξ0 = exp[(t1 ln ξ2 − t2 ln ξ1)/(t1 − t2)]), using the experiment
folder's pair table (DIR/sedtrack/pair.csv) or one given with --pair.

Three estimators, each with its 1σ split into tracking noise and the inversion
instant t0 (given, or read from experiment.toml):
  paper    eq. (3.2) from the times to reach ξ1 and ξ2 (default 0.05 and 0.10)
  leading  whole-track fit of ln ξ = ln ξ0 + c t up to ξ2 (the law behind eq. 3.2)
  exact    whole-track fit with the exact two-sphere L(ξ) (needs a2/a1 and γ)
Eq. (3.2) assumes L = L1 ξ, which is far from true at ξ = 0.05-0.1 (reports/hydrodynamics.md
tabulates L/(L1 ξ)): on exact falls it reads high by tens of per cent; see
reports/accuracy/estimators.md.

Rows whose quality flags spoil the centres (MISSING, BORDER, OCCLUDED, FIT, IDENTITY)
or that have no value are dropped first; the count is printed and kept in the results.
An estimator that refuses the track is reported and the others still run (the same
workflow as `sedtrack run`: sedtrack.estimators.workflow).

Results: printed, and written to DIR/sedtrack/separation.json (or OUT/DIR-name/ with
-o, or beside the --pair file).
"""

EXAMPLES = examples(
    "separation",
    "sedtrack run data_samples -o demo   # the pair tables: demo/*/pair.csv",
    "sedtrack separation data_samples/inverted_pair --pair demo/inverted_pair/pair.csv "
    "-o separation-results",
    "sedtrack separation --pair demo/inverted_pair/pair.csv --t0 1.0 "
    "--t0-sigma 0.033 --radii-m 3.18e-3 3.18e-3 --methods paper,leading -o separation-results",
)

METHODS = methods.SEPARATION_METHODS


def register(subparsers) -> None:
    """Add ``separation`` to the ``sedtrack`` command line."""
    p = subparsers.add_parser(
        "separation",
        help="nominal separation ξ0 of an inverted pair (eq. 3.2)",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--xi1", type=float, default=methods.XI1, help=f"first level ξ1 (default {methods.XI1})"
    )
    p.add_argument(
        "--xi2", type=float, default=methods.XI2, help=f"second level ξ2 (default {methods.XI2})"
    )
    p.add_argument(
        "--radii-m",
        type=float,
        nargs=2,
        metavar=("A1", "A2"),
        default=None,
        help="radii of the heavy and light sphere (m), for δ0 in metres",
    )
    p.add_argument("--lam", type=float, default=None, help="size ratio a2/a1 (exact law)")
    p.add_argument(
        "--gamma", type=float, default=None, help="density ratio γ = (ρ2 − ρ)/(ρ1 − ρ) (exact law)"
    )
    p.add_argument(
        "--noise",
        type=float,
        default=None,
        help="tracking noise of ξ (default: estimated from the track)",
    )
    estimator_args.add_common_arguments(p, "inverted-pair", METHODS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the estimators (:func:`sedtrack.estimators.workflow.separation`), print them,
    write separation.json."""
    from sedtrack.estimators import workflow
    from sedtrack.estimators.results import write_results
    from sedtrack.files.experiment import pick
    from sedtrack.files.names import SEPARATION_FILE
    from sedtrack.files.schema import load_pair

    chosen = estimator_args.parse_methods(args.methods, METHODS)
    known = estimator_args.command_inputs(args.folder, args.pair, "inverted-pair", "separation")
    t0, sigma_t0 = estimator_args.inversion(args, known)
    a1, a2 = args.radii_m if args.radii_m else (known.radius1_m, known.radius2_m)
    scale = (a1 + a2) / 2.0 if a1 is not None and a2 is not None else None
    lam = gamma = None
    if "exact" in chosen:
        lam = pick("the size ratio a2/a1", args.lam, known.lam, "--lam")
        gamma = pick("the density ratio γ", args.gamma, known.gamma, "--gamma")
    pair_path = estimator_args.pair_table_path(args)
    table = load_pair(pair_path)
    result = workflow.separation(
        table, t0, sigma_t0, chosen, args.xi1, args.xi2, args.noise, lam, gamma
    )
    estimator_args.report_outcome(result, scale, "ξ0")
    outdir = estimator_args.output_folder(args.folder, args.pair, args.output)
    path = estimator_args.write_output(
        outdir,
        SEPARATION_FILE,
        args.folder,
        lambda dest: write_results(
            dest,
            result.estimates,
            scale,
            {
                "pair_table": str(pair_path),
                "t0_s": t0,
                "sigma_t0_s": sigma_t0,
                "xi1": args.xi1,
                "xi2": args.xi2,
                "radii_m": [a1, a2],
                "noise": args.noise,
                **result.record(),
            },
        ),
    )
    print(f"written {path}")
    return 0
