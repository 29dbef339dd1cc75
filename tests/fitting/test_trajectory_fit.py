"""Figure 13's fits: Δŷ0 from the approach and ξ90 from the separation of a model encounter."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sedtrack.fits.trajectory import fit_offset, fit_separation
from tests.fitting.trajectory_scenes import FIGURE13

LAM, GAMMA = FIGURE13.params.lam, FIGURE13.params.gamma


def test_noise_free_halves_are_recovered_exactly():
    sc = replace(FIGURE13, noise=1e-12)
    dx, dz, xi, theta = sc.data(seed=0)
    _, xi90 = sc.truth()
    off = fit_offset(dx, dz, xi, theta, LAM, GAMMA, FIGURE13.noise)
    sep = fit_separation(dx, dz, xi, theta, LAM, GAMMA, FIGURE13.noise)
    assert off.converged and sep.converged
    # the encounter's own free motion made the data; the residue is the encounter's
    # interpolation between its output points and both integrators' tolerances (1e-8):
    # 1e-4 is far above both and far below the acceptance (0.01)
    assert off["offset"].value == pytest.approx(sc.offset, abs=1e-4)
    assert math.exp(sep["ln_xi90"].value) == pytest.approx(xi90, rel=1e-3)


def test_noisy_offset_within_the_acceptance():
    dx, dz, xi, theta = FIGURE13.data(seed=0)
    off = fit_offset(dx, dz, xi, theta, LAM, GAMMA, FIGURE13.noise)
    assert off.converged
    assert abs(off["offset"].value - FIGURE13.offset) < 0.01  # issue 8: Δŷ0 within 0.01


def test_too_few_points_are_refused():
    dx, dz, xi, theta = FIGURE13.data(seed=0)
    with pytest.raises(ValueError, match="upstream points"):
        fit_offset(dx, dz, np.zeros_like(xi), theta, LAM, GAMMA, 0.01)
    with pytest.raises(ValueError, match="sigma"):
        fit_separation(dx, dz, xi, theta, LAM, GAMMA, 0.0)
