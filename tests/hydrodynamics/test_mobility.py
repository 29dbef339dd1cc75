"""Validation of the two-sphere mobility functions against independent results.

Oracles: exact bispherical solutions for equal spheres (Stimson & Jeffery 1926 for
motion together, Brenner/Maude 1961 for approach, both in ``model``), Brenner's (1961)
sphere–plane series and the Goldman–Cox–Brenner near-wall forms for the λ → ∞ limit,
the closed-form contact values of X^C (Jeffrey & Onishi 1984), far-field reflection
results (Rotne–Prager level), exchange and reciprocity identities, and positive
definiteness.  Tolerances are the measured accuracy of the default 450-term series
(reports/accuracy/hydrodynamics.md) with a stated margin, or the order of the neglected
terms where an asymptotic form is the oracle.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import zeta

from sedtrack.model import approaching_spheres, sphere_plane, stimson_jeffery
from sedtrack.model.hydrodynamics import MOBILITY_NAMES, mobility_functions
from sedtrack.model.hydrodynamics.mobility import pair_mobility_blocks
from sedtrack.model.hydrodynamics.resistance import near_contact_forms, resistance_functions
from sedtrack.model.hydrodynamics.series import MATCH_WINDOW
from sedtrack.model.hydrodynamics.transverse import transverse_table
from sedtrack.model.hydrodynamics.twin_multipole import DEFAULT_TERMS

LAMS = (0.1, 1.0, 10.0)


# ---------------------------------------------------------------- equal spheres, exact
def test_stimson_jeffery_moving_together():
    """x11a + x12a = 1/λ_SJ (λ = 1): issue bound 1e-5 on [2.01, 10], 1e-4 below.

    Measured: ≤ 4.3e-9 for s ≥ 2.01 and ≤ 2.0e-8 down to 2.0001 (the matched
    near-contact expansion; the plain truncated series gave 2e-8 and 1.1e-7); the test
    also asserts the tighter bounds 1e-8 and 5e-8 (a factor ~2.5 above the measurement).
    """
    far = np.concatenate([np.geomspace(0.01, 0.1, 8) + 2.0, np.linspace(2.2, 10.0, 9)])
    near = 2.0 + np.geomspace(1e-4, 1e-2, 9)
    for s, issue_tol, tight_tol in ((far, 1e-5, 1e-8), (near, 1e-4, 5e-8)):
        m = mobility_functions(1.0, s)
        err = np.abs((m.x11a + m.x12a) * stimson_jeffery.drag_factor(s) - 1.0)
        assert err.max() <= issue_tol
        assert err.max() <= tight_tol, err.max()


def test_equal_spheres_approaching_give_L():
    """x11a − x12a = 1/λ_A (Brenner/Maude approach solution), the L of (2.13) at λ = 1.

    Measured 1.1e-11 relative (matched near-contact expansion; the plain truncated
    series gave 4.8e-10): tolerance 3e-11.  Far from contact the agreement is at
    round-off (measured 9e-16, asserted 1e-11 for s ≥ 2.5).
    """
    xi = np.concatenate([np.geomspace(1e-4, 0.5, 15), [1.0, 3.0, 8.0]])
    m = mobility_functions(1.0, 2.0 + xi)
    err = np.abs((m.x11a - m.x12a) / approaching_spheres.relative_mobility(xi) - 1.0)
    assert err.max() <= 3e-11
    assert err[xi >= 0.5].max() <= 1e-11


@pytest.mark.parametrize("lam", LAMS)
def test_rotation_about_line_of_centres_at_contact(lam):
    """X^C at contact: X11C = λ³/(1+λ)³ ζ(3, λ/(1+λ)), X12C = −8λ³ζ(3)/(1+λ)⁶ (J&O 1984).

    The X^C series here is derived independently (module docstring of twin_multipole).
    Tolerance: the measured truncation error at contact (x = 1, the slowest point), an
    absolute error of 4e-7 at λ = 1 and 2e-4 at λ = 0.1, 10 in both functions (the
    error is that of the summed remainder, so absolute), with a margin of 2.5.
    """
    forms = near_contact_forms(lam)
    x11 = lam**3 / (1 + lam) ** 3 * zeta(3, lam / (1 + lam))
    x12 = -8 * lam**3 * zeta(3) / (1 + lam) ** 6
    tol = 1e-6 if lam == 1.0 else 5e-4
    assert abs(forms["X11C"].constant - x11) <= tol
    assert abs(forms["X12C"].pref * forms["X12C"].constant - x12) <= tol


# ---------------------------------------------------------------- sphere–plane limit
WALL_LAMS = (12.5, 25.0, 50.0)


def _richardson(values: dict[float, np.ndarray]) -> np.ndarray:
    """λ → ∞ limit from λ = 12.5, 25, 50 (each doubling), the error a series in 1/λ.

    Larger λ would cut the 1/λ³ remainder but the series at contact converges slowly
    there (the Y^C constant moves by 1e-2 between 300 and 600 terms at λ = 100).
    """
    a, b, c = (values[lam] for lam in WALL_LAMS)
    return (8 * c - 6 * b + a) / 3


def _single_sphere(lam: float, gap: np.ndarray):
    """Resistances of sphere 1 with sphere 2 held fixed, at clearance δ/a1 = ``gap``."""
    return resistance_functions(lam, 2.0 + 2.0 * gap / (1.0 + lam))


@pytest.mark.slow
def test_sphere_plane_normal_limit_brenner():
    """X11A(λ → ∞) = Brenner's (1961) wall factor at the same δ/a1.

    The difference at finite λ is first order in 1/λ (−0.039, −0.020, −0.010 at λ = 50,
    100, 200: the curvature of sphere 2); second-order Richardson in 1/λ from λ = 12.5,
    25, 50 leaves 2.3e-4 (the 1/λ³ term), so the tolerance 5e-4 tests the limit, not the
    raw values (which are off by more than 5e-3).
    """
    gap = np.array([1e-4, 1e-3, 1e-2, 0.1, 1.0, 3.0])
    lim = _richardson({lam: _single_sphere(lam, gap).X11A for lam in WALL_LAMS})
    assert np.max(np.abs(lim / sphere_plane.normal_drag_factor(gap) - 1)) <= 5e-4
    raw = _single_sphere(100.0, gap).X11A / sphere_plane.normal_drag_factor(gap) - 1
    assert np.all(np.abs(raw) > 5e-3)  # the extrapolation is doing the work


def _torque_free_translation(r):
    """U/(F/6πμa1) of sphere 1, torque-free, sphere 2 fixed: 8 Y11C/(8 Y11A Y11C − (4/3) Y11B²)."""
    return 48 * r.Y11C / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)


def _force_free_rotation(r):
    """Ω/(L/8πμa1³) of sphere 1, force-free, sphere 2 fixed."""
    return 48 * r.Y11A / (48 * r.Y11A * r.Y11C - 16 * r.Y11B**2)


def test_sphere_plane_parallel_limits():
    """y-functions in the wall limit: the only independent check of Y^A, Y^B, Y^C.

    Near the wall (δ/a = 1e-4, 1e-3) against Goldman–Cox–Brenner (error O(δ ln δ)):
    tolerance 1e-3 for translation (measured 3.3e-4) and 1e-2 for rotation (measured
    4.0e-3: the Y^C series converges slowest at large λ near contact).  Far from the
    wall (δ/a = 3) against the reflection expansions, whose first neglected orders are
    (a/l)⁶ ≈ 2.4e-4 (translation, measured 1.1e-3 with its coefficient) and (a/l)⁵ ≈ 1e-3
    (rotation, measured 4e-6): tolerances 2e-3 and 1e-3.
    """
    near = np.array([1e-4, 1e-3])
    res = {lam: _single_sphere(lam, near) for lam in WALL_LAMS}
    wall = sphere_plane.near_wall_mobility(near)
    tr = _richardson({k: _torque_free_translation(v) for k, v in res.items()})
    rot = _richardson({k: _force_free_rotation(v) for k, v in res.items()})
    assert np.max(np.abs(tr / wall.translation - 1)) <= 1e-3
    assert np.max(np.abs(rot / wall.rotation - 1)) <= 1e-2
    far = np.array([3.0])
    res = {lam: _single_sphere(lam, far) for lam in WALL_LAMS}
    tr = _richardson({k: _torque_free_translation(v) for k, v in res.items()})
    rot = _richardson({k: _force_free_rotation(v) for k, v in res.items()})
    assert abs(tr[0] / sphere_plane.parallel_far_field_mobility(4.0) - 1) <= 2e-3
    assert abs(rot[0] / sphere_plane.rotation_far_field_mobility(4.0) - 1) <= 1e-3


# ---------------------------------------------------------------- far field
@pytest.mark.parametrize("lam", (0.1, 0.5, 1.0, 3.0, 10.0))
def test_far_field_leading_terms_and_signs(lam):
    """Leading far-field terms (issue list) and the next Rotne–Prager terms of x12a, y12a.

    Each check takes the residual after the known terms at s and 2s and asserts it
    falls at least as fast as the first neglected order (ratio ≤ 2^−p·1.3), and that the
    leading term has the right sign and size (relative error at s = 40 below 1e-2).
    """
    p = 1 + lam
    s = np.array([40.0, 80.0])
    f = mobility_functions(lam, s)
    checks = [  # value, known terms, first neglected power of 1/s
        (f.x12a, 3 / (2 * s) - 2 * (1 + lam**2) / (p**2 * s**3), 5),
        (f.y12a, 3 / (4 * s) + (1 + lam**2) / (p**2 * s**3), 5),
        (f.x12c, 1 / s**3, 5),
        (f.y12c, -1 / (2 * s**3), 5),
        (f.y12b, -1 / (2 * s**2), 4),
        (f.y21b, 1 / (2 * s**2), 4),
        (1 - f.x11a, 60 * lam**3 / (p**4 * s**4), 6),
    ]
    if lam >= 0.5:  # below, 1 − y11a ~ 1e-13 at s = 40: round-off, and an s⁻⁸ λ³ term
        checks.append((1 - f.y11a, 68 * lam**5 / (p**6 * s**6), 8))
    for value, known, order in checks:
        assert np.all(np.sign(value) == np.sign(known))
        assert abs(value[0] / known[0] - 1) < 1e-2
        resid = np.abs(value - known)
        floor = 1e-15 * np.abs(value) + 1e-300
        if resid[0] > 1e3 * floor[0]:
            assert resid[1] / resid[0] <= 1.3 * 2.0**-order


# ---------------------------------------------------------------- identities
@pytest.mark.slow
@pytest.mark.parametrize("lam", (0.01, 0.1, 0.5, 10.0, 100.0))
def test_exchange_relations(lam):
    """22/21 functions from λ agree with 11/12 ones from an independent run at 1/λ.

    x22a(λ) = x11a(1/λ), y22b(λ) = −y11b(1/λ), y21b(λ) = −y12b(1/λ), …; the 12-functions
    are symmetric.  Both runs are separate evaluations (recurrences; exact transverse
    solutions with the spheres' roles swapped): round-off tolerance, 1e-9 relative where
    the series is summed or the exact transverse solution is tabulated (measured ≤ 2e-13
    at 0.1 ≤ λ ≤ 10, Y bound 1e-10 absolute; at λ = 0.01, 100 the table's exact solves
    run at the MAX_TERMS cap, ~3e-10 of the largest resistance, measured 1.8e-10 absolute
    in y22b (a 2.5e-6 function made by the 4×4 inversion of O(1) entries): bound 5e-10).
    Two regions extrapolate and amplify round-off.  (1) X functions below ξ = 22.5/K for
    0.1 ≤ λ ≤ 10: the matched near-contact expansion (coefficients' round-off ≤ 4e-16
    relative between the runs, extrapolation gain Σ|pinv row| ≈ 1.2e6 at ξ → 0), measured
    ≤ 1e-10 absolute, bound 1e-9.  (2) Y functions below ξ_lo: the near-contact form fitted
    on [ξ_lo, 4ξ_lo] to the table (table noise ~1e-12 times the fit's extrapolation gain,
    ~1e3 at ξ_lo/100), measured ≤ 2.8e-10 absolute for 0.1 ≤ λ ≤ 10, bound 5e-9; at
    λ = 0.01, 100 the fit window reaches ξ/ε = 0.07 (ε the smaller radius), the form's own
    truncation dominates and the two runs differ by up to 7.2e-8 (y12a at λ = 100, a
    0.5 function): bound 2e-7 there, the documented accuracy of those λ.
    """
    s = 2.0 + np.geomspace(1e-5, 10.0, 12)
    x_near = s - 2.0 < MATCH_WINDOW[0] / DEFAULT_TERMS
    y_near = s - 2.0 < transverse_table(lam).xi_lo
    a, b = mobility_functions(lam, s), mobility_functions(1.0 / lam, s)
    pairs = [
        ("x22a", "x11a", 1),
        ("y22a", "y11a", 1),
        ("x22c", "x11c", 1),
        ("y22c", "y11c", 1),
        ("y22b", "y11b", -1),
        ("y21b", "y12b", -1),
        ("x12a", "x12a", 1),
        ("y12a", "y12a", 1),
        ("x12c", "x12c", 1),
        ("y12c", "y12c", 1),
    ]
    for mine, theirs, sign in pairs:
        va, vb = getattr(a, mine), sign * getattr(b, theirs)
        y = mine.startswith("y")
        moderate = 0.1 <= lam <= 10
        near, atol = (y_near, 5e-9 if moderate else 2e-7) if y else (x_near, 1e-9)
        far_atol = (1e-10 if moderate else 5e-10) if y else 1e-12
        assert np.allclose(va[~near], vb[~near], rtol=1e-9, atol=far_atol), mine
        assert np.allclose(va[near], vb[near], rtol=1e-9, atol=atol), mine
    assert np.allclose(a.y21c, a.y12c, rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("lam", (0.01, 0.1, 1.0, 10.0, 100.0))
def test_touching_identity(lam):
    """x11a = 2 x12a/(1+λ) = x22a/λ as ξ → 0 (the pair moves as one body).

    The deviation is the relative-motion mobility, O(ξ/(g1 x11a)), largest for λ = 100
    (≈ ξλ²·const: 5e-6 at ξ = 1e-9): tolerance 1e-5 at ξ = 1e-9, and the deviation
    must fall at least fivefold from ξ = 1e-5 to 1e-6 (it is linear in ξ).
    """
    m = mobility_functions(lam, 2.0 + np.array([1e-9, 1e-6, 1e-5]))
    for dev in (
        np.abs(m.x11a - 2 * m.x12a / (1 + lam)) / m.x11a,
        np.abs(m.x11a - m.x22a / lam) / m.x11a,
    ):
        assert dev[0] <= 1e-5
        assert dev[1] <= 0.2 * dev[2] + 1e-15


@pytest.mark.parametrize("lam", (0.01, 0.1, 1.0, 10.0, 100.0))
def test_pair_mobility_positive_definite(lam):
    """Every block of the pair mobility matrix is positive definite for all s > 2.

    Symmetry of the blocks as assembled from (2.2)–(2.5) is the reciprocity check
    (y12b appears in both Ω1(F2) and U2(L1)); eigenvalues must be > 0, from far field
    down to ξ = 1e-8, where the smallest one is the O(ξ) relative-motion mode.
    """
    s = 2.0 + np.concatenate([np.geomspace(1e-8, 1e-1, 15), [0.5, 2.0, 10.0, 100.0]])
    f = mobility_functions(lam, s)
    for i in range(s.size):
        fi = type(f)(**{k: np.asarray(getattr(f, k))[i] for k in MOBILITY_NAMES})
        for block in pair_mobility_blocks(lam, fi):
            assert np.allclose(block, block.T, rtol=0, atol=1e-12 * np.abs(block).max())
            assert np.linalg.eigvalsh(block).min() > 0, (s[i], block)


# ---------------------------------------------------------------- method consistency
@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_remainder_coefficients_decay(lam):
    """The subtracted amplitudes match the series: remainders fall faster than m⁻².

    If an amplitude h_i were wrong, r_m would tend to a constant (h1), ~1/m (h2) or
    ~1/m² (h3); the measured decay is ~m⁻³.  Test: max |r_m| m² over the last quarter
    of the terms is below half its value over the second quarter.
    """
    from sedtrack.model.hydrodynamics.lubrication import amplitudes
    from sedtrack.model.hydrodynamics.resistance import _table
    from sedtrack.model.hydrodynamics.series import remainder_coefficients
    from sedtrack.model.hydrodynamics.twin_multipole import twin_multipole_coefficients

    coeffs = twin_multipole_coefficients(lam)
    k = coeffs.terms
    m = np.arange(k + 1)
    assert amplitudes(lam).xa[0] == pytest.approx(2 * lam**2 / (1 + lam) ** 3)
    for name, (_, family, at_inv, parity, amps) in _table(lam).items():
        fam = getattr(coeffs, family)
        r = np.abs(remainder_coefficients(fam.inv if at_inv else fam.lam, parity, amps)) * m**2
        early = r[k // 4 : k // 2].max()
        late = r[3 * k // 4 :].max()
        assert late < 0.5 * early, name


def test_series_hand_over_at_subtraction_switch():
    """Plain and singular-subtracted sums agree where they switch (s = 4): both are exact.

    Tolerance 1e-12 relative on either side of the switch (round-off of ~450-term sums).
    """
    from sedtrack.model.hydrodynamics.resistance import _table
    from sedtrack.model.hydrodynamics.series import (
        basis_functions,
        power_sum,
        remainder_coefficients,
    )
    from sedtrack.model.hydrodynamics.twin_multipole import twin_multipole_coefficients

    lam = 0.3
    coeffs = twin_multipole_coefficients(lam)
    s = np.array([3.5, 3.99, 4.0, 4.01, 4.5])
    x = 2.0 / s
    for _, (_, family, at_inv, parity, amps) in _table(lam).items():
        c = getattr(coeffs, family).inv if at_inv else getattr(coeffs, family).lam
        on = (np.arange(c.size) % 2) == parity
        plain = power_sum(np.where(on, c, 0.0), x)
        sub = np.asarray(amps) @ basis_functions(s - 2.0, parity) + power_sum(
            remainder_coefficients(c, parity, amps), x
        )
        assert np.allclose(sub, plain, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_lubrication_hand_over(lam):
    """At ξ = 1e-6 the lubrication forms replace the series: agreement and slope jump.

    The forms keep terms to O(ξ) (error O(ξ² ln ξ⁻¹)), so the values agree to ~1e-10
    (measured 7.7e-11; bound 1e-8, tighter than the issue's 1e-5), compared by
    extrapolating each side to ξ = 1e-6 with second-order one-sided differences over
    h = 1e-9.  The slopes d/ds so estimated differ by at most 0.11 |f| (measured; the
    dropped O(ξ² ln ξ) terms and the 1/K-accurate O(ξ) coefficient) against slopes of up
    to 1e4 |f|: bound |Δf'| ≤ |f| (per unit s).
    """
    xi0, h = 1e-6, 1e-9
    s = 2.0 + xi0 + h * np.array([-3.0, -2.0, -1.0, 0.0, 1.0, 2.0])
    f = mobility_functions(lam, s)
    for name in MOBILITY_NAMES:
        v = np.asarray(getattr(f, name))
        scale = np.abs(v).max()
        hb, ha = (s[2] - s[0]) / 2, (s[5] - s[3]) / 2
        slope_below = (2.5 * v[2] - 4.0 * v[1] + 1.5 * v[0]) / hb
        slope_above = (-3.0 * v[3] + 4.0 * v[4] - v[5]) / (2.0 * ha)
        at_switch_below = 3.0 * v[2] - 3.0 * v[1] + v[0]  # quadratic through the 3 below
        assert abs(v[3] - at_switch_below) <= 1e-8 * scale, name
        assert abs(slope_above - slope_below) <= scale, name


# ---------------------------------------------------------------- interface
def test_scalar_and_array_shapes():
    m = mobility_functions(2.0, 2.5)
    assert all(isinstance(getattr(m, k), float) for k in MOBILITY_NAMES)
    grid = np.full((2, 3), 2.5)
    m2 = mobility_functions(2.0, grid)
    assert all(np.shape(getattr(m2, k)) == (2, 3) for k in MOBILITY_NAMES)
    assert np.allclose(m2.y11b, m.y11b, rtol=1e-14, atol=0)


@pytest.mark.parametrize("lam", (0.0, -1.0, float("nan"), float("inf"), "abc"))
def test_bad_lambda_raises(lam):
    with pytest.raises(ValueError, match="lam"):
        mobility_functions(lam, 3.0)


@pytest.mark.parametrize("s", (2.0, 1.5, float("nan"), float("inf"), [3.0, 2.0], []))
def test_bad_separation_raises(s):
    with pytest.raises(ValueError, match="s must"):
        mobility_functions(1.0, s)
