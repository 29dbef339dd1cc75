"""``sedtrack hydro``: print the two-sphere mobility functions and L, M at given separations."""

from __future__ import annotations

import argparse

from sedtrack.cli.options import examples

DESCRIPTION = """\
Print the seventeen two-sphere mobility functions of the paper's eqs. (2.2)-(2.5) and the
relative mobilities L, M of eqs. (2.13)-(2.14) for a size ratio and one or more
separations (reference path: Jeffrey & Onishi twin-multipole series with the
near-contact singularities subtracted; lubrication forms below xi = 1e-6).

Normalisation (Jeffrey & Onishi 1984), with e_r from sphere 1 to sphere 2, lam = a2/a1,
and the forces F and torques L applied to the spheres:
  u1 = F1.[x11a e_r e_r + y11a (I - e_r e_r)]/(6 pi mu a1)
     + F2.[x12a e_r e_r + y12a (I - e_r e_r)]/(3 pi mu (a1+a2))
     - y11b L1 x e_r/(4 pi mu a1^2) - y21b L2 x e_r/(pi mu (a1+a2)^2)
  w1 = y11b F1 x e_r/(4 pi mu a1^2) + y12b F2 x e_r/(pi mu (a1+a2)^2)
     + L1.[x11c e_r e_r + y11c (I - e_r e_r)]/(8 pi mu a1^3)
     + L2.[x12c e_r e_r + y12c (I - e_r e_r)]/(pi mu (a1+a2)^3)
and the same for sphere 2 with 1 <-> 2 (x21 = x12, y21a = y12a, y21c = y12c).
All quantities are dimensionless: s = 2r/(a1+a2) is the centre distance, xi = s - 2 the
scaled gap (xi = 2 delta/(a1+a2)), gamma = (rho2-rho)/(rho1-rho) with lam^2 gamma < 1.
Far apart x11a -> 1, x12a -> 3/(2s), y12b -> -1/(2s^2), x12c -> 1/s^3.
"""

EXAMPLES = examples(
    "hydro",
    "sedtrack hydro --lam 1 --xi 1e-3 0.01 0.1",
    "sedtrack hydro --lam 0.5 --gamma 2 --s 2.05 3 --constants",
)


def register(subparsers) -> None:
    """Add ``hydro`` to the ``sedtrack`` command line."""
    p = subparsers.add_parser(
        "hydro",
        help="two-sphere mobility functions (eqs. 2.2-2.5) and L, M (2.13-2.14)",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--lam", type=float, required=True, help="size ratio a2/a1 (> 0)")
    p.add_argument(
        "--gamma",
        type=float,
        default=0.0,
        help="reduced density ratio (rho2-rho)/(rho1-rho), lam^2 gamma < 1 "
        "(default 0, a neutrally buoyant sphere 2; used for L, M only)",
    )
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--s", type=float, nargs="+", help="centre separations s = 2r/(a1+a2) > 2")
    where.add_argument("--xi", type=float, nargs="+", help="scaled gaps xi = s - 2 > 0")
    p.add_argument(
        "--constants",
        action="store_true",
        help="also print L1, M0, M1, M2, e1, e2 of eqs. (2.16)-(2.17)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Evaluate and print; bad values raise ValueError (reported by the CLI)."""
    import numpy as np

    from sedtrack.model import mobility_functions, near_contact_constants, relative_mobility
    from sedtrack.model.hydrodynamics import MOBILITY_NAMES

    if args.xi is not None:
        xi = np.array(args.xi, dtype=float)
        if not np.all(np.isfinite(xi)) or np.any(xi <= 0):
            raise ValueError(f"--xi must be finite and > 0, got {args.xi}")
        s = 2.0 + xi
    else:
        s = np.array(args.s, dtype=float)
        xi = s - 2.0
    funcs = mobility_functions(args.lam, s)
    big_l, big_m = relative_mobility(args.lam, args.gamma, s)
    header = f"{'':6s}" + "".join(f"{'xi = ' + format(x, '.4g'):>22s}" for x in xi)
    print(f"lam = {args.lam:g}, gamma = {args.gamma:g}")
    print(header)
    for name in MOBILITY_NAMES:
        print(f"{name:6s}" + "".join(f"{v:22.14e}" for v in np.atleast_1d(getattr(funcs, name))))
    for name, values in (("L", big_l), ("M", big_m)):
        print(f"{name:6s}" + "".join(f"{v:22.14e}" for v in np.atleast_1d(values)))
    if args.constants:
        c = near_contact_constants(args.lam, args.gamma)
        print(
            f"L1 = {c.L1:.12g}  M0 = {c.M0:.12g}  M1 = {c.M1:.12g}  M2 = {c.M2:.12g}  "
            f"e1 = {c.e1:.12g}  e2 = {c.e2:.12g}"
        )
    return 0
