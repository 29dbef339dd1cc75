"""Whole encounters and ensemble averages (paper §2, §5; figures 13 and 15).

``encounter(params, offset, beta0)`` follows the heavy sphere from far above the light
one, through the contact stages of :mod:`sedtrack.model.contact`, to far below, with the
lab-frame motion of both spheres (:mod:`.free`, :mod:`.lab_frame`, :mod:`.encounter`);
``average_separation(params, theta)`` is eq. (5.1) over an ensemble of first contacts,
with the distribution of ξ at each θ (:mod:`.ensemble`).
"""

from .encounter import Encounter, encounter
from .ensemble import (
    FAST,
    REFERENCE,
    Ensemble,
    average_separation,
    sample_separations,
)

__all__ = [
    "FAST",
    "REFERENCE",
    "Encounter",
    "Ensemble",
    "average_separation",
    "encounter",
    "sample_separations",
]
