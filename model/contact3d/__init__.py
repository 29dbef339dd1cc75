"""The two-roughness contact model in three dimensions (docs/contact3d.md).

``simulate3d(PairParams(...), topography, theta0, orientation=...)`` integrates one
encounter with any topography (:mod:`.topography`): bumps anywhere on the heavy sphere
with their own heights, the small-bump layer, the line of centres free to move in
azimuth, both spheres' orientations as quaternions; the contacts found at every event
by one complementarity problem (:mod:`.complementarity`).  ``ensemble3d`` is eq. (5.1)
over orientations, offset azimuths and topography realisations.  With the paper's ring
in the plane of motion it is the axisymmetric model (:mod:`.reduction`).

Relative imports only: the package is importable as ``model.contact3d`` and as
``sedtrack.model.contact3d``.
"""

from .dynamics import SMALL, Segment3D
from .ensemble import Ensemble3D, axisymmetric_samples, ensemble3d
from .params import PairParams
from .reduction import axisymmetric_case, ring_orientation, simulate_axisymmetric
from .simulate import Encounter3D, simulate3d
from .topography import (
    Constant,
    Empirical,
    LogNormal,
    Topography,
    count_for_spacing,
    effective_layer_height,
    hard_core,
    heights_from_csv,
    poisson,
    ring,
)

__all__ = [
    "SMALL",
    "Constant",
    "Empirical",
    "Encounter3D",
    "Ensemble3D",
    "LogNormal",
    "PairParams",
    "Segment3D",
    "Topography",
    "axisymmetric_case",
    "axisymmetric_samples",
    "count_for_spacing",
    "effective_layer_height",
    "ensemble3d",
    "hard_core",
    "heights_from_csv",
    "poisson",
    "ring",
    "ring_orientation",
    "simulate3d",
    "simulate_axisymmetric",
]
