"""The exact transverse solution (model.bispherical_transverse) and its use near contact.

Independent checks: an independent solution of the same problems by collocation with
traction-integrated forces (model.transverse_collocation, its committed table), the
twin-multipole series where they converge to round-off (s ≥ 2.5),
Lorentz reciprocity (the resistance matrix is symmetric; nothing in the solver imposes
it), two far-field identities that only hold for a divergence-free solution, convergence
in the number of Legendre orders, the λ ↔ 1/λ exchange of the spheres' roles, and for the
near-contact form below ξ_lo, direct exact solves closer to contact.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sedtrack.model.bispherical_transverse import (
    TRANSVERSE_NAMES,
    TransverseGeometry,
    far_field,
    transverse_exact,
    transverse_resistance_matrix,
)
from sedtrack.model.hydrodynamics.resistance import near_contact_forms, resistance_functions
from sedtrack.model.hydrodynamics.transverse import XI_TOP, transverse_table


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
@pytest.mark.parametrize("xi", (0.5, 1.0, 2.0))
def test_exact_solution_equals_the_converged_series(lam, xi):
    """s = 2.5 … 4: both methods are exact to round-off there (series: 450 terms of a
    geometric series in 2/s ≤ 0.8, terms < 1e-40).  Measured ≤ 4.1e-13 relative; 1e-12."""
    exact = transverse_exact(lam, xi)
    series = resistance_functions(lam, np.array([2.0 + xi]), exact_transverse=False)
    for name in TRANSVERSE_NAMES:
        ref = float(getattr(series, name)[0])
        assert abs(float(exact[name][0]) - ref) <= 1e-12 * abs(ref), name


ORACLE_TABLE = Path(__file__).parent / "data" / "transverse_oracle.csv"


def test_exact_solution_equals_the_independent_collocation_solution():
    """Every row of the collocation oracle's table (λ = 0.1, 1, 10; ξ = 0.1 … 1e-4): the
    two methods share only the bispherical harmonics (the oracle imposes the boundary
    conditions pointwise at Gauss nodes and integrates σ·n over the spheres; this solver
    uses banded Legendre maps and the far field).  Measured, relative to the largest
    function of the row: ≤ 4.4e-12 for ξ ≥ 1e-3, 2.3e-10 at ξ = 1e-4 (where this solver's
    own asymmetry is 2.4e-10); bounds 2e-11 and 1e-9."""
    with ORACLE_TABLE.open() as fh:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]
    assert len(rows) >= 12
    for row in rows:
        exact = transverse_exact(row["lam"], row["xi"])
        scale = max(abs(row[name]) for name in TRANSVERSE_NAMES)
        tol = 2e-11 if row["xi"] >= 1e-3 else 1e-9
        for name in TRANSVERSE_NAMES:
            assert abs(exact[name][0] - row[name]) <= tol * scale, (row["lam"], row["xi"], name)


@pytest.mark.parametrize(
    ("lam", "xi", "tol"),
    [
        (1.0, 1e-3, 1e-12),
        (0.1, 1e-3, 1e-11),
        (10.0, 1e-3, 1e-11),
        (0.01, 1e-2, 1e-11),
        (0.1, 1e-4, 2e-9),
        (1.0, 1e-4, 2e-11),
    ],
)
def test_exact_resistance_matrix_is_symmetric(lam, xi, tol):
    """Reciprocity: force on 2 from translating 1 = force on 1 from translating 2, torque
    from translation = force from rotation, …  The solver computes the 16 entries from
    four separate right-hand sides; symmetry is a property of the solution only.
    Measured |M − Mᵀ|/max|M|: 2.1e-14 (λ = 1, 1e-3), 3.6e-12 and 4.4e-13 (0.1 and 10 at
    1e-3), 3.9e-12 (0.01 at 1e-2), 2.4e-10 (0.1 at 1e-4), 2.4e-12 (1 at 1e-4): the
    tolerances are 2–8× that (round-off grows with the conditioning, ~1/(τ1+τ2))."""
    m = transverse_resistance_matrix(lam, xi)
    assert np.max(np.abs(m - m.T)) <= tol * np.max(np.abs(m))


@pytest.mark.parametrize(
    ("lam", "xi", "tol"), [(1.0, 0.3, 1e-13), (0.1, 1e-3, 2e-11), (10.0, 1e-4, 5e-10)]
)
def test_far_field_identities_hold(lam, xi, tol):
    """The Stokeslet read from the pressure equals the one read from the velocity, and
    the two readings of the rotlet agree; each needs ∇·v = 0, which is imposed only as a
    boundary condition on the spheres.  Measured (relative to the largest strength):
    0 (λ = 1, 0.3; long-double agreement), 4.6e-12 (0.1 at 1e-3), 2.2e-10 (10 at 1e-4)."""
    ff = far_field(lam, xi)
    assert np.max(np.abs(ff.stokeslet_p - ff.stokeslet_u)) <= tol * np.max(np.abs(ff.stokeslet_p))
    assert np.max(np.abs(ff.rotlet_u0 - ff.rotlet_w)) <= tol * np.max(np.abs(ff.rotlet_u0))


@pytest.mark.parametrize(
    ("lam", "xi", "tol"), [(0.1, 1e-3, 1e-11), (1.0, 1e-4, 1e-11), (100.0, 1e-2, 1e-11)]
)
def test_exact_solution_converges_in_the_number_of_orders(lam, xi, tol):
    """N_b = 30/τ_b + 20 orders on sphere b against 1.5 N_b: the dropped coefficients are
    below e^{−30} of the leading ones, so the two agree to round-off.  Measured: 8.3e-13,
    8.0e-13, 3.0e-13 of the largest entry (N_b/4 orders: errors of 3 to 6)."""
    n1, n2 = TransverseGeometry.of(lam, xi).terms()
    a = transverse_resistance_matrix(lam, xi)
    b = transverse_resistance_matrix(lam, xi, (3 * n1 // 2, 3 * n2 // 2))
    assert np.max(np.abs(a - b)) <= tol * np.max(np.abs(b))
    fewer = transverse_resistance_matrix(lam, xi, (n1 // 4, n2 // 4))
    assert np.max(np.abs(fewer - b)) > 1e3 * tol * np.max(np.abs(b))  # the test can fail


def test_exchange_of_the_spheres_roles():
    """Y22A(λ) = Y11A(1/λ), Y22B(λ) = −Y11B(1/λ), Y21B(λ) = −Y12B(1/λ), Y22C(λ) = Y11C(1/λ)
    and Y12A, Y12C symmetric (J&O 1.9), from two separate solves (the geometry is mirrored
    and rescaled, the systems differ).  Measured ≤ 6.8e-13 relative at ξ = 1e-3; 1e-11."""
    a, b = transverse_exact(0.1, 1e-3), transverse_exact(10.0, 1e-3)
    pairs = [
        ("Y22A", "Y11A", 1),
        ("Y11A", "Y22A", 1),
        ("Y12A", "Y12A", 1),
        ("Y22B", "Y11B", -1),
        ("Y21B", "Y12B", -1),
        ("Y12B", "Y21B", -1),
        ("Y22C", "Y11C", 1),
        ("Y12C", "Y12C", 1),
    ]
    for mine, theirs, sign in pairs:
        assert abs(a[mine][0] - sign * b[theirs][0]) <= 1e-11 * abs(a[mine][0]), mine


def test_table_interpolates_the_exact_solution():
    """Off-node points of the per-λ table against direct solves.  The Chebyshev
    interpolant in ln ξ (24 nodes on [ξ_lo, 0.1]) measured ≤ 1.9e-11 relative at λ = 0.1,
    2.4e-11 at λ = 10, 3.8e-15 at λ = 1; 1e-10."""
    for lam in (0.1, 1.0, 10.0):
        table = transverse_table(lam)
        xi = np.geomspace(1.3 * table.xi_lo, 0.8 * XI_TOP, 4)
        got, want = table.values(xi), transverse_exact(lam, xi)
        for name in TRANSVERSE_NAMES:
            assert np.allclose(got[name], want[name], rtol=1e-10, atol=0), (lam, name)


@pytest.mark.parametrize(
    ("lam", "factor", "tol"),
    [(1.0, 0.1, 1e-10), (1.0, 0.01, 1e-10), (0.1, 0.1, 5e-9), (10.0, 0.1, 5e-9)],
)
def test_near_contact_form_matches_exact_solves_closer_to_contact(lam, factor, tol):
    """Below ξ_lo the Y functions are the lubrication form h2 ln ξ⁻¹ + A + h3 ξ ln ξ⁻¹ + Bξ
    + Σ_(k=2,3)(c_k ξ^k ln ξ⁻¹ + d_k ξ^k) with A … d3 fitted on [ξ_lo, 4ξ_lo].  Against a
    direct exact solve 10 times closer to contact (λ = 1: also 100 times); measured:
    λ = 1 4.2e-11 and 5.5e-11, λ = 0.1, 10 at ξ_lo/10 1.2e-9 and 1.9e-9 (the direct solve
    there, N_1 ≈ 10⁴, is itself good to ~3e-10).  At λ = 0.1, ξ_lo/100 the direct solve
    is only good to ~2.5e-8 (its asymmetry) and cannot judge the form (they differ by
    7.8e-8 in Y11B): not tested there.  With the form to ξ² only, λ = 1 gives 2.4e-8."""
    forms = near_contact_forms(lam)
    xi = np.array([factor * transverse_table(lam).xi_lo])
    exact = transverse_exact(lam, xi)
    for name in TRANSVERSE_NAMES:
        assert abs(forms[name].at(xi)[0] - exact[name][0]) <= tol * abs(exact[name][0]), name


def test_reference_path_uses_the_exact_solution_in_the_hard_band():
    """resistance_functions returns the table on [ξ_lo, 0.1) and the series above, and the
    series-only path (exact_transverse=False) differs from it by its known error there
    (~1e-6 at λ = 0.1): the switch is effective."""
    lam = 0.1
    xi = np.array([2e-3, 2e-2, 0.3])
    ref = resistance_functions(lam, 2.0 + xi)
    series = resistance_functions(lam, 2.0 + xi, exact_transverse=False)
    exact = transverse_exact(lam, xi[:2])
    for name in TRANSVERSE_NAMES:
        value = getattr(ref, name)
        assert np.allclose(value[:2], exact[name], rtol=1e-10, atol=0), name
        assert value[2] == getattr(series, name)[2], name
    gap = max(abs(getattr(ref, n)[0] / getattr(series, n)[0] - 1) for n in TRANSVERSE_NAMES)
    assert gap > 1e-7


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_hand_overs_are_continuous_in_value_and_slope(lam):
    """At ξ = 0.1 (series ↔ table) and at ξ_lo (table ↔ fitted form) the two sides agree
    to ≤ 1e-10 relative (measured ≤ 5.5e-12) and their one-sided slopes (second-order
    differences with h = 1e-3 ξ0, each from its own side) to ≤ 1e-7 of f/ξ0 (measured ≤
    7.8e-9: the differences' O(h²) error and the values' round-off over h)."""
    table = transverse_table(lam)
    for xi0 in (XI_TOP, table.xi_lo):
        h = 1e-3 * xi0
        xi = xi0 + np.array([-2 * h, -h, -1e-12 * xi0, 1e-12 * xi0, h, 2 * h])
        res = resistance_functions(lam, 2.0 + xi)
        for name in TRANSVERSE_NAMES:
            f = getattr(res, name)
            assert abs(f[3] - f[2]) <= 1e-10 * abs(f[3]), (xi0, name)
            below = (3 * f[2] - 4 * f[1] + f[0]) / (2 * h)
            above = (-3 * f[3] + 4 * f[4] - f[5]) / (2 * h)
            assert abs(above - below) <= 1e-7 * abs(f[3]) / xi0, (xi0, name)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"lam": 0.0, "xi": 1e-3}, "lam"),
        ({"lam": float("nan"), "xi": 1e-3}, "lam"),
        ({"lam": 1.0, "xi": 0.0}, "xi"),
        ({"lam": 1.0, "xi": float("inf")}, "xi"),
        ({"lam": 1.0, "xi": -1.0}, "xi"),
    ],
)
def test_bad_input_is_refused_by_name(kwargs, field):
    with pytest.raises(ValueError, match=field):
        far_field(**kwargs)
