"""Eq. (5.1) in three dimensions (model/contact3d/ensemble.py)."""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams
from sedtrack.model.contact3d import (
    Constant,
    PairParams,
    axisymmetric_samples,
    ensemble3d,
    hard_core,
    ring,
)
from sedtrack.model.encounter.ensemble import average_separation, theta0_nodes
from tests.contact.helpers import FIG15

D = math.radians
THETA = np.radians([10.0, 22.0, 48.0, 86.0, 90.0])
PAIR = PairParams(gamma=0.02, lam=1.0, mu_f=0.25, closure="paper")
TOPOS = [hard_core(57, 0.6 * D(29), Constant(0.036), 0.0057, seed=k) for k in range(2)]


@pytest.fixture(scope="module")
def small():
    return ensemble3d(PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, seed=4)


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_ring_in_the_plane_is_the_axisymmetric_average(closure):
    """β0 on the plane's nodes as orientations of the ring: the plane's (5.1).

    The encounters agree to 1e-7 (test_reduction.py); what differs is reading ξ(θ)
    linearly between each model's own output points (two grids): up to 4.5e-5 per
    encounter where a path bends at an event between points (measured), 7.6e-6 in the
    mean; bounds 1e-4 and 2e-5 (0.1% of ξ).
    """
    params = ContactParams(**FIG15, closure=closure)
    theta = np.radians(np.arange(4.0, 90.1, 2.0))
    plane = average_separation(params, theta, 4, 4)
    q = axisymmetric_samples(theta0_nodes(4), params.phi_L, 4)
    space = ensemble3d(
        PairParams.from_axisymmetric(params),
        ring(params.xi_L, params.phi_L, params.xi_S),
        theta,
        n_theta0=4,
        n_samples=4,
        orientations=q,
        azimuths=np.zeros((4, 4)),
        rtol=1e-8,
        atol=1e-11,
    )
    assert np.nanmax(np.abs(space.plane.xi - plane.xi)) < 1e-4
    assert np.nanmax(np.abs(space.mean - plane.mean)) < 2e-5
    assert np.all(np.isnan(space.plane.xi) == np.isnan(plane.xi))
    assert np.nanmax(np.abs(space.azimuth)) < 1e-12


def test_seeded_and_reported(small):
    again = ensemble3d(PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, seed=4)
    np.testing.assert_array_equal(again.plane.xi, small.plane.xi)
    other = ensemble3d(PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, seed=5)
    assert not np.array_equal(other.plane.xi, small.plane.xi, equal_nan=True)
    assert len(small.samples) == 6 and set(small.samples.topography) == {0, 1}
    table = small.table()
    assert list(table.columns) == ["theta0_rad", "sample", "theta_rad", "xi", "azimuth_rad"]
    assert len(table) == 2 * 3 * THETA.size
    se = small.standard_error()
    defined = ~np.isnan(small.mean)
    assert np.array_equal(~np.isnan(se), defined) and np.all(se[defined] >= 0.0)
    assert np.all(se[-2:] > 0.0)  # at 86° and 90° the encounters differ
    # ⟨ξ⟩ between the layer and the tallest cap
    mean = small.mean[~np.isnan(small.mean)]
    assert np.all((mean >= 0.0057 - 1e-12) & (mean <= 0.036 + 1e-12))


@pytest.mark.parametrize("pool", [ThreadPoolExecutor, ProcessPoolExecutor])
def test_executors_give_identical_results(small, pool):
    with pool(max_workers=2) as ex:
        other = ensemble3d(PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, seed=4, executor=ex)
    np.testing.assert_array_equal(other.plane.xi, small.plane.xi)
    np.testing.assert_array_equal(other.azimuth, small.azimuth)


def test_dask_local_cluster_is_bit_identical(small):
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
        other = ensemble3d(
            PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, seed=4, executor=client.get_executor()
        )
    np.testing.assert_array_equal(other.plane.xi, small.plane.xi)


def test_bad_input():
    with pytest.raises(ValueError, match="xi_S"):
        ensemble3d(PAIR, [TOPOS[0], ring(0.036, D(29), 0.004)], THETA)
    with pytest.raises(ValueError, match="orientations"):
        ensemble3d(PAIR, TOPOS, THETA, n_theta0=2, n_samples=3, orientations=np.zeros((2, 2, 4)))
    with pytest.raises(ValueError, match="theta"):
        ensemble3d(PAIR, TOPOS, [2.0])
    with pytest.raises(ValueError, match="seed"):
        ensemble3d(PAIR, TOPOS, THETA, seed=1.5)
