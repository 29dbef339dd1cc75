"""Stimson & Jeffery (1926): two equal spheres translating together along their line of centres."""

import numpy as np
import pytest

from sedtrack.model import stimson_jeffery as sj

S_GRID = [2.0001, 2.001, 2.01, 2.1, 2.5, 3.0, 5.0, 10.0]


def test_touching_limit():
    # Contact value quoted by the hydrodynamics issue (x11a + x12a ≈ 1.5500, λ ≈ 0.6451,
    # Cooley & O'Neill 1969 for touching spheres).  At ξ = 1e-8 the approach to contact
    # is O(ξ) ~ 1e-8 away, so the 4-5 quoted digits bound the tolerance.
    lam = sj.drag_factor(2.0 + 1e-8)
    assert lam == pytest.approx(0.6451, abs=1e-4)
    assert sj.mobility_sum(2.0 + 1e-8) == pytest.approx(1.5500, abs=1e-4)


def test_mobility_is_inverse_drag():
    s = np.array(S_GRID)
    assert np.allclose(sj.mobility_sum(s) * sj.drag_factor(s), 1.0, rtol=1e-15, atol=0)


def test_monotone_between_contact_and_infinity():
    s = np.geomspace(2.0001, 200.0, 60)
    lam = sj.drag_factor(s)
    assert np.all(np.diff(lam) > 0)
    assert lam[0] > 0.645 and lam[-1] < 1.0


def test_far_field_leading_terms():
    # x11a + x12a = 1 + 3/(2s) - 1/s^3 + c4/s^4 + ...; each coefficient is checked by
    # scaling the residual of the previous truncation.  c4 = -15/4 is the far-field
    # x11a term -60λ³/((1+λ)⁴s⁴) at λ = 1 (issue 2), independent of this series.
    s = np.array([25.0, 50.0, 100.0])
    m = sj.mobility_sum(s)
    c1 = (m - 1.0) * s
    assert np.allclose(c1, 1.5, atol=2.0 / s**2)  # next term O(1/s²) after scaling
    c3 = (m - 1.0 - 1.5 / s) * s**3
    assert np.allclose(c3, -1.0, atol=10.0 / s)  # next term O(1/s)
    c4 = (m - sj.far_field_mobility_sum(s)) * s**4
    # c4 converges like 1/s^2 (measured: -3.7338 at s = 20, -3.7494 at 100); round-off in
    # m (1e-16) amplified by s^4 <= 1e8 stays below 1e-7, so the approach is monotone.
    assert c4[-1] == pytest.approx(-3.75, abs=0.002)
    assert abs(c4[2] + 3.75) < abs(c4[1] + 3.75) < abs(c4[0] + 3.75)


@pytest.mark.parametrize("s", S_GRID)
def test_convergence_in_number_of_terms(s):
    # Terms needed for 1e-10 (documented in the module): the sum truncated there must
    # agree with a sum of four times as many terms to 1e-10 relative, and the error
    # must fall when terms are added (the series converges geometrically).
    n = sj.terms_needed(s, rtol=1e-10)
    reference = sj.drag_factor(s, n_terms=4 * n)
    truncated = sj.drag_factor(s, n_terms=n)
    assert abs(truncated / reference - 1.0) < 1e-10
    coarse = sj.drag_factor(s, n_terms=max(1, n // 4))
    assert abs(coarse / reference - 1.0) > abs(truncated / reference - 1.0)


def test_terms_needed_table():
    # The table printed in the module docstring (rtol = 1e-10): terms grow like ξ^(-1/2).
    got = {s: sj.terms_needed(s, rtol=1e-10) for s in S_GRID}
    assert got[2.0001] > got[2.001] > got[2.01] > got[2.1] > got[10.0]
    xi_ratio = got[2.0001] / got[2.01]  # ξ ratio 100 → about 10 times the terms
    assert 7.0 < xi_ratio < 13.0


@pytest.mark.parametrize("bad", [2.0, 1.5, float("nan"), float("inf"), -3.0])
def test_bad_s_raises_naming_it(bad):
    with pytest.raises(ValueError, match="s must be"):
        sj.drag_factor(bad)
    with pytest.raises(ValueError, match="s must be"):
        sj.drag_factor(np.array([3.0, bad]))


@pytest.mark.parametrize("bad", [0, -3, 2.5])
def test_bad_n_terms(bad):
    with pytest.raises(ValueError, match="n_terms"):
        sj.drag_factor(3.0, n_terms=bad)
