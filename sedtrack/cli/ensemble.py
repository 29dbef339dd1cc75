"""``sedtrack ensemble``: ensemble-averaged separation ⟨ξ(θ)⟩, eq. (5.1), and sweeps.

    sedtrack ensemble --xi-L 0.036 --xi-S 0.0057 --phi-L 29 --gamma 0.02 --lam 1 \\
        --mu-f 0.25 --closure paper --theta 20 48 86 90 --n-theta0 32 --n-beta0 32 \\
        -o averages.csv [--plot averages.png] [--theta0 5 10 20] [--sweep xi_S=0.0057,0.0034]
        [--distribution 86] [--jobs 2 | --scheduler tcp://HOST:PORT] [--fast]

Angles are degrees here and in every table; ξ = 2δ/(a1+a2).  The CSV has one row per
(sweep value, θ0 set, θ): ``sweep, value, theta0_deg`` ("all" for the (5.1) average,
else the fixed θ0 averaged over β0), ``theta_deg, mean_xi, p_small`` (the weight of the
point mass at ξS) and ``n`` (interactions averaged).  ``--distribution THETA`` also
writes the weighted samples (ξ_i, w_i) at that θ beside the CSV.  The work runs on a
local process pool (``--jobs``), or on a Dask cluster with ``--scheduler``.

``--3d`` averages the three-dimensional model (docs/contact3d.md) over θ0, sphere 1's
orientation and the offset's azimuth (``--n-beta0`` encounters per θ0 node), on the
paper's ring or random surfaces (``--surface random --surfaces N``); the CSV gains
``mean_xi_sigma``, the standard error of ``mean_xi``:
    sedtrack ensemble --xi-L 0.036 --xi-S 0.0057 --phi-L 29 --gamma 0.02 --lam 1 \\
        --mu-f 0.25 --closure paper --theta 22 48 86 --n-theta0 8 --n-beta0 8 \\
        --3d --surface random --surfaces 4 -o averages3d.csv
"""

from __future__ import annotations

import argparse
import math
import os
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

from sedtrack.cli import three_d
from sedtrack.cli.options import add_accuracy, add_jobs, add_output, examples
from sedtrack.files.accuracy import describe
from sedtrack.model.contact.params import CLOSURES, ContactParams

EXAMPLES = examples(
    "ensemble",
    "sedtrack ensemble --xi-L 0.036 --xi-S 0.0057 --phi-L 29 --gamma 0.02 --lam 1 --mu-f 0.25 "
    "--closure paper --theta 30 60 90 --n-theta0 6 --n-beta0 4 --fast -o averages.csv "
    "--plot averages.png --jobs 2",
)

#: Fields a sweep may vary (angles in degrees on the command line).
SWEEPABLE = ("xi_L", "xi_S", "phi_L", "gamma", "lam", "mu_f")
DEFAULT_THETA = tuple(range(5, 91, 5))


def parse_sweep(text: str | None) -> tuple[str, list[float]]:
    """``NAME=v1,v2,...`` → (name, values); no sweep → ("", [nan])."""
    if text is None:
        return "", [math.nan]
    name, _, values = text.partition("=")
    if name not in SWEEPABLE or not values:
        raise ValueError(
            f"sweep = {text!r}; allowed: NAME=v1,v2,... with NAME one of {', '.join(SWEEPABLE)}"
        )
    try:
        return name, [float(v) for v in values.split(",")]
    except ValueError:
        raise ValueError(f"sweep = {text!r}: values must be numbers") from None


def params_for(args: argparse.Namespace, name: str, value: float) -> ContactParams:
    """ContactParams from the command line with one swept field replaced."""
    fields = {k: getattr(args, k) for k in SWEEPABLE}
    if name:
        fields[name] = value
    if fields["phi_L"] is not None:
        fields["phi_L"] = math.radians(fields["phi_L"])
    return ContactParams(**fields, closure=args.closure)


@contextmanager
def executor_for(args: argparse.Namespace):
    """A Dask cluster's executor with ``--scheduler``, else a local process pool."""
    if args.scheduler:
        try:
            import distributed
        except ImportError:
            raise ValueError(
                "scheduler: --scheduler needs the dask extra (pip install 'sedtrack[dask]')"
            ) from None
        with distributed.Client(args.scheduler) as client:
            yield client.get_executor()
    else:
        if args.jobs < 1:
            raise ValueError(f"--jobs {args.jobs!r} is outside the allowed range >= 1")
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            yield pool


def table_rows(ens, name: str, value: float, fixed: bool) -> list[dict]:
    """CSV rows of one ensemble: the (5.1) average, or each fixed θ0 over β0."""
    import numpy as np

    rows = []
    sets = range(ens.theta0.size) if fixed else [None]
    for i in sets:
        mean = ens.mean if i is None else ens.mean_fixed(i)
        for k, th in enumerate(ens.theta):
            if i is None:
                _, _, p_small = ens.distribution(k)
                n = int(np.sum(ens.weights()[:, k] > 0)) * ens.beta0.size
            else:
                x = ens.xi[i, :, k]
                p_small = float(np.mean(x == ens.xi_S)) if th >= ens.theta0[i] else math.nan
                n = ens.beta0.size if th >= ens.theta0[i] else 0
            rows.append(
                {
                    "sweep": name,
                    "value": value,
                    "theta0_deg": "all" if i is None else math.degrees(ens.theta0[i]),
                    "theta_deg": math.degrees(th),
                    "mean_xi": mean[k],
                    "p_small": p_small,
                    "n": n,
                }
            )
    return rows


def register(subparsers) -> None:
    """Add the ``ensemble`` subcommand."""
    p = subparsers.add_parser(
        "ensemble",
        help="ensemble-averaged separation <xi(theta)>, eq. (5.1), and sweeps",
        description=__doc__,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--xi-L", dest="xi_L", type=float, required=True, help="large bump height 2δL/(a1+a2)"
    )
    p.add_argument(
        "--xi-S",
        dest="xi_S",
        type=float,
        required=True,
        help="small bump height 2δS/(a1+a2) (the ensemble starts every run from "
        "the bump envelope, which needs it)",
    )
    p.add_argument(
        "--phi-L", dest="phi_L", type=float, required=True, help="large bump spacing (deg)"
    )
    p.add_argument("--gamma", type=float, required=True, help="(ρ2 − ρ)/(ρ1 − ρ)")
    p.add_argument("--lam", type=float, required=True, help="size ratio a2/a1")
    p.add_argument("--mu-f", dest="mu_f", type=float, required=True, help="friction coefficient")
    p.add_argument("--closure", choices=tuple(CLOSURES), default="consistent")
    p.add_argument(
        "--theta",
        type=float,
        nargs="+",
        default=list(DEFAULT_THETA),
        help="angles θ (deg) to average at (default 5, 10, …, 90)",
    )
    p.add_argument(
        "--theta0",
        type=float,
        nargs="+",
        help="fixed first-contact angles θ0 (deg): average over β0 only",
    )
    p.add_argument("--n-theta0", dest="n_theta0", type=int, default=32)
    p.add_argument("--n-beta0", dest="n_beta0", type=int, default=32)
    p.add_argument(
        "--sweep",
        help="NAME=v1,v2,...: repeat for each value of one parameter "
        f"({', '.join(SWEEPABLE)}; phi_L in deg)",
    )
    p.add_argument(
        "--distribution",
        type=float,
        metavar="THETA",
        help="also write the distribution of ξ at this θ (deg)",
    )
    p.add_argument(
        "--fast",
        action="store_true",
        help="batched fast path (sedtrack.model.encounter.fast_ensemble; needs small "
        "bumps) instead of one solver run per interaction at the reference tolerances "
        "(sedtrack.model.encounter.ensemble.REFERENCE)",
    )
    add_jobs(p, "local worker processes (default: all cores)", default=os.cpu_count() or 1)
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler")
    add_output(p, "CSV file to write", required=True, metavar="FILE")
    p.add_argument("--plot", help="PNG file: <xi> against θ")
    three_d.add_arguments(p, ensemble=True)
    add_accuracy(p, describe("grid") + " (--n-theta0, --n-beta0)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the ensembles, write the CSV (and plot, distribution) atomically."""
    import numpy as np
    import pandas as pd

    from sedtrack.files import accuracy, io
    from sedtrack.files.progress import Progress
    from sedtrack.model.encounter.ensemble import REFERENCE, sample_separations

    args = argparse.Namespace(  # the grid at --accuracy (default: as given)
        **{
            **vars(args),
            "n_theta0": accuracy.grid(args.accuracy, args.n_theta0),
            "n_beta0": accuracy.grid(args.accuracy, args.n_beta0),
        }
    )
    name, values = parse_sweep(args.sweep)
    theta = np.radians(args.theta)
    theta0 = None if args.theta0 is None else np.radians(args.theta0)
    if args.distribution is not None:
        theta = np.unique(np.append(theta, math.radians(args.distribution)))
    rows, samples = [], []
    with executor_for(args) as ex, Progress(None, "sedtrack ensemble", "task") as progress:
        for value in values:
            if args.three_d:  # eq. (5.1) with bumps anywhere (--n-beta0: encounters per node)
                plane, sigma = three_d.run_ensemble(args, params_for(args, name, value), theta, ex)
                block = table_rows(plane, name, value, fixed=False)
                for row, s in zip(block, sigma, strict=True):
                    row["mean_xi_sigma"] = s
                rows += block
                continue
            label = f"{name} = {value:g}" if name else "ensemble"

            def on_task(done, total, label=label):
                progress.set_total(total * len(values))
                progress.done(f"{label}: {done}/{total}", log=False)

            ens = sample_separations(
                params_for(args, name, value),
                theta,
                args.n_theta0,
                args.n_beta0,
                executor=ex,
                theta0=theta0,
                **REFERENCE,
                method="fast" if args.fast else "reference",
                on_task=on_task,
            )
            rows += table_rows(ens, name, value, fixed=theta0 is not None)
            if args.distribution is not None:
                k = int(np.argmin(np.abs(ens.theta - math.radians(args.distribution))))
                xi, w, p_small = ens.distribution(k)
                samples.append(
                    pd.DataFrame(
                        {"sweep": name, "value": value, "xi": xi, "w": w, "p_small": p_small}
                    )
                )
    table = pd.DataFrame(rows)
    io.write_csv(args.output, table)
    if samples:
        out = Path(args.output)
        io.write_csv(out.with_name(f"{out.stem}_distribution.csv"), pd.concat(samples))
    if args.plot:
        from sedtrack.reporting.encounter_figures import plot_averages

        plot_averages(table, args.plot)
    print(table.to_string(index=False, float_format=lambda x: f"{x:.6g}"))
    return 0
