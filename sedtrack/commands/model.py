"""``sedtrack model``: one encounter of the two-roughness contact model (paper §2).

    sedtrack model --xi-L 0.06 --xi-S 0.012 --phi-L 45 --gamma 0.02 --lam 1 --mu-f 0.15 \\
        --theta0 10 --beta0 0 [--closure paper] [--path path.csv] [--plot path.png]

Angles are degrees on the command line and in every table written; the model's
scaling is kept for the rest (ξ = 2δ/(a1+a2), T = t u1⁰/a1, rates over u1⁰/a1).
Prints the event table; ``--path`` writes the path as CSV, ``--plot`` draws ξ and β1
against θ.  Omit ``--xi-L``/``--phi-L`` for the single-scale model, and give
``--xi0`` to start without contact.
"""

from __future__ import annotations

import argparse
import math
import sys

import pandas as pd

from model.contact import CLOSURES, ContactParams, simulate

#: Columns that hold angles (radians inside the model, degrees at this boundary).
ANGLE_COLUMNS = ("theta", "beta1", "phi1", "phi2")


def to_degrees(table: pd.DataFrame) -> pd.DataFrame:
    """A copy of a path or event table with its angle columns in degrees, renamed ``*_deg``."""
    out = table.copy()
    for col in ANGLE_COLUMNS:
        if col in out:
            out[col] = out[col].map(math.degrees)
    return out.rename(columns={c: f"{c}_deg" for c in ANGLE_COLUMNS if c in out})


def params_from_args(args: argparse.Namespace) -> ContactParams:
    """ContactParams from the command line (degrees converted to radians)."""
    phi = None if args.phi_L is None else math.radians(args.phi_L)
    return ContactParams(xi_L=args.xi_L, xi_S=args.xi_S, phi_L=phi, gamma=args.gamma,
                         lam=args.lam, mu_f=args.mu_f, closure=args.closure)


def register(subparsers) -> None:
    """Add the ``model`` subcommand."""
    p = subparsers.add_parser(
        "model", help="simulate one contact encounter of the two-roughness model",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--xi-L", dest="xi_L", type=float, help="large bump height 2δL/(a1+a2)")
    p.add_argument("--xi-S", dest="xi_S", type=float, help="small bump height 2δS/(a1+a2)")
    p.add_argument("--phi-L", dest="phi_L", type=float, help="large bump spacing (deg)")
    p.add_argument("--gamma", type=float, required=True, help="(ρ2 − ρ)/(ρ1 − ρ)")
    p.add_argument("--lam", type=float, required=True, help="size ratio a2/a1")
    p.add_argument("--mu-f", dest="mu_f", type=float, required=True, help="friction coefficient")
    p.add_argument("--theta0", type=float, required=True, help="initial θ (deg)")
    p.add_argument("--beta0", type=float, default=0.0, help="initial β1 (deg), in [-ΦL, 0]")
    p.add_argument("--xi0", type=float, help="start without contact at this gap")
    p.add_argument("--closure", choices=tuple(CLOSURES), default="consistent")
    p.add_argument("--path", help="write the path to this CSV file")
    p.add_argument("--plot", help="write a plot of ξ and β1 against θ to this PNG file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate, print the events, write what was asked for."""
    from sedtrack import io

    params = params_from_args(args)
    result = simulate(params, math.radians(args.theta0), math.radians(args.beta0),
                      xi0=args.xi0)
    events = to_degrees(result.events)
    sys.stdout.write(events.to_string(index=False, float_format=lambda x: f"{x:.6g}") + "\n")
    sys.stdout.write(f"status: {result.status}\n")
    if args.path:
        io.write_csv(args.path, to_degrees(result.path))
    if args.plot:
        from sedtrack.figures import plot_single

        plot_single(result, args.plot)
    return 0
