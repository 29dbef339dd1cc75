"""The two-roughness contact model of Zhao & Davis (paper §2), event-driven.

``simulate(ContactParams(...), theta0, beta0)`` integrates one encounter through the
stages NC (no contact), L (one large bump), CS (small bumps), CSL (small bumps and a
large bump) and C2L (two large bumps), each rolling/slipping or rigid/sliding, and
returns an :class:`Interaction` with the path and the events.  Derivations, the
closures and the misprints of the paper are in ``model/README.md``.
"""

from .coefficients import Coefficients, k_coefficients
from .params import CLOSURES, ContactParams, RangeError
from .simulate import Interaction, simulate
from .stages import Solution, solve

__all__ = [
    "CLOSURES",
    "Coefficients",
    "ContactParams",
    "Interaction",
    "RangeError",
    "Solution",
    "k_coefficients",
    "simulate",
    "solve",
]
