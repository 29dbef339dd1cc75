"""The theory of Zhao & Davis (paper §2, §4), dimensionless, on numpy and scipy.

Lengths are scaled by a1, velocities by the isolated Stokes velocity u1⁰ of the
heavy sphere, forces by 6πμa1u1⁰; angles are radians.  This package never imports
:mod:`sedtrack` and reads or writes no files.
"""

from .hydrodynamics import (  # re-exports: two-sphere hydrodynamics (issue 2)
    MobilityFunctions,
    NearContactConstants,
    mobility_functions,
    near_contact_constants,
    relative_mobility,
)
from .hydrodynamics.fast import FastMobility, fast_mobility

__all__ = [
    "FastMobility",
    "MobilityFunctions",
    "NearContactConstants",
    "fast_mobility",
    "mobility_functions",
    "near_contact_constants",
    "relative_mobility",
]
