"""The two-roughness contact model of Zhao & Davis (paper §2), event-driven.

``simulate(ContactParams(...), theta0, beta0)`` integrates one encounter through the
stages NC (no contact), L (one large bump), CS (small bumps), CSL (small bumps and a
large bump) and C2L (two large bumps), each rolling/slipping or rigid/sliding, and
returns an :class:`Interaction` with the path and the events.  Derivations, the
closures and the misprints of the paper are in ``model/README.md``.
"""

import lazy_loader

# Loaded on first use, so that reading CLOSURES or ContactParams (the command line's
# choices, a settings file) does not load the solver and scipy.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "coefficients": ["Coefficients", "k_coefficients"],
        "params": ["CLOSURES", "ContactParams", "RangeError"],
        "simulate": ["Interaction", "simulate"],
        "stages": ["Solution", "solve"],
    },
)
