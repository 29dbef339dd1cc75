"""``--3d`` of ``sedtrack model`` and ``sedtrack ensemble``: the contact model in three
dimensions (docs/contact3d.md), with a surface chosen on the command line.

Surfaces: ``ring`` (default) is the paper's ring of bumps ξL apart by ΦL, turned so
that its circle is the plane of motion with the nearest bump at β0, then tipped by
``--tilt`` degrees about the line of centres (0: the axisymmetric case);
``random`` puts bumps uniform on the sphere at mean spacing ΦL, none closer than 0.6 ΦL,
heights ξL or lognormal (``--height-sigma``), sphere 1's orientation uniform at random
(``--seed`` sets both).  Angles are degrees on the command line and in every table
(the theory's ``*_rad`` columns are written as ``*_deg``).
"""

from __future__ import annotations

import argparse
import math

SURFACES = ("ring", "random")


def add_arguments(p: argparse.ArgumentParser, ensemble: bool) -> None:
    """The ``--3d`` group of options."""
    g = p.add_argument_group("three-dimensional model (--3d)")
    g.add_argument(
        "--3d",
        dest="three_d",
        action="store_true",
        help="use the three-dimensional contact model (the line of centres may turn in "
        "azimuth; bumps anywhere on sphere 1)",
    )
    g.add_argument(
        "--surface",
        choices=SURFACES,
        default="ring",
        help="ring: the paper's ring (tipped by --tilt); random: bumps uniform on the "
        "sphere at mean spacing ΦL (default ring)",
    )
    g.add_argument(
        "--height-sigma",
        dest="height_sigma",
        type=float,
        default=0.0,
        metavar="S",
        help="random surface: log-s.d. of the bump heights about the median ξL (default 0)",
    )
    g.add_argument("--seed", type=int, default=0, help="random surface and orientation seed")
    if ensemble:
        g.add_argument(
            "--surfaces",
            type=int,
            default=4,
            metavar="N",
            help="random surface: realisations averaged over (default 4)",
        )
    else:
        g.add_argument(
            "--tilt",
            type=float,
            default=0.0,
            metavar="DEG",
            help="ring: turn it about the line of centres out of the plane of motion (deg)",
        )
        g.add_argument(
            "--azimuth0",
            type=float,
            default=0.0,
            metavar="DEG",
            help="azimuth of the initial offset of the line of centres (deg)",
        )
        g.add_argument("--contacts", metavar="CSV", help="write the contact log to this file")


def check(args: argparse.Namespace, params) -> None:
    """ValueError when ``--3d`` is asked for a pair without large bumps."""
    if args.three_d and params.xi_L is None:
        raise ValueError(
            "--3d needs the large bumps: give --xi-L (or --delta-L) and --phi-L; "
            "without them the encounter is the axisymmetric one"
        )


def pair(params):
    """The 3D pair of an axisymmetric parameter set."""
    from sedtrack.model.contact3d import PairParams

    return PairParams.from_axisymmetric(params)


def surface(args: argparse.Namespace, params, seed: int):
    """The topography the options describe (dimensionless heights, radians)."""
    from sedtrack.model.contact3d import random_surface, ring

    if args.surface == "ring":
        return ring(params.xi_L, params.phi_L, params.xi_S)
    return random_surface(params.phi_L, params.xi_L, params.xi_S, args.height_sigma, seed=seed)


def start(args: argparse.Namespace, params, theta0: float, beta0: float):
    """(pair, surface, sphere 1's orientation, reference bump) at first contact: the
    ring in the plane of motion with bump 0 at β0, tipped by ``--tilt`` about the line
    of centres; a random surface in a uniformly random orientation."""
    from scipy.spatial.transform import Rotation

    from sedtrack.model.contact3d.geometry import frame, line_of_centres
    from sedtrack.model.contact3d.reduction import axisymmetric_case, ring_orientation

    if args.surface == "random":
        rotation = Rotation.random(random_state=args.seed)
        return pair(params), surface(args, params, args.seed), rotation, None
    pair3d, ring, _, ref = axisymmetric_case(params, theta0, beta0)
    azimuth0 = math.radians(args.azimuth0)
    q = ring_orientation(theta0, beta0, azimuth0)
    if args.tilt == 0.0:
        return pair3d, ring, q, ref
    e_r = frame(line_of_centres(theta0, azimuth0))[3]
    tilt = Rotation.from_rotvec(math.radians(args.tilt) * e_r)
    w, x, y, z = q  # scipy orders a quaternion scalar last
    return pair3d, ring, tilt * Rotation.from_quat([x, y, z, w]), ref


def run_model(args, params, theta0: float, beta0: float, xi0, theta_end: float, provider=None):
    """One encounter: (events, path, contact log) with angles in degrees, and its status;
    ``provider`` supplies the mobility functions (None: the fast path)."""
    from sedtrack.files.units import radian_columns_in_degrees
    from sedtrack.model.contact3d import simulate3d

    pair3d, topography, rotation, ref = start(args, params, theta0, beta0)
    run = simulate3d(
        pair3d,
        topography,
        theta0,
        orientation=rotation,
        azimuth0=math.radians(args.azimuth0),
        xi0=xi0,
        theta_end=theta_end,
        reference_bump=ref,
        provider=provider,
    )
    tables = (run.events, run.path, run.contact_log())
    return tuple(radian_columns_in_degrees(t) for t in tables), run.status


def run_ensemble(args, params, theta, executor):
    """Eq. (5.1) in 3D at ``theta`` (rad): the axisymmetric ensemble's form of the result
    (``.plane``, for the CSV rows) and the standard error of ⟨ξ⟩ at each θ."""
    from sedtrack.model.contact3d import ensemble3d

    if args.theta0 is not None or args.distribution is not None or args.fast:
        raise ValueError(
            "--3d averages over θ0 by eq. (5.1): --theta0, --distribution and "
            "--fast are for the axisymmetric model"
        )
    count = 1 if args.surface == "ring" else args.surfaces
    if count < 1:
        raise ValueError(f"--surfaces = {count}: give at least 1")
    surfaces = [surface(args, params, args.seed + k) for k in range(count)]
    ens = ensemble3d(
        pair(params),
        surfaces,
        theta,
        n_theta0=args.n_theta0,
        n_samples=args.n_beta0,
        seed=args.seed,
        executor=executor,
    )
    return ens.plane, ens.standard_error()
