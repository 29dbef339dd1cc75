"""Ranges mean it (issue 16, 6): λ only where the hydrodynamics is validated; L and M as
λ²γ → 1 computed without cancellation, or refused saying why."""

from fractions import Fraction

import pytest

from sedtrack.model.contact.params import LAM_RANGE, RangeError
from sedtrack.model.hydrodynamics import mobility_functions, relative_mobility
from sedtrack.model.hydrodynamics.relative import COMBINE_RTOL

S = (2.0 + 1e-8, 2.01, 3.0)


@pytest.mark.parametrize("lam", [1e-300, 1e-3, 0.0099, 101.0, 1e300])
def test_a_size_ratio_outside_the_validated_range_is_refused(lam):
    # issue 16, 6: λ = 1e-300 was accepted, then overflowed
    with pytest.raises(RangeError, match=r"lam = .* outside the allowed range \[0.01, 100\]"):
        relative_mobility(lam, 0.0, 2.5)


@pytest.mark.parametrize("lam", [0.1, 10.0])
def test_the_validated_range_holds_the_paper_s_ratios(lam):
    assert LAM_RANGE[0] <= lam <= LAM_RANGE[1]
    big_l, big_m = relative_mobility(lam, 0.0, 2.5)
    assert 0 < big_l < 1 and 0 < big_m < 1


@pytest.mark.parametrize("s", S)
@pytest.mark.parametrize("gamma", [0.5, 1 - 1e-9, 1 - 1e-15])
def test_equal_spheres_do_not_depend_on_gamma_however_near_one(s, gamma):
    # At λ = 1, x11a = x22a and (2.13) reduces to L = x11a − x12a for every γ < 1 (the same
    # for M): an identity, so L(γ) must equal L(0) exactly.  Issue 16, 6: at s = 2 + 1e-8
    # L was 0 at γ = 1 − 1e-9 (exact 2e-8) and M = −4.78 at γ = 1 − 1e-15.
    assert relative_mobility(1.0, gamma, s) == pytest.approx(
        relative_mobility(1.0, 0.0, s), rel=1e-15
    )


def exact_combination(lam, gamma, f11, f12, f22):
    """(2.13)'s form in exact rational arithmetic from the same function values: the
    reference for the rounding of the double-precision evaluation."""
    lam, gamma = Fraction(lam), Fraction(gamma)
    f11, f12, f22 = (Fraction(float(v)) for v in (f11, f12, f22))
    num = f11 - 2 * (1 - lam**3 * gamma) / (1 + lam) * f12 - lam**2 * gamma * f22
    return float(num / (1 - lam**2 * gamma))


#: A near-symmetric pair: its two spheres' responses differ by ~1e-6 of themselves.
NEAR_ONE = 1.000001


@pytest.mark.slow
@pytest.mark.parametrize("lam", [2.0, NEAR_ONE])
@pytest.mark.parametrize("closeness", [1e-3, 1e-9, 1e-14])
def test_near_equal_settling_is_exact_to_rounding_or_refused(lam, closeness):
    # γ = (1 − closeness)/λ²: accepted results agree with the exact evaluation of the same
    # formula to COMBINE_RTOL; the rest are refused naming the lost precision
    gamma = (1 - closeness) / lam**2
    f = mobility_functions(lam, S)
    try:
        big_l, big_m = relative_mobility(lam, gamma, S)
    except ValueError as err:
        assert "cannot be computed" in str(err) and "equal speeds" in str(err)
        assert lam == NEAR_ONE  # only a near-symmetric pair loses it (near contact)
        return
    for got, (f11, f12, f22) in (
        (big_l, (f.x11a, f.x12a, f.x22a)),
        (big_m, (f.y11a, f.y12a, f.y22a)),
    ):
        for k in range(len(S)):
            want = exact_combination(lam, gamma, f11[k], f12[k], f22[k])
            assert got[k] == pytest.approx(want, rel=COMBINE_RTOL)


@pytest.mark.slow
def test_a_near_symmetric_pair_at_near_equal_speeds_is_refused():
    # λ = 1 + 1e-6, λ²γ = 1 − 1e-15 at s = 2 + 1e-8: the spheres' responses differ by 2.5e-14
    # of O(1) terms, lost in rounding, then divided by 1e-15 (the old code returned 24.9)
    with pytest.raises(ValueError, match="L cannot be computed to 1e-06"):
        relative_mobility(NEAR_ONE, (1 - 1e-15) / NEAR_ONE**2, 2.0 + 1e-8)
