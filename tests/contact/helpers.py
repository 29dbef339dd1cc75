"""Shared checks for contact-model tests: the figure parameters and "physically sensible"."""

from __future__ import annotations

import math

import numpy as np

from sedtrack.model.contact import ContactParams

D = math.radians

#: Figure 6 (and 7-12 unless changed): ξL, ξS, ΦL, γ, λ, μf of §4.2.
FIG6 = dict(xi_L=0.036, xi_S=0.008, phi_L=D(30), gamma=0.02, lam=1.0, mu_f=0.15)
#: Figure 4 (§4.1).
FIG4 = dict(xi_L=0.06, xi_S=0.012, phi_L=D(45), gamma=0.02, lam=1.0, mu_f=0.15)
#: Figure 15 (§5, the parameters fitted to the experiments).
FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25)


def params(base=FIG6, closure="paper", **changes) -> ContactParams:
    return ContactParams(**{**base, **changes}, closure=closure)


def first(events, label):
    """θ (degrees) of the first event with this label, or None."""
    rows = events[events.label == label]
    return math.degrees(rows.theta.iloc[0]) if len(rows) else None


def assert_sensible(result, max_per_degree=8):
    """docs/model.md's "physically sensible": compressive contacts inside the friction cone,
    ξ ≥ ξS in contact, continuous θ, φ1, φ2, and a bounded number of events per degree.

    Tolerances: guards are located to round-off and a guard starting at zero is
    shifted by 1e-10 of its scale (events.TOL), so forces may dip to about -1e-10 of
    the normal-load scale C ≈ 0.5; 1e-8 absolute leaves a margin of 100.
    """
    p, path = result.params, result.path
    contact = path.stage != "NC"
    tol = 1e-8
    fa, fb = path.f_n_A.to_numpy(), path.f_n_B.to_numpy()
    assert np.all(path.f_n[contact] >= -tol)
    assert np.all(fa[contact] >= -tol)
    assert np.all(np.nan_to_num(fb, nan=0.0)[contact] >= -tol)
    assert np.all(np.abs(path.f_t) <= p.mu_f * path.f_n + tol)
    # a guard shifted by TOL = 1e-10 rad in β lets ξ dip by 2β·TOL/(κλ) below ξS
    assert np.all(path.xi[contact] >= p.floor - 1e-10)
    assert np.all(path.xi > 0)
    t = path["T"].to_numpy()
    assert np.all(np.diff(t) >= 0)
    same = np.flatnonzero(np.diff(t) == 0)  # each transition appears twice: no jump there
    for col in ("theta", "phi1", "phi2"):
        values = path[col].to_numpy()
        assert np.all(np.isfinite(values))
        assert np.all(np.abs(values[same + 1] - values[same]) <= 1e-12), col
    theta = np.degrees(result.events.theta.to_numpy())
    for t in theta:
        assert np.sum(np.abs(theta - t) < 0.5) <= max_per_degree
