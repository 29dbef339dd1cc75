"""The axisymmetric model's cases as three-dimensional ones (docs/contact3d.md, §6).

The plane's bumps at β0 + jΦL become the :func:`~.topography.ring` of the same spacing
and height, turned so that its circle is the plane of motion and bump 0 sits at angle
β0 from the line of centres (on the −e_θ side for β0 > 0, eq. 2.33); no out-of-plane
offset.  :func:`simulate_axisymmetric` runs :func:`~.simulate3d.simulate3d` on that and
must reproduce :func:`sedtrack.model.contact.simulate` (tests/contact3d/test_reduction.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..contact.params import ContactParams
from .geometry import frame, line_of_centres, quaternion_from_matrix
from .params import PairParams
from .simulate import Encounter3D, simulate3d
from .topography import Topography, ring


def ring_orientation(theta0: float, beta0: float, azimuth0: float = 0.0) -> np.ndarray:
    """Quaternion putting the ring's circle in the plane of motion, bump 0 at β0.

    Body x → cosβ0 e_r − sinβ0 e_θ (bump 0), body y → −sinβ0 e_r − cosβ0 e_θ (the
    direction of increasing j, so bump j is at β0 + jΦL), body z → e_φ.
    """
    _, _, _, er, et, ep = frame(line_of_centres(theta0, azimuth0))
    c, s = math.cos(beta0), math.sin(beta0)
    m = np.column_stack([c * er - s * et, -s * er - c * et, ep])
    return quaternion_from_matrix(m)


def axisymmetric_case(
    params: ContactParams, theta0: float, beta0: float = 0.0
) -> tuple[PairParams, Topography, np.ndarray, int | None]:
    """(pair, ring topography, orientation, index of bump 0) of an axisymmetric case."""
    pair = PairParams.from_axisymmetric(params)
    topo = ring(params.xi_L, params.phi_L, params.xi_S)
    ref = None
    if topo.n_bumps:
        ref = int(np.flatnonzero(topo.meta["index"] == 0)[0])
    return pair, topo, ring_orientation(theta0, beta0), ref


def simulate_axisymmetric(
    params: ContactParams, theta0: float, beta0: float = 0.0, **kwargs
) -> Encounter3D:
    """:func:`simulate3d` on the three-dimensional version of an axisymmetric case."""
    pair, topo, q, ref = axisymmetric_case(params, theta0, beta0)
    return simulate3d(pair, topo, theta0, orientation=q, reference_bump=ref, **kwargs)
