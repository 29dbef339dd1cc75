"""``sedtrack model``: one encounter of the two-roughness contact model (paper §2).

Sphere 1 is the HEAVY sphere (the larger Stokes velocity; it carries the bumps and
falls past sphere 2, the light one).  Give the pair in ONE of two ways:

dimensionless (the model's scaling):
    sedtrack model --lam 1 --gamma 0.02 --xi-L 0.06 --xi-S 0.012 \\
        --phi-L 45 --mu-f 0.15 --theta0 10 --beta0 0 --closure paper

dimensional (SI: metres, kg/m³, Pa s):
    sedtrack model --radius1 3e-3 --radius2 3e-3 --density1 1400 --density2 1106 \\
        --fluid-density 1100 --viscosity 0.5 --delta-L 1.8e-4 --delta-S 3.6e-5 \\
        --phi-L 45 --mu-f 0.15 --theta0 10 --beta0 0 --closure paper

The dimensional inputs are converted (sedtrack.files.units.PairScales) to λ = a2/a1,
γ = (ρ2 − ρ)/(ρ1 − ρ), ξ = 2δ/(a1 + a2); time is scaled by a1/u1⁰ with
u1⁰ = 2(ρ1 − ρ)g a1²/(9μ) (eq. 2.6).  λ²γ < 1 must hold (else swap the spheres).
Omit the large bumps (--xi-L/--delta-L with --phi-L) for the single-scale model of
Davis (1992), and give --xi0 (or --gap0 in metres) to start without contact.

--closure paper is the paper's leading-order model (L = L1ξ, bump profile
ξ = ξL − β1²/(2λ), the κ = 2 its printed figures imply); consistent (the default) is
the two-sphere geometry of eq. (2.30) (κ = 1) with the full lubrication functions
(model/README.md, §5).

Angles are degrees on the command line and in every table (θ from gravity, β1 from
the line of centres to the nearest large bump, in [−ΦL, 0]).  Prints the event table
(IC, S, R, LC, CS, CSL, CL, C2L, AL, END; docs/model.md); --path writes the path as CSV and
--plot draws ξ and β1 against θ.  With dimensional inputs both tables also get t_s
(seconds) and gap_m (metres), and the path CSV every SI column of PairScales.path_in_si.

--3d runs the three-dimensional model (docs/contact3d.md): the line of centres may turn in
azimuth, the ring may be tipped out of the plane of motion (--tilt) or the bumps placed at
random (--surface random); it prints the events with θ, azimuth and ξ and the contact log
(each large-bump contact: entry, exit, the side it left by), --contacts writes the log:
    sedtrack model --lam 1 --gamma 0.02 --xi-L 0.036 --xi-S 0.0057 --phi-L 29 \\
        --mu-f 0.25 --theta0 20 --closure paper --3d --tilt 10 --contacts contacts.csv
"""

from __future__ import annotations

import argparse
import math
import sys

from sedtrack.cli import three_d
from sedtrack.cli.options import add_accuracy, examples
from sedtrack.files.accuracy import describe
from sedtrack.files.units import G_STANDARD, PairScales, fold_beta0, fold_note, to_degrees
from sedtrack.model.contact.params import CLOSURES, ContactParams, RangeError

EXAMPLES = examples(
    "model",
    "sedtrack model --lam 1 --gamma 0.02 --xi-L 0.06 --xi-S 0.012 --phi-L 45 --mu-f 0.15 "
    "--theta0 10 --beta0 0 --closure paper",
    "sedtrack model --radius1 3e-3 --radius2 3e-3 --density1 1400 --density2 1106 "
    "--fluid-density 1100 --viscosity 0.5 --delta-L 1.8e-4 --delta-S 3.6e-5 --phi-L 45 "
    "--mu-f 0.15 --theta0 10 --beta0 0 --closure paper --path path.csv --plot path.png",
)

#: The dimensionless inputs: attribute → flag (ContactParams field names).
DIMENSIONLESS = {
    "lam": "--lam",
    "gamma": "--gamma",
    "xi_L": "--xi-L",
    "xi_S": "--xi-S",
    "xi0": "--xi0",
}
#: The dimensional inputs: attribute (PairScales fields, bump heights, gap), flag,
#: metavar and help.
SI_INPUTS = (
    ("radius1_m", "--radius1", "M", "radius a1 of the heavy sphere 1 (m)"),
    ("radius2_m", "--radius2", "M", "radius a2 of the light sphere 2 (m)"),
    ("density1_kg_m3", "--density1", "KG_M3", "density ρ1 of sphere 1 (kg/m³), above the fluid's"),
    ("density2_kg_m3", "--density2", "KG_M3", "density ρ2 of sphere 2 (kg/m³)"),
    ("fluid_density_kg_m3", "--fluid-density", "KG_M3", "density ρ of the fluid (kg/m³)"),
    ("viscosity_pa_s", "--viscosity", "PA_S", "dynamic viscosity μ of the fluid (Pa s)"),
    ("delta_L_m", "--delta-L", "M", "large bump height δL (m)"),
    ("delta_S_m", "--delta-S", "M", "small bump height δS (m)"),
    ("gap0_m", "--gap0", "M", "start without contact at this surface gap δ (m)"),
    (
        "gravity_m_s2",
        "--gravity",
        "M_S2",
        f"gravitational acceleration (m/s², default {G_STANDARD})",
    ),
)
DIMENSIONAL = {dest: flag for dest, flag, _, _ in SI_INPUTS}
#: Required in each form (the roughness scales and the initial gap are optional).
REQUIRED = {
    "dimensionless": ("lam", "gamma"),
    "dimensional": (
        "radius1_m",
        "radius2_m",
        "density1_kg_m3",
        "density2_kg_m3",
        "fluid_density_kg_m3",
        "viscosity_pa_s",
    ),
}
#: Angles: radians in the model, degrees on these flags (ContactParams and simulate fields).
ANGLE_FLAGS = {"phi_L": "--phi-L", "theta0": "--theta0", "beta0": "--beta0"}
#: In the dimensional form, a ContactParams field's error is about these flags.
DERIVED_FROM = {
    "lam": "--radius1/--radius2",
    "gamma": "--density1/--density2",
    "xi_L": "--delta-L",
    "xi_S": "--delta-S",
}


def _given(args: argparse.Namespace, names) -> list[str]:
    return [n for n in names if getattr(args, n) is not None]


def input_form(args: argparse.Namespace) -> str:
    """``"dimensionless"`` or ``"dimensional"``: exactly one form, complete, else ValueError.

    The message names the flags given from both forms, or the missing ones.
    """
    both = {"dimensionless": _given(args, DIMENSIONLESS), "dimensional": _given(args, DIMENSIONAL)}
    flags = {**DIMENSIONLESS, **DIMENSIONAL}
    if both["dimensionless"] and both["dimensional"]:
        raise ValueError(
            "give the pair either dimensionless or dimensional, not both: got "
            + ", ".join(flags[n] for n in both["dimensionless"])
            + " and "
            + ", ".join(flags[n] for n in both["dimensional"])
        )
    form = next((f for f, given in both.items() if given), None)
    if form is None:
        raise ValueError(
            "give the pair: dimensionless (--lam, --gamma, optionally --xi-L, "
            "--xi-S) or dimensional (--radius1, --radius2, --density1, "
            "--density2, --fluid-density, --viscosity, optionally --delta-L, "
            "--delta-S); see --help"
        )
    missing = [flags[n] for n in REQUIRED[form] if getattr(args, n) is None]
    if missing:
        raise ValueError(f"{form} input is missing {', '.join(missing)}")
    return form


def _naming_flags(err: ValueError, flags: dict[str, str]) -> ValueError:
    """``err`` prefixed with the flags whose field names it mentions."""
    named = [flag for field, flag in flags.items() if f"{field} =" in str(err)]
    return ValueError(f"{', '.join(dict.fromkeys(named))}: {err}") if named else err


def _flag_error(err: ValueError, flags: dict[str, str], args: argparse.Namespace) -> ValueError:
    """``err`` about the command line: an angle's range restated in the degrees of its flag
    (the model checks radians), any other error prefixed with the flags it names."""
    if isinstance(err, RangeError) and err.field in ANGLE_FLAGS:
        return ValueError(
            err.restate(ANGLE_FLAGS[err.field], getattr(args, err.field), math.degrees(1.0), "deg")
        )
    return _naming_flags(err, flags)


def scales_from_args(args: argparse.Namespace) -> PairScales:
    """PairScales from the dimensional flags (ValueError naming the flag on bad values)."""
    try:
        return PairScales(
            args.radius1_m,
            args.radius2_m,
            args.density1_kg_m3,
            args.density2_kg_m3,
            args.fluid_density_kg_m3,
            args.viscosity_pa_s,
            G_STANDARD if args.gravity_m_s2 is None else args.gravity_m_s2,
        )
    except ValueError as err:
        raise _naming_flags(err, DIMENSIONAL) from None


def params_from_args(args: argparse.Namespace, scales: PairScales | None = None) -> ContactParams:
    """ContactParams from the command line (degrees converted to radians).

    With ``scales`` (the dimensional form) λ, γ, ξL and ξS come from the SI inputs.
    """
    phi = None if args.phi_L is None else math.radians(args.phi_L)
    if scales is None:
        base = dict(lam=args.lam, gamma=args.gamma, xi_L=args.xi_L, xi_S=args.xi_S)
        flags = DIMENSIONLESS
    else:
        try:
            base = scales.contact_inputs(args.delta_L_m, args.delta_S_m)
        except ValueError as err:
            raise _naming_flags(err, DIMENSIONAL) from None
        flags = DERIVED_FROM
    try:
        return ContactParams(**base, phi_L=phi, mu_f=args.mu_f, closure=args.closure)
    except ValueError as err:
        raise _flag_error(err, {**flags, "phi_L": "--phi-L", "mu_f": "--mu-f"}, args) from None


def register(subparsers) -> None:
    """Add the ``model`` subcommand."""
    p = subparsers.add_parser(
        "model",
        help="simulate one contact encounter of the two-roughness model",
        description=__doc__,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    nd = p.add_argument_group("dimensionless pair (either this group or the dimensional one)")
    nd.add_argument("--lam", type=float, help="size ratio a2/a1 (sphere 1 heavy)")
    nd.add_argument("--gamma", type=float, help="density ratio (ρ2 − ρ)/(ρ1 − ρ); λ²γ < 1")
    nd.add_argument("--xi-L", dest="xi_L", type=float, help="large bump height 2δL/(a1+a2)")
    nd.add_argument("--xi-S", dest="xi_S", type=float, help="small bump height 2δS/(a1+a2)")
    nd.add_argument("--xi0", type=float, help="start without contact at this gap 2δ/(a1+a2)")
    si = p.add_argument_group("dimensional pair, SI (either this group or the dimensionless one)")
    for dest, flag, metavar, text in SI_INPUTS:
        si.add_argument(flag, dest=dest, type=float, metavar=metavar, help=text)
    p.add_argument(
        "--phi-L",
        dest="phi_L",
        type=float,
        metavar="DEG",
        help="angle between neighbouring large bumps on sphere 1's equator (deg)",
    )
    p.add_argument(
        "--mu-f",
        dest="mu_f",
        type=float,
        required=True,
        help="Coulomb friction coefficient of the contacts",
    )
    p.add_argument(
        "--theta0",
        type=float,
        required=True,
        metavar="DEG",
        help="initial angle of the line of centres from gravity (deg), [0, 90)",
    )
    p.add_argument(
        "--beta0",
        type=float,
        default=0.0,
        metavar="DEG",
        help="initial angle of the nearest large bump (deg), any value: folded by whole "
        "periods ΦL into (-ΦL, 0], the range it is reported in (the bumps repeat every ΦL)",
    )
    p.add_argument(
        "--theta-end",
        dest="theta_end",
        type=float,
        default=90.0,
        metavar="DEG",
        help="stop when θ reaches this angle (deg), (θ0, 180]; default 90, where "
        "the paper stops; 180 runs until contact is over",
    )
    p.add_argument(
        "--closure",
        choices=tuple(CLOSURES),
        default="consistent",
        help="paper: the paper's leading-order model (κ = 2, reproduces its "
        "figures); consistent: eq. (2.30) geometry and full lubrication",
    )
    p.add_argument("--path", help="write the path to this CSV file")
    p.add_argument("--plot", help="write a plot of ξ and β1 against θ to this PNG file")
    three_d.add_arguments(p, ensemble=False)
    add_accuracy(p, describe("mobility"))
    p.set_defaults(func=run)


def _theta_end(args: argparse.Namespace) -> float:
    """``--theta-end`` in radians, checked in the degrees it was given in."""
    if not args.theta0 < args.theta_end <= 180.0:
        raise ValueError(
            f"--theta-end = {args.theta_end!r} is outside the allowed range "
            f"(theta0, 180] = ({args.theta0:g}, 180] deg"
        )
    return math.radians(args.theta_end)


def mobility_provider(level: str):
    """The mobility functions' provider at the accuracy ``level``
    (:func:`sedtrack.files.accuracy.mobility`): None for the fast path (the model's
    default), :mod:`sedtrack.model.hydrodynamics` itself for the reference series."""
    from sedtrack.files.accuracy import mobility

    if mobility(level) == "fast":
        return None
    from sedtrack.model import hydrodynamics

    return hydrodynamics


def run(args: argparse.Namespace) -> int:
    """Simulate, print the events, write what was asked for."""
    from sedtrack.files import io
    from sedtrack.model.contact.simulate import simulate

    form = input_form(args)
    scales = scales_from_args(args) if form == "dimensional" else None
    params = params_from_args(args, scales)
    three_d.check(args, params)
    xi0 = args.xi0 if scales is None or args.gap0_m is None else scales.to_xi(args.gap0_m)
    theta_end = _theta_end(args)
    beta0_deg = args.beta0
    if not math.isfinite(beta0_deg):
        raise ValueError(f"--beta0 = {beta0_deg!r}: must be a finite angle (deg)")
    if params.phi_L is not None:
        phi_L_deg = math.degrees(params.phi_L)
        beta0_deg = fold_beta0(args.beta0, phi_L_deg)
        note = fold_note(args.beta0, phi_L_deg)
        if note:
            sys.stdout.write(f"# --beta0: {note}\n")
    if args.three_d:
        return _run_3d(args, params, scales, xi0, theta_end, beta0_deg)
    try:
        result = simulate(
            params,
            math.radians(args.theta0),
            math.radians(beta0_deg),
            xi0=xi0,
            theta_end=theta_end,
            provider=mobility_provider(args.accuracy),
        )
    except ValueError as err:  # simulate's ranges are in radians; name the flag, in degrees
        start = {
            "theta0": "--theta0",
            "beta0": "--beta0",
            "xi0": "--xi0" if scales is None else "--gap0",
        }
        raise _flag_error(err, start, args) from None
    events, path = result.events, result.path
    fmt = lambda x: "none" if x is None else f"{x:.6g}"  # noqa: E731
    if scales is not None:
        events, path = scales.path_in_si(events), scales.path_in_si(path)
        sys.stdout.write(
            f"# lam = {fmt(params.lam)}, gamma = {fmt(params.gamma)}, xi_L = "
            f"{fmt(params.xi_L)}, xi_S = {fmt(params.xi_S)}; u1_0 = "
            f"{fmt(scales.u10_m_s)} m/s, a1/u1_0 = {fmt(scales.time_scale_s)} s "
            "per unit T\n"
        )
    sys.stdout.write(to_degrees(events).to_string(index=False, float_format=fmt) + "\n")
    sys.stdout.write(f"status: {result.status}\n")
    if args.path:
        io.write_csv(args.path, to_degrees(path))
    if args.plot:
        from sedtrack.reporting.paper_figures import plot_single

        plot_single(result, args.plot)
    return 0


def _run_3d(args, params, scales, xi0, theta_end: float, beta0_deg: float) -> int:
    """``--3d``: one encounter of the three-dimensional model; prints events and contacts."""
    from sedtrack.files import io

    if args.plot:
        raise ValueError("--plot draws the axisymmetric model's path; with --3d use --path")
    try:
        (events, path, contacts), status = three_d.run_model(
            args,
            params,
            math.radians(args.theta0),
            math.radians(beta0_deg),
            xi0,
            theta_end,
            provider=mobility_provider(args.accuracy),
        )
    except ValueError as err:
        raise _flag_error(err, {"theta0": "--theta0", "xi0": "--xi0"}, args) from None
    if scales is not None:
        events, path = scales.path_in_si(events), scales.path_in_si(path)
    fmt = lambda x: f"{x:.6g}"  # noqa: E731
    shown = [
        c for c in ("label", "T", "theta_deg", "azimuth_deg", "xi", "contacts_to") if c in events
    ]
    sys.stdout.write(events[shown].to_string(index=False, float_format=fmt) + "\n")
    sys.stdout.write("contacts:\n" + contacts.to_string(index=False, float_format=fmt) + "\n")
    sys.stdout.write(f"status: {status}\n")
    if args.path:
        io.write_csv(args.path, path)
    if args.contacts:
        io.write_csv(args.contacts, contacts)
    return 0
