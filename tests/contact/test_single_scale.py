"""Small bumps alone (the single-scale roll/slip model of Davis 1992) against an
independent quadrature of its closed-form rates: a different code path (printed k's,
closed-form forces, scipy quad in θ) from the simulator (k map, linear solves,
solve_ivp in T with located events)."""

from __future__ import annotations

import math

import pytest
from scipy.integrate import quad

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.hydrodynamics import mobility_functions, near_contact_constants
from tests.contact import oracles
from tests.contact.helpers import assert_sensible


def closed_form_rates(lam, gamma, xi_s, mu):
    """ω, ω1, ω2 as functions of θ: rolling below θs (f_t = α1 sinθ/α2), slipping above
    (f_t = μf C cosθ); b = 0 on the small bumps."""
    k = oracles.k_printed(mobility_functions(lam, 2.0 + xi_s), lam, gamma)
    a = oracles.alphas(k, lam)
    c = oracles.big_c(lam, gamma, near_contact_constants(lam, gamma).L1)
    theta_s = oracles.theta_slip_small(a, lam, gamma, near_contact_constants(lam, gamma).L1, mu)

    def f_t(theta):
        if theta < theta_s:
            return a.a1 * math.sin(theta) / a.a2
        return mu * c * math.cos(theta)

    def rate(i):
        return lambda th: k[i, 0] * math.sin(th) + k[i, 1] * f_t(th)

    return rate(2), rate(0), rate(1), theta_s


@pytest.mark.parametrize("lam, gamma, xi_s, mu", [(1.0, 0.02, 0.012, 0.15), (0.5, 0.4, 0.005, 0.3)])
def test_single_scale_against_quadrature(lam, gamma, xi_s, mu):
    p = ContactParams(
        xi_L=None, xi_S=xi_s, phi_L=None, gamma=gamma, lam=lam, mu_f=mu, closure="paper"
    )
    theta0 = math.radians(5.0)
    result = simulate(p, theta0, 0.0)
    assert_sensible(result)
    omega, omega1, omega2, theta_s = closed_form_rates(lam, gamma, xi_s, mu)
    pieces = [(theta0, theta_s), (theta_s, math.pi / 2)]
    T = sum(quad(lambda th: 1 / omega(th), a, b, epsrel=1e-12)[0] for a, b in pieces)
    phi1 = sum(quad(lambda th: omega1(th) / omega(th), a, b, epsrel=1e-12)[0] for a, b in pieces)
    phi2 = sum(quad(lambda th: omega2(th) / omega(th), a, b, epsrel=1e-12)[0] for a, b in pieces)
    end = result.path.iloc[-1]
    # solve_ivp rtol 1e-8 over ~10 steps and 1e-9 interpolation in the mobility table:
    # 1e-6 relative leaves a margin of ~100
    assert math.isclose(end["T"], T, rel_tol=1e-6)
    assert math.isclose(end["phi1"], phi1, rel_tol=1e-6, abs_tol=1e-8)
    assert math.isclose(end["phi2"], phi2, rel_tol=1e-6)
    assert math.isclose(
        result.events.theta[result.events.label == "S"].iloc[0], theta_s, rel_tol=1e-7
    )
