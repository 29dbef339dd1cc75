"""Pixel coverage of a straight edge (the fit's model) against supersampling."""

import numpy as np
import pytest

from sedtrack.tracking.coverage import edge_coverage


@pytest.mark.parametrize("alpha", [0.0, 0.3, np.pi / 4, 1.2, 2.5])
@pytest.mark.parametrize("size", [(1.0, 1.0), (1.0, 2.0), (4.0, 4.0)])
def test_half_plane_coverage_matches_supersampling(alpha, size):
    w, h = size
    ss = 400  # sampling error <= 1/400 of the edge's extent per pixel
    s = (np.arange(ss) + 0.5) / ss - 0.5
    xx, yy = np.meshgrid(s * w, s * h)
    c, sn = np.cos(alpha), np.sin(alpha)
    for d in np.linspace(-1.2, 1.2, 13) * max(w, h):
        cov, _ = edge_coverage(np.array(d), c, sn, w, h)
        assert cov == pytest.approx(((xx * c + yy * sn) < d).mean(), abs=4e-3)


@pytest.mark.parametrize("alpha", [0.0, 0.3, np.pi / 4, 2.5])
def test_derivative_matches_finite_differences(alpha):
    d = np.linspace(-1.0, 1.0, 4001)
    cov, dens = edge_coverage(d, np.cos(alpha), np.sin(alpha))
    fd = np.gradient(cov, d)
    # a piecewise quadratic: central differences are exact except at its 4 knots
    assert np.mean(np.abs(fd - dens) < 1e-6) > 0.99
    assert np.all(np.diff(cov) >= 0) and cov[0] == 0 and cov[-1] == 1
