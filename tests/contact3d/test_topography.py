"""Topographies and their seeded generators (model/contact3d/topography.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sedtrack.model.contact3d import (
    Constant,
    Empirical,
    LogNormal,
    Topography,
    count_for_spacing,
    effective_layer_height,
    hard_core,
    heights_from_csv,
    poisson,
    ring,
)

D = math.radians


def test_ring_is_the_papers_equator():
    topo = ring(0.036, D(29), 0.0057)
    j = topo.meta["index"]
    angles = np.arctan2(topo.directions[:, 1], topo.directions[:, 0])
    assert np.allclose(angles, j * D(29))
    assert np.allclose(topo.directions[:, 2], 0.0)
    assert np.all(np.abs(j) * D(29) < math.pi) and topo.n_bumps == 13
    assert np.all(topo.heights == 0.036) and topo.xi_S == 0.0057
    assert ring(None, None, 0.01).n_bumps == 0


def test_generators_are_reproducible_and_seeded():
    a = hard_core(40, D(15), LogNormal(0.03, 0.3), 0.005, seed=7)
    b = hard_core(40, D(15), LogNormal(0.03, 0.3), 0.005, seed=7)
    c = hard_core(40, D(15), LogNormal(0.03, 0.3), 0.005, seed=8)
    assert np.array_equal(a.directions, b.directions) and np.array_equal(a.heights, b.heights)
    assert not np.array_equal(a.directions, c.directions)
    with pytest.raises(ValueError, match="seed"):
        poisson(10, Constant(0.03), 0.005, seed=None)


def test_hard_core_keeps_its_spacing_and_jams_with_a_clear_error():
    topo = hard_core(57, 0.6 * D(29), Constant(0.036), 0.0057, seed=3)
    cos = topo.directions @ topo.directions.T
    np.fill_diagonal(cos, -1.0)
    assert np.arccos(cos.max()) >= 0.6 * D(29)
    # random sequential addition jams near 55% coverage: 200 caps of 20° cannot fit
    with pytest.raises(ValueError, match="jam"):
        hard_core(200, D(20), Constant(0.036), 0.0057, seed=3)


def test_poisson_count_and_uniformity():
    # mean of 200 realisations of Poisson(57): s.d. of the mean √(57/200) ≈ 0.53; 5 s.d.
    counts = [poisson(57.0, Constant(0.03), 0.005, seed=k).n_bumps for k in range(200)]
    assert abs(np.mean(counts) - 57.0) < 2.7
    dirs = np.vstack([poisson(57.0, Constant(0.03), 0.005, seed=k).directions for k in range(50)])
    # uniform on the sphere: each coordinate has mean 0 (s.d. 1/√(3n) ≈ 0.011) and E z² = 1/3
    assert np.all(np.abs(dirs.mean(axis=0)) < 0.06)
    assert abs(np.mean(dirs[:, 2] ** 2) - 1 / 3) < 0.03


def test_lognormal_heights_truncated_above_the_layer():
    topo = poisson(2000.0, LogNormal(0.03, 0.5), 0.01, seed=1)
    assert np.all(topo.heights > 0.01) and np.all(topo.heights <= 0.5)
    # truncation at ξS = 0.01 (ln(0.01/0.03)/0.5 = −2.2 s.d.) moves the median by < 2%
    assert abs(np.median(topo.heights) / 0.03 - 1.0) < 0.06


def test_empirical_heights_from_csv(tmp_path):
    path = tmp_path / "beads.csv"
    path.write_text("height_m\n9.0e-5\n1.0e-4\n1.1e-4\n")
    dist = heights_from_csv(path, a1_m=3.18e-3, a2_m=3.18e-3)
    assert np.allclose(sorted(dist.values), [2 * h / 6.36e-3 for h in (9e-5, 1e-4, 1.1e-4)])
    draws = dist.sample(np.random.default_rng(0), 1000)
    assert set(np.round(draws, 12)) <= set(np.round(dist.values, 12))
    with pytest.raises(ValueError, match="column"):
        heights_from_csv(path, 3.18e-3, 3.18e-3, column="delta_m")
    with pytest.raises(ValueError, match="a1_m"):
        heights_from_csv(path, -1.0, 3.18e-3)


def test_effective_layer_height_is_the_expected_tallest():
    # E[max of n uniform(0, 1)] = n/(n + 1); 4000 draws: s.d. of the mean ≈ 0.09/(n+1)/√4000
    dist = Empirical(tuple(np.linspace(0.0005, 1.0, 2000)))
    for n in (1, 5, 30):
        est = effective_layer_height(dist, n, seed=2)
        assert abs(est - n / (n + 1)) < 0.01


def test_spacing_count_and_validation():
    assert count_for_spacing(D(29)) == pytest.approx(8 * math.pi / (math.sqrt(3) * D(29) ** 2))
    with pytest.raises(ValueError, match="heights"):
        Topography(np.array([[1.0, 0, 0]]), np.array([0.004]), 0.005)
    with pytest.raises(ValueError, match="xi_S"):
        Topography(np.empty((0, 3)), np.empty(0), 0.7)
    with pytest.raises(ValueError, match="one height per bump"):
        Topography(np.array([[1.0, 0, 0]]), np.array([0.02, 0.03]), 0.005)


def test_mirror_and_rotation():
    topo = hard_core(20, D(20), Constant(0.03), 0.005, seed=4)
    m = topo.mirrored([0, 1, 0])
    assert np.allclose(m.directions[:, 1], -topo.directions[:, 1])
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    r = topo.rotated(rot)
    assert np.allclose(r.directions, topo.directions @ rot.T)


def test_projection_onto_the_plane_of_motion():
    topo = hard_core(57, 0.6 * D(29), Constant(0.036), 0.0057, seed=2)
    normal = np.array([0.0, 0.0, 1.0])
    band = topo.projected(normal, D(12.5))
    near = np.abs(topo.directions[:, 2]) < math.sin(D(12.5))
    assert band.n_bumps == int(near.sum()) > 0
    assert np.allclose(band.directions[:, 2], 0.0)
    # moved along meridians: the in-plane angle is kept
    angle = lambda d: np.arctan2(d[:, 1], d[:, 0])  # noqa: E731
    assert np.allclose(angle(band.directions), angle(topo.directions[near]))
