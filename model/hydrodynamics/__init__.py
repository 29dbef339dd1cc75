"""Two-sphere hydrodynamics: mobility functions of eqs. (2.2)–(2.5) for any size ratio.

Reference path: Jeffrey & Onishi (1984) twin-multipole series with the near-contact
singularities subtracted (:mod:`.twin_multipole`, :mod:`.series`, :mod:`.lubrication`,
:mod:`.resistance`); in the hard band the exact bispherical solutions, Jeffery (1915)
for X^C and the transverse problems of O'Neill & Majumdar (1970) for Y
(:mod:`sedtrack.model.bispherical_transverse`, tabulated per λ by :mod:`.transverse`); inverted
to mobilities (:mod:`.mobility`); relative mobilities
L, M and their near-contact constants, eqs. (2.13)–(2.17) (:mod:`.relative`); per-λ
interpolants for hot loops (:mod:`.fast`), their tables kept on disk per λ
(:mod:`.table_cache`).
"""

from .mobility import MOBILITY_NAMES, MobilityFunctions, mobility_functions
from .relative import (
    NearContactConstants,
    near_contact_constants,
    relative_mobility,
)

__all__ = [
    "MOBILITY_NAMES",
    "MobilityFunctions",
    "NearContactConstants",
    "mobility_functions",
    "near_contact_constants",
    "relative_mobility",
]
