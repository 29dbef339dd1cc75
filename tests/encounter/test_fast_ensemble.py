"""The fast (batched) ensemble path against the reference path, eq. (5.1).

The reference is one ``model.contact.simulate`` per interaction (solve_ivp, rtol 1e-8),
whose ξ(θ) is read by linear interpolation between its output points; the fast path
(model.encounter.fast_ensemble) integrates all interactions together in θ from tables,
and hands those it cannot follow in θ back to the reference (ensemble.fast_block).
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact.dynamics import Dynamics, Segment
from sedtrack.model.contact.hydro import Hydro
from sedtrack.model.encounter.ensemble import (
    average_separation,
    beta0_nodes,
    sample_separations,
    separation_at,
    theta0_nodes,
)
from sedtrack.model.encounter.fast_ensemble import Batch, Tables, fast_rows

FIG15 = ContactParams(
    xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
)
THETA = np.radians([22.0, 48.0, 70.0, 86.0, 90.0])


def reference_rows(params, theta0, betas, theta, **tol):
    """ξ(θ) and stage sequences of the reference path, in fast_rows' layout."""
    xi, seqs = [], []
    for t0 in theta0:
        for b in betas:
            run = simulate(params, float(t0), float(b), record=False, **tol)
            xi.append(separation_at(run.path, float(t0), theta))
            seqs.append(run.stage_sequence())
    return np.array(xi).reshape(len(theta0), len(betas), len(theta)), seqs


@pytest.fixture(scope="module")
def grid8():
    theta0, betas = theta0_nodes(8), beta0_nodes(FIG15.phi_L, 8)
    fast = fast_rows(FIG15, theta0, betas, THETA)
    ref = reference_rows(FIG15, theta0, betas, THETA)
    return theta0, betas, fast, ref


@pytest.mark.slow
def test_same_stage_sequences_on_8x8(grid8):
    *_, (_, fast_seqs), (_, ref_seqs) = grid8
    assert fast_seqs == ref_seqs


def test_mean_matches_reference_on_8x8(grid8):
    theta0, betas, (fast_xi, _), (ref_xi, _) = grid8
    # the bound, 1e-4 in <xi>; per interaction too (measured 2.9e-5, which is the
    # reference's own error: see test_agrees_with_a_tightened_reference)
    assert np.array_equal(np.isnan(fast_xi), np.isnan(ref_xi))
    assert np.nanmax(np.abs(fast_xi - ref_xi)) <= 1e-4
    fast = average_separation(FIG15, THETA, 8, 8, method="fast").mean
    ref = average_separation(FIG15, THETA, 8, 8).mean
    assert np.max(np.abs(fast - ref)) <= 1e-4


@pytest.mark.parametrize("theta0, beta0", [(0.7, -0.06), (0.95, -0.3), (1.35, -0.2)])
def test_agrees_with_a_tightened_reference(theta0, beta0):
    """Independent of the default reference's interpolation between output points.

    Tightening the reference from rtol 1e-8 to 1e-12 moves its ξ(θ) by up to 3e-5 (its
    output points are further apart at 1e-8 and ξ is read off linearly) and brings it to
    within 1e-6 of the fast path (table interpolation and RK4 truncation); 3e-6 leaves
    a margin of three.
    """
    fast, _ = fast_rows(FIG15, np.array([theta0]), np.array([beta0]), THETA)
    tight, _ = reference_rows(FIG15, [theta0], [beta0], THETA, rtol=1e-12, atol=1e-15)
    assert np.array_equal(np.isnan(fast), np.isnan(tight))
    assert np.nanmax(np.abs(fast - tight)) <= 3e-6


def test_stage_solve_is_homogeneous_in_sin_and_cos():
    """The premise of the tables: rates = sinθ U(x) + cosθ V(x) (stages.py), to rounding."""
    dyn = Dynamics(FIG15, Hydro(FIG15))
    for seg in (
        Segment("L", "rolling", 0, (0,)),
        Segment("L", "slipping", -1, (0,)),
        Segment("CSL", "sliding", 1, (0,)),
        Segment("NC"),
    ):
        y = lambda th: np.array([th, -0.2, math.log(0.02), 0.0, 0.0])  # noqa: E731
        u, v = dyn.rates(seg, y(math.pi / 2)), dyn.rates(seg, y(0.0))
        for th in (0.1, 0.7, 1.4):
            r = dyn.rates(seg, y(th))
            # cos(pi/2) = 6e-17 contaminates U by that much: 1e-13 relative is rounding
            assert np.max(np.abs(r - math.sin(th) * u - math.cos(th) * v)) <= (
                1e-13 * np.max(np.abs(r))
            )


def test_executor_is_bit_identical():
    serial = sample_separations(FIG15, THETA, 2, 2, method="fast")
    with ThreadPoolExecutor(max_workers=2) as ex:
        pooled = sample_separations(FIG15, THETA, 2, 2, executor=ex, method="fast")
    assert np.array_equal(serial.xi, pooled.xi, equal_nan=True)


def test_bad_method_and_params_raise():
    with pytest.raises(ValueError, match="method"):
        average_separation(FIG15, THETA, 2, 2, method="quick")
    no_small = ContactParams(
        xi_L=0.036,
        xi_S=None,
        phi_L=math.radians(29),
        gamma=0.02,
        lam=1.0,
        mu_f=0.25,
        closure="paper",
    )
    with pytest.raises(ValueError, match="params"):
        Tables(no_small)


def test_lazy_table_rows_are_those_of_a_table_filled_at_once():
    """A node's row is computed when an interpolation first needs it: the rows so filled,
    in the order an ensemble asks for them, are bit for bit those of a table whose every
    node was filled at once, in reverse order, before any interpolation."""
    theta0, betas = theta0_nodes(4), beta0_nodes(FIG15.phi_L, 4)
    lazy = Tables(FIG15)
    Batch(lazy, np.repeat(theta0, 4), np.tile(betas, 4), THETA).run()
    assert lazy._tables, "the ensemble met no segment kind"
    eager = Tables(FIG15)
    for key, table in lazy._tables.items():
        assert 0 < table.filled.sum() <= table.filled.size
        full = eager._table(key)
        eager._fill(full, np.arange(full.filled.size)[::-1])
        used = table.filled
        assert table.rows[used].tobytes() == full.rows[used].tobytes()
        x = np.linspace(full.x0, full.x0 + full.dx * (full.filled.size - 1), 257)
        assert lazy.rows(key, x).tobytes() == eager.rows(key, x).tobytes()
        assert lazy.rows(key, float(x[100])).tobytes() == eager.rows(key, float(x[100])).tobytes()


#: Fit (c)'s study parameters (reports/fitting/coverage_findings.md) at two (ξL, μf)
#: where the fast path failed for one interaction of the 8 × 8 ensemble ("theta does
#: not increase"), and the θ0 row of that interaction (theta0_nodes(8)).
STUDY = dict(xi_S=0.008, phi_L=math.radians(30), gamma=0.05, lam=0.8, closure="consistent")
PAST_LIFT_OFF = [
    (ContactParams(xi_L=0.04, mu_f=0.7, **STUDY), 0),
    (ContactParams(xi_L=0.02, mu_f=0.9, **STUDY), 3),
]


@pytest.mark.parametrize("params, row", PAST_LIFT_OFF)
def test_interactions_not_monotone_in_theta_go_to_the_reference(params, row):
    """An interaction whose step meets ω̂ ≤ 0 is computed by the reference path, alone.

    Its θ0 row (8 β0) against the reference path: every interaction within the 1e-4 of
    test_mean_matches_reference_on_8x8, and so the fixed-θ0 ⟨ξ⟩; the flagged ones are
    named in ``by_reference`` (and are None in fast_rows), the others stay fast.
    """
    theta0 = theta0_nodes(8)[row : row + 1]
    fast = sample_separations(params, THETA, n_beta0=8, theta0=theta0, method="fast")
    ref = sample_separations(params, THETA, n_beta0=8, theta0=theta0)
    assert ref.by_reference is None
    _, seqs = fast_rows(params, theta0, beta0_nodes(params.phi_L, 8), THETA)
    flagged = np.array([s is None for s in seqs]).reshape(1, 8)
    assert np.array_equal(fast.by_reference, flagged)
    assert 0 < flagged.sum() < 8
    assert np.array_equal(np.isnan(fast.xi), np.isnan(ref.xi))
    assert np.nanmax(np.abs(fast.xi - ref.xi)) <= 1e-4
    assert np.array_equal(np.isnan(fast.mean), np.isnan(ref.mean))
    assert np.nanmax(np.abs(fast.mean - ref.mean)) <= 1e-4
