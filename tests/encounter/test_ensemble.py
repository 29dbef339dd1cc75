"""Eq. (5.1): ensemble averages, distributions, executors (model.encounter.ensemble)."""

import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.encounter.ensemble import (
    FAST,
    REFERENCE,
    average_separation,
    beta0_nodes,
    interaction,
    interaction_row,
    sample_separations,
    separation_at,
    theta0_nodes,
)

FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25)
THETA = np.radians([22.0, 48.0, 70.0, 86.0, 90.0])


@pytest.fixture(scope="module")
def params():
    return ContactParams(**FIG15, closure="paper")


@pytest.fixture(scope="module")
def small(params):
    return average_separation(params, THETA, n_theta0=3, n_beta0=3, **FAST)


def test_theta0_nodes_integrate_the_weight():
    """Midpoints in u = sin²θ0: the mean of f(θ0) over the nodes is the (5.1)-weighted
    mean of f; for f = sin²θ0 the exact value is ∫sin³cos / (1/2) = 1/2 (exact for the
    midpoint rule, f is linear in u), for f = sin⁴θ0 it is 1/3 (midpoint error −1/(12 n²))."""
    t = theta0_nodes(40)
    assert np.mean(np.sin(t) ** 2) == pytest.approx(0.5, rel=1e-14)
    assert np.mean(np.sin(t) ** 4) == pytest.approx(1.0 / 3.0 - 1.0 / (12 * 40**2), rel=1e-12)
    b = beta0_nodes(0.5, 4)
    np.testing.assert_allclose(b, [-0.0625, -0.1875, -0.3125, -0.4375])


def test_mean_is_the_weighted_sum_of_the_interactions(params, small):
    """Recompute (5.1) by hand from independent simulate calls: the u-cells of width 1/3
    below sin²θ count fully, the one containing it by its part below sin²θ (if its node
    has started)."""
    for k, th in enumerate(THETA):
        total = norm = 0.0
        for j, t0 in enumerate(small.theta0):
            w = min(max(3 * math.sin(th) ** 2 - j, 0.0), 1.0) if t0 <= th else 0.0
            for b in small.beta0:
                if w > 0:
                    path = simulate(params, t0, b, **FAST).path
                    total += w * np.interp(th, path.theta, path.xi)
                    norm += w
        if norm == 0:  # no first contact at or below θ
            assert np.isnan(small.mean[k])
            continue
        assert small.mean[k] == pytest.approx(total / norm, rel=1e-12, abs=1e-15)


def test_distribution_sums_to_one_and_reproduces_the_mean(small):
    for k in range(1, THETA.size):  # θ = 22° is below every θ0 node of this 3×3 set
        xi, w, p_s = small.distribution(k)
        assert w.sum() + p_s == pytest.approx(1.0, rel=1e-12)
        assert np.all(xi > FIG15["xi_S"])
        mean = float(np.sum(w * xi) + p_s * FIG15["xi_S"])
        assert mean == pytest.approx(small.mean[k], rel=1e-12)


def test_fixed_theta0_average(params, small):
    fixed = sample_separations(params, THETA, n_beta0=3, theta0=small.theta0[:1], **FAST)
    np.testing.assert_array_equal(fixed.mean_fixed(0), small.mean_fixed(0))
    assert np.isnan(fixed.mean_fixed(0)[0]) == (small.theta0[0] > THETA[0])


def test_separation_before_theta0_is_undefined(params):
    path = simulate(params, 0.5, -0.1, **FAST).path
    out = separation_at(path, 0.5, np.array([0.4, 0.6, math.pi / 2]))
    assert np.isnan(out[0]) and out[2] == path.xi.iloc[-1]


@pytest.mark.parametrize("pool", [ThreadPoolExecutor, ProcessPoolExecutor])
def test_executors_give_identical_results(params, small, pool):
    with pool(max_workers=2) as ex:
        other = average_separation(params, THETA, n_theta0=3, n_beta0=3, executor=ex, **FAST)
    np.testing.assert_array_equal(other.xi, small.xi)
    np.testing.assert_array_equal(other.mean, small.mean)


def test_dask_local_cluster_is_bit_identical(params, small):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        host="127.0.0.1",
        protocol="tcp",
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        dashboard_address=None,
    )
    with cluster, distributed.Client(cluster) as client:
        other = average_separation(
            params, THETA, n_theta0=3, n_beta0=3, executor=client.get_executor(), **FAST
        )
    np.testing.assert_array_equal(other.xi, small.xi)
    np.testing.assert_array_equal(other.mean, small.mean)


def test_figure15_paper_closure(params):
    """§5: ⟨ξ(90°)⟩ "nearly equal to the height of the large bumps", rising from 48° to 86°.

    8×8 nodes here (the 64×64 value is in reports/accuracy/ensembles.md); the margins
    below are far larger than the 8×8 quadrature error measured there."""
    ens = average_separation(params, np.radians([48.0, 86.0, 90.0]), n_theta0=8, n_beta0=8, **FAST)
    m48, m86, m90 = ens.mean
    assert abs(m90 - FIG15["xi_L"]) <= 0.2 * FIG15["xi_L"]
    assert m86 > m48


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(theta=0.0), "theta"),
        (dict(theta=2.0), "theta"),
        (dict(n_theta0=0), "n_theta0"),
        (dict(n_beta0=2.5), "n_beta0"),
    ],
)
def test_bad_input_names_the_argument(params, kw, name):
    args = {"theta": 1.0, **kw}
    with pytest.raises(ValueError, match=name):
        average_separation(params, **args)


def test_needs_large_bumps():
    single = ContactParams(xi_L=None, xi_S=0.01, phi_L=None, gamma=0.02, lam=1.0, mu_f=0.25)
    with pytest.raises(ValueError, match="params"):
        average_separation(single, 1.0)


def test_loose_tolerance_case_finishes_on_its_own(params):
    """The contact that stopped in a Zeno loop at rtol = 1e-5 (a crossing of ξS skipped
    inside one solver step; fixed in the contact model, regression test in
    tests/contact/test_hard_cases.py) now finishes at FAST without a rerun, and its ξ(θ)
    agrees with the reference tolerances to the issue's 1e-4 bound on ⟨ξ⟩ (measured
    2.3e-5: the linear interpolation between the two runs' different output points)."""
    theta0, beta0 = math.pi / 6, -FIG15["phi_L"] / 4
    theta = np.radians([32.0, 50.0, 70.0, 90.0])
    fast = separation_at(interaction(params, theta0, beta0, **FAST).path, theta0, theta)
    ref = separation_at(interaction(params, theta0, beta0, **REFERENCE).path, theta0, theta)
    np.testing.assert_allclose(fast, ref, rtol=0.0, atol=1e-4)


def test_gap_only_path_gives_bit_identical_separations(params):
    """record=False (the ensemble's default) reads ξ(θ) at the same output points as the
    full path, so every separation is bit-identical."""
    betas = beta0_nodes(params.phi_L, 3)
    for theta0 in theta0_nodes(3):
        full = interaction_row(params, float(theta0), betas, THETA, record=True, **FAST)
        gap = interaction_row(params, float(theta0), betas, THETA, record=False, **FAST)
        np.testing.assert_array_equal(gap, full)
