"""Each numerically delicate case of model.md is a run that terminates sensibly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model.contact import ContactParams, simulate
from tests.contact.helpers import D, assert_sensible, params


def test_theta0_zero_is_a_fixed_point():
    result = simulate(params(), 0.0, 0.0)
    assert result.status == "fixed point"
    assert result.events.label.tolist() == ["IC"]


def test_tiny_theta0_separates():
    result = simulate(params(), 1e-6, 0.0)
    assert result.status == "separated"
    assert_sensible(result)


def test_theta_close_to_half_pi():
    result = simulate(params(), math.pi / 2 - 1e-6, 0.0)
    assert result.status == "separated" and len(result.events) <= 3  # IC, maybe LC, END
    assert_sensible(result)


def test_csl_with_a_bump_barely_taller_than_the_small_ones():
    """β1 → 0 in CSL: f_n^L ∝ sinθ/β1 while b stays finite (solved for b)."""
    result = simulate(params(xi_L=0.008 * (1 + 1e-3), phi_L=D(10)), D(10), 0.0)
    assert result.status == "separated"
    assert_sensible(result, max_per_degree=12)
    assert np.all(np.isfinite(result.path.f_n))


def test_reduction_to_single_scale_as_xi_L_tends_to_xi_S():
    """ξL → ξS: the two-scale encounter tends to the single-scale one (Davis 1992)."""
    single = simulate(params(xi_L=None, phi_L=None), D(10), 0.0)
    t_single = single.path["T"].iloc[-1]
    gaps = []
    for excess in (1e-2, 1e-3, 1e-4):
        result = simulate(params(xi_L=0.008 * (1 + excess), phi_L=D(30)), D(10), D(-15))
        assert_sensible(result)
        gaps.append(abs(result.path["T"].iloc[-1] - t_single) / t_single)
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 1e-2


def test_exponential_approach_in_nc_reaches_the_small_bumps():
    """ξ → ξS without contact: ln ξ is integrated, so the approach is resolved."""
    p = params(xi_L=None, phi_L=None)
    result = simulate(p, D(10), 0.0, xi0=p.xi_S * (1 + 1e-9))
    assert result.events.label.tolist()[:2] == ["IC", "CS"]
    far = simulate(p, D(10), 0.0, xi0=0.5)
    assert "CS" in far.events.label.values
    assert_sensible(far)


def test_smooth_spheres_never_touch():
    p = ContactParams(xi_L=None, xi_S=None, phi_L=None, gamma=0.02, lam=1.0, mu_f=0.15)
    result = simulate(p, D(10), 0.0, xi0=0.05)
    assert result.events.label.tolist() == ["IC", "END"]
    assert set(result.path.stage) == {"NC"} and result.path.xi.iloc[-1] > 0
    with pytest.raises(ValueError, match="xi0"):
        simulate(p, D(10), 0.0)


@pytest.mark.parametrize("factor", [1 - 1e-6, 1.0, 1 + 1e-6])
def test_phi_L_at_and_around_its_minimum(factor):
    p = params()
    result = simulate(p.with_(phi_L=p.phi_L_min * factor), D(10), 0.0)
    assert result.status == "separated"
    assert_sensible(result)


@pytest.mark.parametrize("beta0", [0.0, -1.0, -0.5])  # in units of ΦL
def test_beta0_at_the_ends_and_the_middle(beta0):
    for spacing in (D(30), D(24)):  # CS between bumps, and C2L at the start for -ΦL/2
        result = simulate(params(phi_L=spacing), D(10), beta0 * spacing)
        assert result.status == "separated"
        assert_sensible(result)


def test_start_exactly_at_the_slip_threshold():
    """Chattering at a threshold: starting on the roll/slip boundary must progress."""
    p = params(xi_L=None, phi_L=None)
    theta_s = simulate(p, D(5), 0.0).events.query("label == 'S'").theta.iloc[0]
    result = simulate(p, theta_s, 0.0)
    assert result.status == "separated" and len(result.events) <= 3
    assert_sensible(result)


def test_entry_exactly_at_a_cs_csl_threshold():
    """CS entry with the approaching bump right at the gap (β0 = βS − ΦL): progresses."""
    p = params()
    result = simulate(p, D(10), p.beta_gap - p.phi_L)
    assert result.status == "separated"
    assert_sensible(result)


@pytest.mark.parametrize("changes", [
    dict(lam=0.1, gamma=0.5), dict(lam=10.0, gamma=0.002), dict(gamma=0.0),
    dict(gamma=0.999), dict(mu_f=0.0), dict(mu_f=1e-6), dict(mu_f=10.0),
])
def test_extreme_parameters(changes):
    result = simulate(params(**changes), D(10), 0.0)
    assert result.status == "separated"
    assert_sensible(result)


def test_bad_initial_conditions():
    with pytest.raises(ValueError, match="theta0"):
        simulate(params(), D(95), 0.0)
    with pytest.raises(ValueError, match="beta0"):
        simulate(params(), D(10), D(5))
    with pytest.raises(ValueError, match="xi0"):
        simulate(params(), D(10), 0.0, xi0=0.01)  # inside the bump at β0 = 0
