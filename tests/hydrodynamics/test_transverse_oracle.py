"""The bispherical collocation oracle for the transverse functions (model.transverse_collocation).

Independent checks: the converged twin-multipole series away from contact, closed-form
far-field limits (Stokeslet and rotlet reflections), the exchange relations between
separate runs at λ and 1/λ, reciprocity between independently integrated tractions, the
pointwise boundary residual between collocation nodes, and convergence in terms and
quadrature nodes.  The committed table (data/transverse_oracle.csv) is re-checked for
reproducibility at its cheap rows and for the exchange relations at all rows.
"""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.special

from sedtrack.model.hydrodynamics.resistance import resistance_functions
from sedtrack.model.transverse_collocation import (
    NAMES,
    TwoSphereGeometry,
    default_terms,
    legendre_columns,
    legendre_table,
    solve_transverse,
    transverse_resistance,
)

TABLE = Path(__file__).parent / "data" / "transverse_oracle.csv"

#: Exchange relations (J&O 1.9): name at λ → (name at 1/λ, sign).
EXCHANGE = {
    "Y22A": ("Y11A", 1.0),
    "Y11A": ("Y22A", 1.0),
    "Y12A": ("Y12A", 1.0),
    "Y22B": ("Y11B", -1.0),
    "Y11B": ("Y22B", -1.0),
    "Y21B": ("Y12B", -1.0),
    "Y12B": ("Y21B", -1.0),
    "Y22C": ("Y11C", 1.0),
    "Y11C": ("Y22C", 1.0),
    "Y12C": ("Y12C", 1.0),
}


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


@pytest.mark.parametrize("lam", [1.0, 0.1, 10.0])
@pytest.mark.parametrize("s", [2.5, 3.0, 4.0])
def test_matches_converged_series(lam, s):
    # At s ≥ 2.5 the twin-multipole series (K = 450 terms in 2/s) are converged to
    # round-off (reports/accuracy/hydrodynamics.md: ≤ 3e-13 for s ≥ 2.1 at λ = 1).
    # Measured here: ≤ 4e-12 relative for all ten functions and Y21C at all nine (λ, s).
    # The tolerance 1e-9 is the requirement; the test fixes every sign convention.
    r = transverse_resistance(lam, s)
    ref = resistance_functions(lam, s)
    for name in NAMES:
        assert _rel(r.values[name], float(getattr(ref, name)[0])) <= 1e-9, name
    assert _rel(r.y21c, float(ref.Y12C[0])) <= 1e-9


@pytest.mark.parametrize("lam", [1.0, 0.1, 10.0])
def test_far_field_limits(lam):
    # Single spheres plus the first reflection, at s = 200 (r = 100(1+λ)): a Stokeslet
    # 6πμa2U2 seen by sphere 1 gives F1 = −(9/2)πμ a1a2U2/r, i.e. Y12A = −3λ/(s(1+λ)²);
    # its vorticity gives the torque L1 = 6πμ a1³a2U2/r², Y12B = 24λ/((1+λ)⁴s²), and on
    # sphere 2 Y21B = −24λ³/((1+λ)⁴s²); a rotlet 8πμa2³Ω2 gives Y12C = 32λ³/((1+λ)⁶s³).
    # The next corrections are relatively O(s⁻²) = 2.5e-5 times O(1) (measured 5e-6 to
    # 3.2e-5): tolerance 1e-4.  Self terms: Y11A − 1 and Y11C − 1 are second reflections,
    # O(s⁻²) (measured ≤ 1.4e-5): tolerance 1e-4.
    s = 200.0
    r = transverse_resistance(lam, s).values
    p = 1.0 + lam
    assert _rel(r["Y12A"], -3.0 * lam / (s * p * p)) <= 1e-4
    assert _rel(r["Y12B"], 24.0 * lam / (p**4 * s * s)) <= 1e-4
    assert _rel(r["Y21B"], -24.0 * lam**3 / (p**4 * s * s)) <= 1e-4
    assert _rel(r["Y12C"], 32.0 * lam**3 / (p**6 * s**3)) <= 1e-4
    for name in ("Y11A", "Y22A", "Y11C", "Y22C"):
        assert abs(r[name] - 1.0) <= 1e-4, name


@pytest.mark.parametrize("s", [2.1, 2.5])
def test_exchange_relations_from_separate_runs(s):
    # λ = 0.1 and λ = 10 are separate solves with different geometry (sphere 1 is the
    # large one in one and the small one in the other) and different term counts.
    # Measured ≤ 3.3e-13 relative; the convergence study puts each at ~1e-12 (the table's
    # accuracy column at ξ = 0.1): tolerance 1e-11.
    small = transverse_resistance(0.1, s).values
    large = transverse_resistance(10.0, s).values
    for name, (other, sign) in EXCHANGE.items():
        assert _rel(small[name], sign * large[other]) <= 1e-11, name


@pytest.mark.slow
@pytest.mark.parametrize("lam, s", [(1.0, 2.1), (0.1, 2.1), (10.0, 2.01), (1.0, 2.01)])
def test_reciprocity_of_integrated_tractions(lam, s):
    # Y12C from the torque on 2 (rotation of 1) against Y21C from the torque on 1
    # (rotation of 2), Y12A against Y21A, and each Y^B from the torques due to translation
    # against the forces due to rotation (B̃ = Bᵀ): different surfaces, motions and traction
    # components.  Measured ≤ 7e-13 of the largest entry at ξ ≥ 0.01; tolerance 1e-11.
    r = transverse_resistance(lam, s)
    scale = np.max(np.abs(r.matrix))
    for key, diff in r.reciprocity.items():
        assert abs(diff) <= 1e-11 * scale, key


def test_boundary_conditions_hold_between_nodes():
    # The no-slip and ∇·v = 0 conditions at Gauss nodes that are not collocation nodes
    # (2N + 1 per sphere).  Measured: 2.5e-3 (N = 20), 2.4e-7 (35), 1.6e-11 (50),
    # 2.3e-12 (70) at λ = 1, s = 2.5: exponential convergence to round-off.  Tolerance
    # 1e-9 at N = 50 (the scaled rows are O(1)).
    sol = solve_transverse(1.0, 2.5, (50, 50))
    assert sol.boundary_residual((101, 101)) <= 1e-9
    coarse = solve_transverse(1.0, 2.5, (20, 20))
    assert coarse.boundary_residual((41, 41)) > 1e3 * sol.boundary_residual((101, 101))


@pytest.mark.slow
@pytest.mark.parametrize("lam", [1.0, 0.1])
def test_converges_in_terms_and_quadrature(lam):
    # ξ = 0.01: default terms against 0.75 of them, and the traction quadrature at 1.5 and
    # 2.1 nodes per term.  Measured: terms 1.1e-12 (λ = 0.1), 7e-13 (λ = 1); quadrature
    # 2e-13, 1e-14.  Tolerance 1e-11.
    s = 2.01
    geom = TwoSphereGeometry(lam, s - 2.0)
    fine = solve_transverse(lam, s)
    coarse = solve_transverse(lam, s, default_terms(geom, 0.75))
    a = fine.resistance().values
    b = coarse.resistance().values
    c = fine.resistance(tuple(math.ceil(2.1 * n) for n in fine.n_terms)).values
    for name in NAMES:
        assert _rel(b[name], a[name]) <= 1e-11, name
        assert _rel(c[name], a[name]) <= 1e-11, name


def test_reference_path_in_the_hard_band_agrees():
    # λ = 1, ξ = 0.01 against model.hydrodynamics.resistance_functions, independent of
    # this module: in the hard band it now interpolates the project's banded bispherical
    # solver (model/hydrodynamics/transverse.py documents ≤ 1e-11).  Measured 7e-13 (the
    # earlier series path: 4e-9).  Tolerance 1e-10: what this oracle is for.
    r = transverse_resistance(1.0, 2.01).values
    ref = resistance_functions(1.0, 2.01)
    for name in NAMES:
        assert _rel(r[name], float(getattr(ref, name)[0])) <= 1e-10, name


def test_legendre_values_and_derivatives():
    # Against scipy's lpmv (Condon–Shortley phase (−1)^m removed) and a central difference
    # in η (step 1e-5: truncation ~1e-10·n² relative, round-off ~1e-11·|P|/step).
    eta = np.linspace(0.05, 3.1, 7)
    table = legendre_table(eta, 40)
    n = np.arange(3, 30)
    h = 1e-5
    for m in (0, 1, 2):
        value, d_eta = legendre_columns(table, m, n)
        ref = (-1.0) ** m * scipy.special.lpmv(m, n[None, :], np.cos(eta)[:, None])
        np.testing.assert_allclose(value, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        up = legendre_columns(legendre_table(eta + h, 40), m, n)[0]
        down = legendre_columns(legendre_table(eta - h, 40), m, n)[0]
        fd = (up - down) / (2 * h)
        np.testing.assert_allclose(d_eta, fd, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(lam=0.0, s=2.5), "lam"),
        (dict(lam=1.0, s=2.0), "s"),
        (dict(lam=float("nan"), s=3.0), "lam"),
        (dict(lam=1.0, s=3.0, n_terms=(3, 10)), "n_terms"),
    ],
)
def test_bad_inputs_raise_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        transverse_resistance(**kwargs)


def _table_rows():
    with TABLE.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def test_table_rows_reproduce_at_xi_0_1():
    # The cheap rows (ξ = 0.1) recomputed now agree with the committed values within the
    # row's stated accuracy (plus 1e-12 for round-off differences between machines).
    rows = [r for r in _table_rows() if r["xi"] == 0.1]
    assert {r["lam"] for r in rows} == {0.1, 1.0, 10.0}
    for row in rows:
        values = transverse_resistance(row["lam"], 2.0 + row["xi"]).values
        for name in NAMES:
            assert _rel(values[name], row[name]) <= row["accuracy"] + 1e-12, name


def test_table_obeys_exchange_relations_at_every_gap():
    # Rows at λ = 0.1 and 10 are separate solves; they must agree through the exchange
    # relations within the sum of their stated accuracies, at every tabulated ξ.
    rows = _table_rows()
    by = {(r["lam"], r["xi"]): r for r in rows}
    xis = sorted({r["xi"] for r in rows if r["lam"] == 0.1})
    assert {0.001, 0.01, 0.1} <= set(xis)
    for xi in xis:
        small, large = by[(0.1, xi)], by[(10.0, xi)]
        tol = small["accuracy"] + large["accuracy"]
        for name, (other, sign) in EXCHANGE.items():
            assert _rel(small[name], sign * large[other]) <= tol, (xi, name)
