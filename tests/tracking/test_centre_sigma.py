"""The edge fit's standard errors of a centre (:func:`edgefit.centre_errors`) against the
scatter of the fitted centres over repeated noisy renders of one disc.

Each case fits N = 40 renders of the same exact-coverage disc (tests/tracking/frames.py),
each with its own Gaussian noise (then rounded to 8 bits), and compares the sample SD of
the fitted x and of y, pooled (2 (N − 1) degrees of freedom), with the root mean square
of the reported σ.  The sample SD of independent normal draws with d degrees of freedom
has a relative standard error ≈ 1/sqrt(2 d) = 0.080 here; the tolerance is 3 of those
(0.24), so a σ off by a quarter (say one not scaled by the band's residual variance, or
a field's rows not converted) fails.
"""

import numpy as np
import pytest

from sedtrack.tracking import edgefit
from tests.tracking.frames import Disc, draw

N = 40
TOL = 3.0 / np.sqrt(2.0 * 2 * (N - 1))


@pytest.mark.parametrize(
    ("noise", "row_step"),
    [(5.0, 1), (12.0, 1), (5.0, 2)],  # square pixels; more noise; one field of a frame
)
def test_reported_sigma_matches_the_scatter_of_centres(noise, row_step):
    disc = Disc(40.3, 38.6, 14.7, level=190.0)
    centres, sigmas = [], []
    for seed in range(N):
        frame = draw((80, 80), [disc], background=50.0, noise=noise, seed=seed)[::row_step]
        start = np.array([[disc.x + 0.3, disc.y / row_step - 0.2, disc.r - 0.3]])
        fit = edgefit.fit_discs(frame, start, row_step=row_step)
        assert fit.converged
        centres.append(fit.params[0, :2])
        sigmas.append(fit.centre_sigma[0])
    centres, sigmas = np.array(centres), np.array(sigmas)
    assert np.isfinite(sigmas).all() and (sigmas > 0).all()
    # x in columns, y in the frame's rows (a field's: half the frame's)
    dev = centres - centres.mean(axis=0)
    scatter = np.sqrt(np.sum(dev**2) / (2 * (N - 1)))
    reported = np.sqrt(np.mean(sigmas**2))
    assert abs(scatter / reported - 1.0) < TOL, (scatter, reported)
    # each coordinate alone, with its own (wider: N − 1 degrees of freedom) tolerance
    one = 3.0 / np.sqrt(2.0 * (N - 1))
    for c in range(2):
        sd = centres[:, c].std(ddof=1)
        assert abs(sd / np.sqrt(np.mean(sigmas[:, c] ** 2)) - 1.0) < one, (c, sd, sigmas[:, c])


def test_a_fit_without_pixels_reports_no_sigma():
    fit = edgefit.fit_discs(np.full((40, 40), 50, np.uint8), np.array([[500.0, 500.0, 10.0]]))
    assert np.isnan(fit.centre_sigma).all()
