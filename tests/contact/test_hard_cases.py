"""Each numerically delicate case of model.md is a run that terminates sensibly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model.contact import ContactParams, simulate
from model.contact.dynamics import Dynamics, Segment
from model.contact.hydro import Hydro
from tests.contact.helpers import FIG15, D, assert_sensible, params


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


def test_re_stick_event():
    """Slipping returns to rolling (R) where the slip velocity changes sign."""
    p = ContactParams(xi_L=0.04, xi_S=0.004, phi_L=D(30), gamma=-0.5, lam=0.3, mu_f=0.05,
                      closure="paper")
    result = simulate(p, D(5), 0.0)
    labels = result.events.label.tolist()
    assert "R" in labels
    assert_sensible(result)
    at = result.events[result.events.label == "R"].iloc[0]
    before = result.path[(result.path["T"] == at["T"]) & (result.path["mode"] == "slipping")]
    assert len(before) and abs(before.omega.iloc[0] * 1.3 - before.omega1.iloc[0]
                               - 0.3 * before.omega2.iloc[0]) < 1e-9  # v̂ = 0 there


def test_friction_paradox_leaves_the_bump():
    """μf = 1 on a pivot: past the roll/slip threshold neither rolling nor either slip is
    consistent (Painlevé-like); the free gap opens against the profile, so contact is
    lost (LC) with f_n dropping from a positive value to zero."""
    result = simulate(params(xi_L=0.02, mu_f=1.0), D(20), 0.0)
    assert result.status == "separated"
    assert_sensible(result)
    lc = result.events[result.events.label == "LC"].iloc[0]
    at = result.path[(result.path["T"] == lc["T"]) & (result.path.stage == "L")]
    assert at.f_n.iloc[0] > 0.1


@pytest.mark.parametrize("closure", ["paper", "consistent"])
@pytest.mark.parametrize("mu_f, lam, theta0, beta0", [
    (0.05, 0.3, 5, 0), (0.3, 3.0, 30, -10), (2.0, 1.0, 5, -10), (1.0, 1.0, 20, -5),
    (0.3, 0.3, 30, 0), (2.0, 3.0, 5, 0)])
def test_sweep_terminates_sensibly(closure, mu_f, lam, theta0, beta0):
    p = ContactParams(xi_L=0.04, xi_S=0.006, phi_L=D(30), gamma=0.02 / lam**2, lam=lam,
                      mu_f=mu_f, closure=closure)
    result = simulate(p, D(theta0), D(beta0))
    assert result.status == "separated"
    assert_sensible(result)


def test_crossing_skipped_inside_a_long_step_is_taken():
    """Regression: figure 15's parameters, θ0 = 30°, β0 = −ΦL/4 at rtol = 1e-5.  The
    pivot's path dips below ξS (the CSL of the reference run, θ = 0.776–0.855) and rises
    again within one solver step, so the step-end sign test missed the floor crossing;
    the slip exit located later in that step left the state inside the small bumps and
    L ↔ CSL chattered at one instant (a Zeno loop).  Now the skipped crossing is found
    on the dense output and taken: the same events as at tight tolerances."""
    p = ContactParams(xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25,
                      closure="paper")
    loose = simulate(p, math.pi / 6, -p.phi_L / 4, rtol=1e-5, atol=1e-8)
    tight = simulate(p, math.pi / 6, -p.phi_L / 4, rtol=1e-10, atol=1e-13)
    assert loose.status == "separated"
    assert loose.events.label.tolist() == tight.events.label.tolist()
    assert "CSL" in loose.events.label.tolist()
    # event angles at rtol 1e-5 against 1e-10: measured ≤ 3e-5 rad; 10× rtol as margin
    np.testing.assert_allclose(loose.events.theta, tight.events.theta, rtol=0.0, atol=1e-4)
    assert_sensible(loose)


def test_a_bump_that_would_pull_at_the_start_is_not_a_contact():
    """Figure 15's parameters at θ0 = 70°, β0 = −ΦL/4: the tallest bump (at β0) would
    pull if pivoted on (f_n < 0), so the pair starts free at its gap (IC → NC), not
    with a stage-L row of negative f_n and an immediate lift-off."""
    p = params(FIG15)
    theta0, beta0 = D(70), -p.phi_L / 4
    dyn = Dynamics(p, Hydro(p))
    y = np.array([theta0, beta0, math.log(p.profile(beta0)), 0.0, 0.0])
    pivot = dyn.choose_mode(Segment("L", bumps=(0,)), y)
    assert dyn.solution(pivot, y).f_n < 0.0  # the case is what it claims to be
    result = simulate(p, theta0, beta0)
    assert result.events.to_stage.iloc[0] == "NC" and result.path.stage.iloc[0] == "NC"
    assert "LC" not in result.events.label.iloc[:2].tolist()
    assert_sensible(result)
    # the same as starting free at that gap (the xi0 branch): identical after IC
    free = simulate(p, theta0, beta0, xi0=p.profile(beta0))
    cols = ["label", "T", "theta", "beta1", "xi", "to_stage"]
    assert result.events[cols].iloc[1:].equals(free.events[cols].iloc[1:])


@pytest.mark.parametrize("closure", ["paper", "consistent"])
def test_starts_are_sensible_at_large_theta0(closure):
    """Every start of a (θ0, β0) grid at large θ0, where pulling bumps occur, including
    the C2L tie at β0 = −ΦL/2, is compressive from the first row on."""
    p = params(FIG15, closure=closure)
    for theta0 in (D(50), D(70), D(85)):
        for frac in (0.0, -0.25, -0.5, -0.75, -1.0):
            result = simulate(p, theta0, frac * p.phi_L)
            assert result.status == "separated"
            assert_sensible(result)
