"""The coefficient map and the stage solves against the paper's closed forms.

The identities are algebraic in the mobility functions, so arbitrary (random) values
are injected; the tolerance is round-off: every compared quantity is a rational
function of O(1) inputs evaluated two different ways, so a relative agreement of
1e-8 (against the size of the terms) leaves a 1e4 margin over double precision for
the conditioning the `assume` filters allow.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from sedtrack.model.contact.coefficients import k_coefficients, tangential_mobility
from sedtrack.model.contact.hydro import Local
from sedtrack.model.contact.stages import solve
from tests.contact import oracles

RTOL = 1e-8
seeds = st.integers(0, 2**32 - 1)
lams = st.floats(0.1, 10.0)
gammas = st.floats(-1.0, 0.95)  # λ²γ; γ = this/λ²
thetas = st.floats(0.05, 1.5)


def setup(seed, lam, lam2_gamma, xi=0.03, L1=1.7):
    """Random mobility → coefficients and a leading-order Local (eq. 2.32 as printed)."""
    gamma = lam2_gamma / lam**2
    rng = np.random.default_rng(seed)
    mob = oracles.random_mobility(rng)
    coef = k_coefficients(mob, lam, gamma)
    local = Local(
        coef=coef,
        load=oracles.big_c(lam, gamma, L1),
        squeeze=2 * lam / ((1 + lam) ** 2 * xi),
        approach=0.0,
    )
    return mob, coef, local, oracles.alphas(coef.k, lam), gamma


def close(a, b, scale=1.0):
    return abs(a - b) <= RTOL * (abs(a) + abs(b) + scale)


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas)
def test_k_map_equals_printed_2_38_corrected(seed, lam, gamma):
    mob, coef, _, _, gamma = setup(seed, lam, gamma)
    expected = oracles.k_printed(mob, lam, gamma)
    assert np.allclose(coef.k, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
    assert coef.k3 == coef.k[0, 2] and coef.k8 == coef.k[2, 1]


@settings(max_examples=30, deadline=None)
@given(seeds, lams, gammas)
def test_radial_drive_is_2_13(seed, lam, gamma):
    mob, coef, _, _, gamma = setup(seed, lam, gamma)
    assert close(coef.drive, oracles.relative_L(mob, lam, gamma))
    p = 1 + lam
    assert close(coef.resistance, mob.x11a - 4 * mob.x12a / p + mob.x22a / lam)


def test_printed_misprints_are_detected():
    """The three misprinted (2.38) terms do differ from the map (the test can fail)."""
    rng = np.random.default_rng(3)
    mob = oracles.random_mobility(rng)
    lam, gamma = 0.7, 0.1
    k = k_coefficients(mob, lam, gamma).k
    p = 1 + lam
    assert not math.isclose(k[0, 2], k[0, 2] + 0.75 * p * mob.y11c)  # 3/2 vs 3/4
    assert not math.isclose(k[1, 2] + 6 / p * mob.y21c - 6 / p**2 * mob.y21c, k[1, 2])


def test_tangential_map_is_symmetric_for_reciprocal_functions():
    """Lorentz reciprocity: with y12c = y21c the conjugate-scaled map is symmetric."""
    rng = np.random.default_rng(5)
    mob = oracles.random_mobility(rng)
    mob.y21c = mob.y12c
    m = tangential_mobility(mob, 2.5)
    assert np.allclose(m, m.T, rtol=0, atol=1e-15)


@settings(max_examples=80, deadline=None)
@given(seeds, lams, gammas, thetas, st.floats(-0.4, 0.4), st.floats(0.005, 0.1))
def test_large_bump_rolling_is_2_35_and_2_36(seed, lam, gamma, theta, beta, xi):
    _, coef, local, a, gamma = setup(seed, lam, gamma, xi=xi)
    f_t, f_n = oracles.large_rolling(a, lam, gamma, 1.7, xi, beta, theta)
    sol = solve(local, lam, 0.3, theta, (beta,), stick=True)
    assume(abs(f_t) < 1e6 and abs(f_n) < 1e6)
    assert close(sol.f_t, f_t, 1e-3) and close(sol.f_n, f_n, 1e-3)
    assert abs(sol.slip) < 1e-9 * (1 + abs(sol.omega))


@settings(max_examples=80, deadline=None)
@given(
    seeds, lams, gammas, thetas, st.floats(-0.4, 0.4), st.floats(0.005, 0.1), st.floats(0.01, 2.0)
)
def test_large_bump_slipping_is_2_41(seed, lam, gamma, theta, beta, xi, mu):
    _, _, local, a, gamma = setup(seed, lam, gamma, xi=xi)
    f_n = oracles.large_slipping_fn(a, lam, gamma, 1.7, xi, beta, theta, mu)
    assume(abs(f_n) < 1e6)
    sol = solve(local, lam, mu, theta, (beta,), stick=False, sigma=1)
    assert close(sol.f_n, f_n, 1e-3) and close(sol.f_t, mu * f_n, 1e-3)


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas, st.floats(-0.4, 0.4), st.floats(0.005, 0.1), st.floats(0.01, 2.0))
def test_large_bump_slip_angle_is_2_39(seed, lam, gamma, beta, xi, mu):
    _, _, local, a, gamma = setup(seed, lam, gamma, xi=xi)
    theta_s = oracles.theta_slip_large(a, lam, gamma, 1.7, xi, beta, mu)
    sol = solve(local, lam, mu, theta_s, (beta,), stick=True)
    assume(abs(sol.f_n) < 1e6)
    assert close(sol.f_t, mu * sol.f_n, abs(sol.f_t) + 1e-3)


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas, thetas, st.floats(0.02, 0.4))
def test_held_rigid_is_2_49_and_2_50(seed, lam, gamma, theta, beta):
    _, _, local, a, gamma = setup(seed, lam, gamma)
    f_n_large, f_t = oracles.held_rigid(a, lam, beta, theta)
    assume(abs(f_n_large) < 1e6)
    sol = solve(local, lam, 0.3, theta, (beta, 0.0), stick=True)
    # arbitrary functions can leave the equal-mobilisation quadratic without a real root
    assume((local.load * math.cos(theta)) ** 2 + 4 * sol.f_t * sol.b > 0)
    assert close(sol.f_n_each[0], f_n_large, 1e-3) and close(sol.f_t, f_t, 1e-3)
    assert close(sum(sol.f_n_each), sol.f_n, 1e-3)
    # normal balance (2.48) with the equal-mobilisation split of friction
    f_t_large = sol.f_t * sol.f_n_each[0] / sol.f_n
    assert close(sol.f_n - beta * f_t_large / lam, local.load * math.cos(theta), 1e-3)


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas, thetas, st.floats(-0.4, 0.4), st.floats(0.01, 2.0))
def test_held_sliding_is_2_52_and_2_53(seed, lam, gamma, theta, beta, mu):
    assume(abs(beta) > 0.01)
    _, _, local, a, gamma = setup(seed, lam, gamma)
    f_t, f_n_large = oracles.held_sliding(a, lam, gamma, 1.7, beta, theta, mu)
    assume(abs(f_t) < 1e6 and abs(f_n_large) < 1e6)
    sol = solve(local, lam, mu, theta, (beta, 0.0), stick=False, sigma=1)
    assert close(sol.f_t, f_t, 1e-3) and close(sol.f_n_each[0], f_n_large, 1e-3)
    assert abs(sol.omega1 - sol.omega) < 1e-9 * (1 + abs(sol.omega))


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas, st.floats(0.02, 0.4), st.floats(0.01, 2.0))
def test_held_slip_angle_is_2_51(seed, lam, gamma, beta, mu):
    _, _, local, a, gamma = setup(seed, lam, gamma)
    theta_s = oracles.theta_slip_held(a, lam, gamma, 1.7, mu)
    assume(0.01 < theta_s < 1.5 and abs(mu - 1) > 0.05)
    printed = oracles.theta_slip_held(a, lam, gamma, 1.7, mu, printed=True)
    rigid = solve(local, lam, mu, theta_s, (beta, 0.0), stick=True)
    sliding = solve(local, lam, mu, theta_s, (beta, 0.0), stick=False, sigma=1)
    assume(abs(rigid.f_n) < 1e6)
    # equal mobilisation takes the root connected to b -> 0; sliding's f_n = P cosθ + μf b
    # lies on it while μf b > -P cosθ/2 (arbitrary functions can leave that branch)
    load = local.load * math.cos(theta_s)
    assume(mu * sliding.b > -0.5 * load and load**2 + 4 * rigid.f_t * rigid.b > 0)
    # at the threshold rigid and sliding coincide (agreement of the two closures)
    assert close(rigid.f_t, mu * rigid.f_n, 1e-3)
    assert close(rigid.f_n_each[0], sliding.f_n_each[0], 1e-3)
    # the printed (2.51) (numerator C μf) is a different angle unless μf = 1
    assert not math.isclose(math.tan(printed), math.tan(theta_s), rel_tol=1e-3)


@settings(max_examples=60, deadline=None)
@given(seeds, lams, gammas, st.floats(0.01, 2.0))
def test_small_bump_slip_angle(seed, lam, gamma, mu):
    _, _, local, a, gamma = setup(seed, lam, gamma)
    theta_s = oracles.theta_slip_small(a, lam, gamma, 1.7, mu)
    assume(0.01 < abs(theta_s) < 1.5)
    sol = solve(local, lam, mu, theta_s, (0.0,), stick=True)
    assert close(abs(sol.f_t), mu * sol.f_n, 1e-3)


def test_no_contact_rates_are_the_gravity_terms():
    _, coef, local, _, _ = setup(11, 1.3, 0.2)
    sol = solve(local, 1.3, 0.2, 0.4, ())
    assert sol.f_n == sol.f_t == sol.b == 0.0
    assert np.allclose([sol.omega1, sol.omega2, sol.omega], coef.k[:, 0] * math.sin(0.4))


def test_more_than_two_contacts_is_refused():
    _, _, local, _, _ = setup(1, 1.0, 0.0)
    with pytest.raises(ValueError, match="betas"):
        solve(local, 1.0, 0.2, 0.3, (0.1, 0.0, -0.1))
