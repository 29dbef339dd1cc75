"""Tabulated fall laws: against closed forms, the exact mobilities and each other."""

import math

import numpy as np
import pytest

from sedtrack.estimators import falls
from sedtrack.model import approaching_spheres, sphere_plane


def test_lubrication_law_matches_closed_form():
    # G(h) = ln h + h exactly for U/U0 = h/(1 + h).  The Hermite tabulation error bound
    # du⁴/384·max|G''''| is 2.6e-11·h on the fine grid; measured 1.1e-10 over the range.
    law = falls.plane_lubrication()
    h = np.geomspace(1e-9, 19.0, 400)
    err = law.potential(h) - (np.log(h) + h)
    assert np.ptp(err) < 3e-10


def test_position_inverts_potential():
    for law in (falls.plane_lubrication(), falls.plane_brenner(), falls.pair_leading_order()):
        big_t = np.linspace(0.0, 6.0, 200)
        x = law.position(1e-3, big_t)
        assert np.allclose(law.elapsed(1e-3, x), big_t, atol=1e-9, rtol=0)
        assert x[0] == pytest.approx(1e-3, rel=1e-12)
        assert np.all(np.diff(x) > 0)


@pytest.mark.parametrize("h", [2e-5, 1e-3, 0.1, 1.0, 5.0])
def test_brenner_law_rate_is_the_exact_mobility(h):
    # dG/dh = 1/m(h): central difference of the tabulated G against Brenner's series.
    law = falls.plane_brenner()
    d = 1e-4 * h
    slope = (law.potential(h + d) - law.potential(h - d)) / (2 * d)
    assert slope == pytest.approx(1.0 / sphere_plane.normal_mobility(h), rel=1e-6)


def test_brenner_law_near_contact_is_lubrication():
    # Below 1e-5 the law uses the Cox–Brenner form; dG/dh there → 1/h (1 + O(h ln h)).
    law = falls.plane_brenner()
    h = 1e-7
    slope = (law.potential(1.001 * h) - law.potential(0.999 * h)) / (0.002 * h)
    assert slope * h == pytest.approx(1.0, abs=5 * h * math.log(1 / h))


def test_pair_exact_law_equal_spheres():
    law = falls.pair_exact(1.0, 0.02)
    for xi in (1e-4, 0.05, 0.5):
        d = 1e-4 * xi
        slope = (law.potential(xi + d) - law.potential(xi - d)) / (2 * d)
        assert slope == pytest.approx(1.0 / approaching_spheres.relative_mobility(xi), rel=1e-6)


def test_pair_rate():
    # eq. (2.12) at θ = π: k = 2(1 − λ²γ)u1⁰/((1 + λ)a1); equal spheres: (1 − γ)u1⁰/a1.
    assert falls.pair_rate(1.0, 0.02, 5e-4, 3e-3) == pytest.approx(0.98 * 5e-4 / 3e-3)


def test_position_beyond_table_refused_or_clipped():
    law = falls.pair_leading_order()
    with pytest.raises(ValueError, match="tabulated range"):
        law.position(1e-3, 50.0)
    assert law.position(1e-3, 50.0, clip=True) == pytest.approx(law.x_max)


@pytest.mark.parametrize("field", ["x0", "rate", "fps", "duration"])
def test_synthetic_fall_validation(field):
    kw = dict(x0=1e-3, rate=0.1, t0=1.0, fps=30.0, duration=10.0)
    kw[field] = -1.0
    with pytest.raises(ValueError, match=field):
        falls.SyntheticFall(**kw)
