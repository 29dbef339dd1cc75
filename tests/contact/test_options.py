"""simulate's options: continuing past θ = π/2 (theta_end) and record=False or "state"."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sedtrack.model.contact import simulate
from sedtrack.model.contact.simulate import GAP_COLUMNS, STATE_COLUMNS
from tests.contact.helpers import FIG4, D, assert_sensible, params

FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25)


def test_default_end_is_half_pi():
    result = simulate(params(), D(10), 0.0)
    assert result.events.label.iloc[-1] == "END"
    assert result.events.theta.iloc[-1] == pytest.approx(math.pi / 2, abs=1e-12)
    assert result.path.theta.max() <= math.pi / 2 + 1e-12


def test_theta_end_inside_the_range_stops_there():
    result = simulate(params(), D(10), 0.0, theta_end=D(40))
    assert result.status == "separated"
    assert result.events.theta.iloc[-1] == pytest.approx(D(40), abs=1e-12)


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_events_before_half_pi_do_not_depend_on_theta_end(closure):
    """The same dynamics up to π/2: running on to π changes only the solver steps,
    so the events agree to the solver tolerance (rtol 1e-8; 1e-6 rad as margin)."""
    p = params(FIG15, closure=closure)
    short = simulate(p, D(20), -p.phi_L / 4)
    long = simulate(p, D(20), -p.phi_L / 4, theta_end=math.pi)
    before = long.events[long.events.theta < math.pi / 2]
    assert before.label.tolist() == short.events.label.tolist()[:-1]
    np.testing.assert_allclose(before.theta, short.events.theta.iloc[:-1], atol=1e-6)


def test_small_bumps_let_go_exactly_at_half_pi():
    """Single-scale roughness: in CS the normal force is P cosθ (b = q = 0 in (2.32)),
    so past π/2 the only exit is lift-off (LC) at θ = π/2 itself; the
    pair is then free at ξS, its envelope, and the run ends just after."""
    p = params(xi_L=None, phi_L=None)
    result = simulate(p, D(10), 0.0, theta_end=math.pi)
    labels = result.events.label.tolist()
    assert labels[-2:] == ["LC", "END"]
    lc = result.events[result.events.label == "LC"].iloc[0]
    assert lc.from_stage == "CS" and lc.theta == pytest.approx(math.pi / 2, abs=1e-9)
    assert result.path.xi.iloc[-1] >= p.xi_S and result.path.stage.iloc[-1] == "NC"
    assert_sensible(result)


@pytest.mark.parametrize("closure", ["paper", "consistent"])
@pytest.mark.parametrize("theta0, beta0", [(3, 0.0), (20, -0.25), (50, -0.5), (70, -1.0)])
def test_contact_ends_past_half_pi(closure, theta0, beta0):
    """Past π/2 gravity pulls the spheres apart (P cosθ < 0): every run leaves contact
    and ends free at the bump envelope ξL, physically sensible all the way; the gap
    opens after the last contact once past π/2 (d ln ξ/dT ∝ −cosθ)."""
    p = params(FIG15, closure=closure)
    result = simulate(p, D(theta0), beta0 * p.phi_L, theta_end=math.pi)
    assert result.status == "separated"
    end = result.events.iloc[-1]
    assert end.label == "END" and end.from_stage == "NC" and end.theta > math.pi / 2
    assert end.xi == pytest.approx(p.xi_L, rel=1e-9)
    path = result.path
    assert path.theta.max() < math.pi and np.all(np.diff(path.theta) >= 0.0)
    tail = path[(path["T"] >= result.events["T"].iloc[-2]) & (path.theta >= math.pi / 2)]
    assert np.all(np.diff(tail.xi) >= -1e-16)  # the LC row: rounding of exp(ln ξ) ≈ 7e-18
    late = path[path.theta > math.pi / 2]
    contact = late.stage != "NC"
    assert np.all(late.f_n[contact] >= -1e-8)  # tolerance as in helpers.assert_sensible
    assert np.all(np.abs(late.f_t) <= p.mu_f * late.f_n + 1e-8)


def test_bad_theta_end():
    for bad in (D(5), math.pi + 1e-9, math.nan):
        with pytest.raises(ValueError, match="theta_end"):
            simulate(params(), D(10), 0.0, theta_end=bad)


@pytest.mark.parametrize("kw", [dict(), dict(theta_end=math.pi)])
def test_record_false_is_bit_identical(kw):
    """record=False keeps the output points and reads T, θ, ξ off the same states."""
    p = params(FIG4)
    full = simulate(p, D(10), 0.0, **kw)
    gap = simulate(p, D(10), 0.0, record=False, **kw)
    assert list(gap.path.columns) == list(GAP_COLUMNS)
    for col in GAP_COLUMNS:
        np.testing.assert_array_equal(gap.path[col], full.path[col])
    np.testing.assert_array_equal(gap.events.theta, full.events.theta)
    assert gap.events.label.tolist() == full.events.label.tolist()


@pytest.mark.parametrize("closure", ["paper", "consistent"])
@pytest.mark.parametrize("beta0", [0.0, D(-20), D(-40)])
def test_record_state_is_bit_identical(closure, beta0):
    """record="state" keeps the output points and reads its columns off the same states
    as the full path (the rotations fit reads θ, φ1, φ2 from it)."""
    p = params(FIG4, closure=closure)
    full = simulate(p, D(10), beta0)
    state = simulate(p, D(10), beta0, record="state")
    assert list(state.path.columns) == list(STATE_COLUMNS)
    for col in STATE_COLUMNS:
        np.testing.assert_array_equal(state.path[col], full.path[col])
    assert state.events.equals(full.events)
    assert state.status == full.status


def test_bad_record():
    with pytest.raises(ValueError, match="record"):
        simulate(params(FIG4), D(10), 0.0, record="angles")
