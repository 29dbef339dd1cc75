"""The consistent closure: physically sensible on every figure case, and its differences
from the paper closure are the ones model/README.md explains."""

from __future__ import annotations

import pytest

from sedtrack.model.contact import simulate
from tests.contact.helpers import FIG4, FIG6, D, assert_sensible, params

CASES = [(FIG4, {}, 10, 0)] + [
    (FIG6, ch, t0, b0)
    for ch, t0, b0 in [
        ({}, 10, 0),
        ({"mu_f": 0.1}, 10, 0),
        ({"xi_L": 0.02}, 10, 0),
        ({"xi_L": 0.05}, 10, 0),
        ({"xi_S": 0.002}, 10, 0),
        ({"xi_S": 0.024}, 10, 0),
        ({"phi_L": D(24)}, 10, 0),
        ({"phi_L": D(36)}, 10, 0),
        ({}, 10, -15),
        ({}, 10, -25),
        ({}, 40, 0),
        ({}, 70, 0),
    ]
]


@pytest.mark.parametrize("base, changes, theta0, beta0", CASES)
def test_sensible(base, changes, theta0, beta0):
    result = simulate(params(base, closure="consistent", **changes), D(theta0), D(beta0))
    assert result.status == "separated"
    assert_sensible(result)


def test_narrower_bumps_let_small_bumps_in_between():
    """κ = 1 halves β1² of the profile: with ξL = 0.05 the small bumps fit between two
    large ones (ΦL,min = 2√(λ(ξL − ξS)) = 23.5° < 30°), so C2L (paper) becomes CS."""
    p = params(FIG6, closure="consistent", xi_L=0.05)
    assert p.phi_L_min < p.phi_L < params(FIG6, xi_L=0.05).phi_L_min
    stages = set(simulate(p, D(10), 0.0).events.to_stage)
    assert "CS" in stages and "C2L" not in stages
