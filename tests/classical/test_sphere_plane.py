"""A sphere near a plane wall: Brenner (1961), Cox & Brenner (1967), Goldman, Cox & Brenner
(1967) and the reflection expansions."""

import math

import numpy as np
import pytest

from sedtrack.model import sphere_plane as sp
from sedtrack.model.bispherical_axisymmetric import bispherical_sums


@pytest.mark.parametrize("gap", [1e-4, 1e-2, 0.5, 5.0])
def test_brenner_series_converges(gap):
    # Truncating after the terms the adaptive sum used for 1e-10 agrees with four times
    # as many terms to 1e-10; fewer terms are measurably worse.
    alpha = sp.alpha_from_gap(gap)
    n = bispherical_sums(alpha, rtol=1e-10)[-1]
    ref = sp.normal_drag_factor(gap, n_terms=4 * n)
    assert abs(sp.normal_drag_factor(gap, n_terms=n) / ref - 1.0) < 1e-10
    assert abs(sp.normal_drag_factor(gap, n_terms=max(1, n // 4)) / ref - 1.0) > 1e-10
    assert sp.normal_drag_factor(gap) == pytest.approx(ref, rel=1e-13)


def test_brenner_leading_lubrication_limit():
    # f·δ/a → 1 (Reynolds squeeze film), with the relative correction O(δ ln δ).
    for gap in [1e-3, 1e-5, 1e-7]:
        bound = 3 * gap * math.log(1 / gap)
        assert sp.normal_drag_factor(gap) * gap == pytest.approx(1.0, abs=bound)


def test_brenner_next_order_lubrication_terms():
    # f − a/δ − (1/5) ln(a/δ) tends to Cox & Brenner's (1967) constant 0.971.  Extracted
    # from the exact series: 0.97514 (1e-2), 0.97178 (1e-3), 0.97134 (1e-4), 0.97129
    # (1e-5), 0.97128 (1e-6).  The published constant has three decimals, so 5e-4.
    gaps = np.array([1e-2, 1e-3, 1e-4, 1e-5, 1e-6])
    rest = sp.normal_drag_factor(gaps) - sp.normal_lubrication(gaps, order=1)
    assert rest[-1] == pytest.approx(sp.LUBRICATION_CONSTANT, abs=5e-4)
    # The error of the full small-gap form is O(δ ln δ): it falls by about 10 per decade.
    err = np.abs(sp.normal_drag_factor(gaps) - sp.normal_lubrication(gaps, order=2))
    err_vs_limit = np.abs(rest - rest[-1])[:-1]
    assert np.all(np.diff(err_vs_limit) < 0)
    ratios = err_vs_limit[:-1] / err_vs_limit[1:]
    assert np.all((ratios > 5) & (ratios < 15))
    assert err[0] < 5e-3 and err[2] < 5e-4


def test_brenner_far_field_agrees_with_reflections():
    # 1/f − (1 − 9/8 x + x³/2) = O(x⁴), x = a/l: the residual scaled by l⁴ stays bounded
    # and settles (measured −0.5265 at l = 5, −0.5285 at 100, −0.5275 at 1000).
    heights = np.array([5.0, 10.0, 30.0, 100.0, 1000.0])
    m = sp.normal_mobility(sp.gap_from_height(heights))
    c4 = (m - sp.normal_far_field_mobility(heights)) * heights**4
    assert np.all(np.abs(c4 + 0.53) < 0.01)
    # First and third order coefficients individually.
    x = 1.0 / heights[-1]
    assert (1.0 - m[-1]) / x == pytest.approx(9.0 / 8.0, abs=2 * x)
    assert (m[-1] - 1.0 + 9.0 / 8.0 * x) / x**3 == pytest.approx(0.5, abs=2 * x)


def test_brenner_monotone_and_bounded():
    gaps = np.geomspace(1e-5, 1e3, 50)
    f = sp.normal_drag_factor(gaps)
    assert np.all(np.diff(f) < 0) and np.all(f > 1.0)
    assert np.all(f < 1.0 / gaps + 0.2 * np.log(1.0 + 1.0 / gaps) + 1.0)


def test_height_gap_conversions_are_inverse():
    h = np.array([1.0001, 1.5, 3.0, 100.0])
    assert np.allclose(sp.height_from_gap(sp.gap_from_height(h)), h, rtol=1e-15)
    assert sp.alpha_from_gap(1e-12) == pytest.approx(math.sqrt(2e-12), rel=1e-6)
    assert sp.alpha_from_gap(2.0) == pytest.approx(math.acosh(3.0), rel=1e-15)


def test_gcb_reciprocity():
    # Lorentz reciprocity: the force from rotation and the torque from translation are the
    # same dimensional coefficient, 6πμa²·c_F = 8πμa²·c_T.  Exact for the log terms; the
    # published four-decimal constants (±5e-5 each) allow 6·5e-5 + 8·5e-5 = 7e-4.
    gaps = np.geomspace(1e-8, 1e-2, 7)
    r = sp.near_wall_resistance(gaps)
    assert np.allclose(6 * r.c_F, 8 * r.c_T, atol=7e-4, rtol=0)


def test_gcb_resistance_positive_definite():
    for gap in np.geomspace(1e-10, 1e-2, 9):
        r = sp.near_wall_resistance(float(gap))
        matrix = np.array([[6 * r.f_t, -6 * r.c_F], [-8 * r.c_T, 8 * r.t_r]])
        sym = 0.5 * (matrix + matrix.T)
        assert np.all(np.linalg.eigvalsh(sym) > 0)


def test_gcb_mobility_inverts_resistance():
    gap = 1e-3
    r = sp.near_wall_resistance(gap)
    mob = sp.near_wall_mobility(gap)
    # Torque-free translation: force balance and zero torque hold with the mobility.
    u = mob.translation  # per unit F/(6πμa)
    omega = (6.0 / 4.0) * mob.coupling  # rolling-sense Ω·a per unit F/(6πμa)
    assert r.f_t * u - r.c_F * omega == pytest.approx(1.0, rel=1e-14)
    assert -r.c_T * u + r.t_r * omega == pytest.approx(0.0, abs=1e-14)
    # Force-free rotation.
    w = mob.rotation
    u_r = r.c_F * w / r.f_t
    assert r.t_r * w - r.c_T * u_r == pytest.approx(1.0, rel=1e-14)


def test_gcb_free_sphere_rolls_at_a_quarter():
    # Torque-free translation near contact: Ωa/U = c_T/t_r → (1/10)/(2/5) = 1/4 as the
    # logarithms dominate; the approach is monotone in ln(1/δ).
    gaps = np.array([1e-2, 1e-6, 1e-20, 1e-100])
    mob = sp.near_wall_mobility(gaps)
    ratio = (6.0 / 4.0) * mob.coupling / mob.translation
    assert np.all(np.diff(ratio) > 0) and ratio[-1] == pytest.approx(0.25, abs=5e-3)


def test_far_field_forms_tend_to_one():
    heights = np.array([2.0, 10.0, 1e4])
    for f in (
        sp.normal_far_field_mobility,
        sp.parallel_far_field_mobility,
        sp.rotation_far_field_mobility,
    ):
        m = f(heights)
        assert np.all(np.diff(m) > 0) and m[-1] == pytest.approx(1.0, abs=2e-4)
    # Parallel wall effect is weaker than normal (9/16 against 9/8 at first order).
    assert sp.parallel_far_field_mobility(10.0) > sp.normal_far_field_mobility(10.0)


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf")])
def test_bad_gap_raises_naming_it(bad):
    for func in (sp.normal_drag_factor, sp.normal_lubrication, sp.near_wall_resistance):
        with pytest.raises(ValueError, match="gap must be"):
            func(bad)


@pytest.mark.parametrize("bad", [1.0, 0.5, float("nan")])
def test_bad_height_raises_naming_it(bad):
    for func in (sp.normal_far_field_mobility, sp.gap_from_height):
        with pytest.raises(ValueError, match="height must be"):
            func(bad)
