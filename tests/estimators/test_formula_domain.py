"""Eqs. (3.1) and (3.2) never return 0 or ±inf as a measurement (issue 16, 4): times too
close to resolve a gap, or outside their domain, are a ValueError saying why; the
uncertainties check the same domain; property-based checks of positivity, homogeneity and
the exact inversion of the laws the formulas come from."""

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from sedtrack.estimators.formulas import (
    K_31,
    roughness_from_fall_times,
    roughness_uncertainty,
    separation_from_times,
    separation_uncertainty,
)

TIMES = st.floats(1e-6, 1e6)
ANY = st.floats(allow_nan=True, allow_infinity=True)


def test_nearly_equal_times_are_refused_not_returned_as_zero():
    # issue 16, 4: both returned 0.0, though the docstrings promise a positive value
    with pytest.raises(ValueError, match=r"ξ0 = exp\(.*\) is below the smallest positive"):
        separation_from_times(1.0, 1.0 + 1e-15, 0.05, 0.1)
    with pytest.raises(ValueError, match=r"δ0/a = exp\(.*\) is below the smallest positive"):
        roughness_from_fall_times(1.0, 1.0 + 1e-12)
    # a record whose t0 lies far before it (inversion_s = -1e6) looks the same
    with pytest.raises(ValueError, match="check t0"):
        separation_from_times(1e6 + 0.3, 1e6 + 0.5, 0.05, 0.1)


def test_uncertainties_check_the_domain_instead_of_dividing_by_zero():
    # issue 16, 4: equal times divided by zero
    with pytest.raises(ValueError, match="must exceed"):
        roughness_uncertainty(1.0, 1.0, 0.01, 0.01, 0.01)
    with pytest.raises(ValueError, match="must be <"):
        separation_uncertainty(1.0, 1.0, 0.05, 0.1, 0.01, 0.01, 0.01)
    with pytest.raises(ValueError, match="must be > 0"):
        separation_uncertainty(-1.0, 1.0, 0.05, 0.1, 0.01, 0.01, 0.01)
    with pytest.raises(ValueError, match="not a finite number"):
        roughness_uncertainty(1.0, 1.5, 1e308, 1e308, 0.0)


@settings(max_examples=300, deadline=None)
@given(ANY, ANY)
def test_31_is_positive_and_finite_or_refused(t_a, t_d):
    try:
        value = roughness_from_fall_times(t_a, t_d)
    except ValueError:
        return
    assert math.isfinite(value) and 2.2e-308 <= value < 1.0  # δ0 < a, a normal double


@settings(max_examples=300, deadline=None)
@given(ANY, ANY, st.floats(1e-12, 0.999), st.floats(1e-12, 0.999))
def test_32_is_positive_finite_and_below_xi1_or_refused(t1, t2, xi1, xi2):
    try:
        value = separation_from_times(t1, t2, xi1, xi2)
    except ValueError:
        return
    assert math.isfinite(value) and 2.2e-308 <= value < xi1


@settings(max_examples=200, deadline=None)
@given(TIMES, st.floats(1.01, 1.0 + K_31 - 1e-3), st.floats(1e-3, 1e3))
def test_31_depends_on_the_ratio_of_the_times_only(t_a, ratio, scale):
    # δ0/a = exp(1 − (1 + ln 2)/(t_d/t_a − 1)): times in any unit give the same gap
    # (rel 1e-9: the exponent, up to ~1.7e3, carries the rounding of the two products)
    one = roughness_from_fall_times(t_a, ratio * t_a)
    two = roughness_from_fall_times(scale * t_a, scale * ratio * t_a)
    assert two == pytest.approx(one, rel=1e-9)
    assert roughness_from_fall_times(t_a, ratio * t_a * (1 + 1e-6)) >= one  # monotone in t_d


@settings(max_examples=200, deadline=None)
@given(st.floats(-25.0, -0.1), st.floats(1e-3, 1e3), st.floats(0.01, 0.9), st.floats(1.1, 50.0))
def test_32_inverts_the_near_contact_law_exactly(log_xi0, rate, xi1, factor):
    # ln ξ = ln ξ0 + c t: the crossing times of ξ1 < ξ2 give ξ0 back (rel 1e-9: ln ξ0 is
    # recovered from times that carry relative rounding 1e-16, amplified by t/(t2 − t1))
    xi2 = min(xi1 * factor, 0.99)
    assume(xi2 > xi1 * 1.01 and log_xi0 < math.log(xi1) - 1e-3)
    t1, t2 = ((math.log(x) - log_xi0) / rate for x in (xi1, xi2))
    assert separation_from_times(t1, t2, xi1, xi2) == pytest.approx(math.exp(log_xi0), rel=1e-9)
    noise, t0 = separation_uncertainty(t1, t2, xi1, xi2, 1e-3, 1e-3, 1e-3)
    assert math.isfinite(noise) and math.isfinite(t0) and noise > 0 and t0 > 0
