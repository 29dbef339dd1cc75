"""Eqs. (3.1) and (3.2): domains, exactness on their own laws, leading-order bias."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sedtrack.estimators import falls, formulas
from sedtrack.estimators.formulas import (
    K_31,
    lubrication_bias,
    roughness_from_fall_times,
    separation_from_times,
)

EPS = st.floats(1e-7, 0.5)
SCALE = st.floats(1e-3, 1e3)  # a/U0 in seconds


@given(EPS, SCALE)
def test_31_exact_on_its_leading_order_law(eps, scale):
    # The leading-order times U0 t/a = ln(c/ε) + c (c = 1, 2) that (3.1) is derived
    # from: it must return ε to round-off (1e-9 relative: the exponent ~ ln ε comes
    # from a difference of O(10) numbers, each with 1e-16 relative error, times ~20).
    t_a = scale * (math.log(1.0 / eps) + 1.0)
    t_d = scale * (math.log(2.0 / eps) + 2.0)
    assert roughness_from_fall_times(t_a, t_d) == pytest.approx(eps, rel=1e-9)


@given(EPS)
def test_31_on_exact_lubrication_falls_is_in_domain_and_low(eps):
    t_a, t_d = formulas.lubrication_fall_times(eps)
    assert t_a < t_d < (1 + K_31) * t_a
    assert -1.0 < lubrication_bias(eps) < 0.0


def test_31_leading_order_bias_values():
    # The error of (3.1) on exact lubrication falls equals the first-order expansion of
    # ln(ε̂/ε) = −ln(1 + ε) − η(ln(1 + 1/ε) + 1), η = (1 + ln 2)/D − 1 with
    # D = 1 + ln((2 + ε)/(1 + ε)), derived independently here; the issue's "about −3.3%
    # at 1e-3" is −0.333 % (its −2.6 % at 1e-2 is −2.61 %).
    for eps in (1e-4, 1e-3, 1e-2, 0.1):
        d = 1.0 + math.log((2.0 + eps) / (1.0 + eps))
        eta = K_31 / d - 1.0
        log_err = -math.log1p(eps) - eta * (math.log1p(1.0 / eps) + 1.0)
        assert lubrication_bias(eps) == pytest.approx(math.expm1(log_err), rel=1e-10)
    assert lubrication_bias(1e-3) == pytest.approx(-3.33e-3, abs=1e-5)
    assert lubrication_bias(1e-2) == pytest.approx(-2.61e-2, abs=1e-4)


def test_31_bias_through_the_tabulated_law():
    # Independent route: times from the numerically tabulated lubrication law
    # (falls.plane_lubrication, accurate to 1e-10 in T) give the same bias to 1e-8.
    law = falls.plane_lubrication()
    for eps in (1e-4, 3e-3, 3e-2):
        t_a, t_d = law.elapsed(eps, np.array([1.0 + eps, 2.0 + eps]))
        est = roughness_from_fall_times(t_a, t_d) / eps - 1.0
        assert est == pytest.approx(lubrication_bias(eps), abs=1e-8)


@pytest.mark.parametrize(
    ("t_a", "t_d", "match"),
    [
        (1.0, 1.0, "must exceed t_a"),
        (2.0, 1.0, "must exceed t_a"),
        (1.0, 2.0 + math.log(2.0), "must be <"),
        (1.0, 3.0, "must be <"),
        (0.0, 1.0, "t_a"),
        (-1.0, 1.0, "t_a"),
        (float("nan"), 1.0, "t_a"),
        (1.0, float("inf"), "t_d"),
    ],
)
def test_31_refuses_outside_its_domain(t_a, t_d, match):
    with pytest.raises(ValueError, match=match):
        roughness_from_fall_times(t_a, t_d)


@settings(max_examples=300)
@given(
    st.floats(1e-6, 0.9),  # ξ0 / ξ1
    st.floats(1e-4, 0.5),  # ξ1
    st.floats(1.05, 20.0),  # ξ2 / ξ1
    st.floats(1e-3, 1e3),  # c (1/s)
)
def test_32_exact_on_log_linear_falls(r0, xi1, r2, c):
    # ln ξ = ln ξ0 + c t: (3.2) recovers ξ0 to round-off for any valid levels.
    xi2 = min(xi1 * r2, 0.999)
    if xi2 <= xi1 * 1.01:
        return
    xi0 = xi1 * r0
    t1, t2 = math.log(xi1 / xi0) / c, math.log(xi2 / xi0) / c
    assert separation_from_times(t1, t2, xi1, xi2) == pytest.approx(xi0, rel=1e-8)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((2.0, 1.0, 0.05, 0.1), "t1"),
        ((1.0, 1.0, 0.05, 0.1), "t1"),
        ((1.0, 2.0, 0.1, 0.05), "xi1 < xi2"),
        ((1.0, 2.0, 0.1, 0.1), "xi1 < xi2"),
        ((1.0, 2.0, 0.5, 1.0), "xi2"),
        ((1.0, 2.0, 0.05, 1.5), "xi2"),
        ((float("nan"), 2.0, 0.05, 0.1), "t1"),
        ((1.0, 2.0, float("nan"), 0.1), "xi1"),
        ((0.0, 2.0, 0.05, 0.1), "t1"),
    ],
)
def test_32_refuses_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        separation_from_times(*args)


def test_32_guard_on_computed_xi0():
    # With 0 < t1 < t2 and ξ1 < ξ2 the extrapolation ln ξ0 = ln ξ1 − c·t1 is below ln ξ1
    # in exact arithmetic; the guard catches the rounding case where c·t1 vanishes.
    with pytest.raises(ValueError, match="not below xi1"):
        separation_from_times(1e-300, 2.0, 0.05, 0.1)


@given(EPS.filter(lambda e: e < 0.3), st.floats(0.0, 0.2), st.floats(0.0, 0.2))
def test_31_uncertainty_matches_finite_differences(eps, s_a, s_d):
    t_a, t_d = formulas.lubrication_fall_times(eps)
    noise, t0 = formulas.roughness_uncertainty(t_a, t_d, s_a, s_d, 0.05)
    h = 1e-6

    def ln31(a, d):
        return math.log(roughness_from_fall_times(a, d))

    da = (ln31(t_a + h, t_d) - ln31(t_a - h, t_d)) / (2 * h)
    dd = (ln31(t_a, t_d + h) - ln31(t_a, t_d - h)) / (2 * h)
    ds = (ln31(t_a - h, t_d - h) - ln31(t_a + h, t_d + h)) / (2 * h)
    assert noise == pytest.approx(math.hypot(da * s_a, dd * s_d), rel=1e-5, abs=1e-12)
    assert t0 == pytest.approx(abs(ds) * 0.05, rel=1e-5)


def test_32_uncertainty_matches_finite_differences():
    t1, t2, x1, x2 = 3.0, 5.0, 0.05, 0.1
    noise, t0 = formulas.separation_uncertainty(t1, t2, x1, x2, 0.01, 0.02, 0.03)
    h = 1e-6

    def ln32(a, b):
        return math.log(separation_from_times(a, b, x1, x2))

    d1 = (ln32(t1 + h, t2) - ln32(t1 - h, t2)) / (2 * h)
    d2 = (ln32(t1, t2 + h) - ln32(t1, t2 - h)) / (2 * h)
    ds = (ln32(t1 - h, t2 - h) - ln32(t1 + h, t2 + h)) / (2 * h)
    assert noise == pytest.approx(math.hypot(d1 * 0.01, d2 * 0.02), rel=1e-6)
    assert t0 == pytest.approx(abs(ds) * 0.03, rel=1e-6)
