"""Motion without contact, eqs. (2.8)–(2.15), from far apart to contact and back.

State y = (u, θ, φ1, φ2, x2, z2): u = ln ξ (ξ = s − 2; ln ξ keeps the exponential
approach near contact resolved, eq. 2.12 with L = L1ξ + …), θ the angle of the line of
centres from gravity, φi = ∫ω̂i dT and (x2, z2) the lab position of the light sphere
over a1.  With r̂ = (1+λ)s/2 the centre distance over a1 and the velocities of
:func:`sedtrack.model.encounter.lab_frame.pair_velocities`,

    ds/dT = 2(û2r − û1r)/(1+λ) = −2(1−λ²γ)L cosθ/(1+λ)          (2.12, 2.13)
    dθ/dT = (û1θ − û2θ)/r̂   = 2(1−λ²γ)M sinθ/((1+λ)s)          (2.14, 2.15)

with the full mobility functions (the relative trajectory far from contact has no
leading-order form; the closures differ only near contact, inside the contact model).

Along such a trajectory the horizontal distance ρ = s sinθ (in (a1+a2)/2) obeys
d ln ρ/ds = (1 − M/L)/s, so the offset far upstream, ρ∞, and ρ at a finite s are
related by ln ρ(s) = ln ρ∞ + ∫_s^∞ (M/L − 1) ds'/s' (:func:`tail_factor`); this sets
the start at a finite distance for a given far-field offset, and its symmetry in the
sign of cosθ is the fore–aft symmetry of smooth spheres (Batchelor 1982).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..hydrodynamics.fast import fast_mobility
from ..hydrodynamics.relative import combine
from .lab_frame import lab_velocity, pair_velocities

U, THETA, PHI1, PHI2, X2, Z2 = range(6)
#: Gauss–Legendre nodes of the tail quadrature in x = 2/s (the integrand is analytic).
TAIL_NODES = 48
#: Output points per accepted solver step.
SUBSTEPS = 8


def relative_mobilities(lam: float, gamma: float, s) -> tuple[np.ndarray, np.ndarray]:
    """(L, M) of eqs. (2.13)–(2.14) from the fast interpolants (``s`` an array)."""
    v = dict(
        zip(
            ("x11a", "x12a", "x22a", "y11a", "y12a", "y22a"),
            fast_mobility(lam).values(np.asarray(s, dtype=float))[:6],
            strict=True,
        )
    )
    return (
        combine(lam, gamma, v["x11a"], v["x12a"], v["x22a"]),
        combine(lam, gamma, v["y11a"], v["y12a"], v["y22a"]),
    )


def tail_factor(lam: float, gamma: float, s: float) -> float:
    """ρ(s)/ρ∞ = exp ∫_s^∞ (M/L − 1) ds'/s' for a free trajectory (module docstring)."""
    nodes, weights = np.polynomial.legendre.leggauss(TAIL_NODES)
    x0 = 2.0 / s
    x = 0.5 * x0 * (nodes + 1.0)
    big_l, big_m = relative_mobilities(lam, gamma, 2.0 / x)
    return math.exp(0.5 * x0 * float(np.sum(weights * (big_m / big_l - 1.0) / x)))


def rates(lam: float, gamma: float, y: np.ndarray) -> np.ndarray:
    """dy/dT without contact (module docstring)."""
    xi = math.exp(y[U])
    s, theta = 2.0 + xi, y[THETA]
    u1r, u1t, u2r, u2t, w1, w2 = pair_velocities(lam, gamma, s, theta)
    r_hat = 0.5 * (1.0 + lam) * s
    vx, vz = lab_velocity(u2r, u2t, theta)
    return np.array([2.0 * (u2r - u1r) / ((1.0 + lam) * xi), (u1t - u2t) / r_hat, w1, w2, vx, vz])


def integrate(
    lam: float,
    gamma: float,
    y0: np.ndarray,
    t0: float,
    events: list,
    t_max: float,
    rtol: float = 1e-9,
    atol: float = 1e-12,
):
    """Integrate free motion from (t0, y0) until a terminal event or ``t_max``.

    Returns ``(T, Y, hit)``: output times, states (rows) and the index of the event
    that stopped it (None at ``t_max``).
    """
    sol = solve_ivp(
        lambda _t, y: rates(lam, gamma, y),
        (t0, t_max),
        y0,
        method="DOP853",
        rtol=rtol,
        atol=atol,
        events=events,
        dense_output=True,
    )
    if sol.status == -1:
        raise RuntimeError(f"free motion failed: {sol.message}")
    ts = sol.t
    fine = np.linspace(0.0, 1.0, SUBSTEPS + 1)[:-1]
    grid = (
        np.concatenate(
            [a + (b - a) * fine for a, b in zip(ts[:-1], ts[1:], strict=True)] + [ts[-1:]]
        )
        if len(ts) > 1
        else ts
    )
    ys = sol.sol(grid).T if len(ts) > 1 else sol.y.T
    ys[-1] = sol.y[:, -1]
    hit = None
    if sol.status == 1:
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
    return grid, ys, hit


def event(fun, direction: float):
    """A terminal ``solve_ivp`` event from ``fun(y)``."""

    def g(_t, y):
        return fun(y)

    g.terminal = True
    g.direction = direction
    return g
