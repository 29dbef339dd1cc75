"""Each numerically delicate case of docs/model.md is a run that terminates sensibly."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sedtrack.model.hydrodynamics as hydrodynamics
from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact.dynamics import Dynamics, Segment
from sedtrack.model.contact.hydro import Hydro
from tests.contact import oracles
from tests.contact.helpers import FIG15, D, assert_sensible, params

#: A reported case: figure 4's small bumps, ΦL = 45°, a lower large bump and μf.
REVERSAL = dict(
    xi_L=0.044642066951629, xi_S=0.012, phi_L=D(45), gamma=0.02, lam=1.0, mu_f=0.17366835387913815
)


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


@pytest.mark.parametrize(
    "changes",
    [
        dict(lam=0.1, gamma=0.5),
        dict(lam=10.0, gamma=0.002),
        dict(gamma=0.0),
        dict(gamma=0.999),
        dict(mu_f=0.0),
        dict(mu_f=1e-6),
        dict(mu_f=10.0),
    ],
)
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
    p = ContactParams(
        xi_L=0.04, xi_S=0.004, phi_L=D(30), gamma=-0.5, lam=0.3, mu_f=0.05, closure="paper"
    )
    result = simulate(p, D(5), 0.0)
    labels = result.events.label.tolist()
    assert "R" in labels
    assert_sensible(result)
    at = result.events[result.events.label == "R"].iloc[0]
    before = result.path[(result.path["T"] == at["T"]) & (result.path["mode"] == "slipping")]
    assert (
        len(before)
        and abs(before.omega.iloc[0] * 1.3 - before.omega1.iloc[0] - 0.3 * before.omega2.iloc[0])
        < 1e-9
    )  # v̂ = 0 there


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
@pytest.mark.parametrize(
    "mu_f, lam, theta0, beta0",
    [
        (0.05, 0.3, 5, 0),
        (0.3, 3.0, 30, -10),
        (2.0, 1.0, 5, -10),
        (1.0, 1.0, 20, -5),
        (0.3, 0.3, 30, 0),
        (2.0, 3.0, 5, 0),
    ],
)
def test_sweep_terminates_sensibly(closure, mu_f, lam, theta0, beta0):
    p = ContactParams(
        xi_L=0.04, xi_S=0.006, phi_L=D(30), gamma=0.02 / lam**2, lam=lam, mu_f=mu_f, closure=closure
    )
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
    p = ContactParams(
        xi_L=0.036, xi_S=0.0057, phi_L=D(29), gamma=0.02, lam=1.0, mu_f=0.25, closure="paper"
    )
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


def test_slipping_on_a_pivot_turns_the_line_of_centres_back():
    """θ0 = 0.0106 rad, β0 = −0.625 (REVERSAL): θ falls by ~6e-4 rad in stage L.  Physical.

    The pivot is bump 1 at β1 = β0 + ΦL ≈ +9.2°, ahead of the line of centres.  By (2.21)
    its normal force pushes the heavy sphere back along −e_θ (−F_n sinβ2) and by (2.29)
    ω = k7 sinθ + k8 f_t + k9 β1 f_n/λ: the contact terms are ∝ cosθ, not ∝ sinθ.  Rolling
    cancels them at θ = 0 exactly (ω = 0 there from (2.35)-(2.36)), but needs |f_t|/f_n ≈
    0.25 > μf; so the pair slips almost at once (S), friction is capped at μf f_n, and
    the uncancelled lever turns θ back.  Checked here independently of the stage solve:
    (2.41) for f_n and (2.29) with the printed, corrected k's (2.38), from the reference
    mobility functions (not the fast interpolants the run uses).
    """
    p = ContactParams(**REVERSAL, closure="paper")
    result = simulate(p, 0.0106, -0.625)
    assert_sensible(result)
    stage_l = result.path[result.path.stage == "L"].iloc[: result.path.stage.ne("L").argmax()]
    assert stage_l.theta.max() - stage_l.theta.iloc[-1] > 1e-4  # the reported decrease
    rolling = stage_l[stage_l["mode"] == "rolling"]
    assert len(rolling) and np.all(rolling.omega > 0)  # only slipping turns it back
    row = stage_l.loc[stage_l.omega.idxmin()]
    assert row["mode"] == "slipping" and row.omega < 0
    lam, gamma, beta, xi, theta = p.lam, p.gamma, row.beta1 + p.phi_L, row.xi, row.theta
    k = oracles.k_printed(hydrodynamics.mobility_functions(lam, 2 + xi), lam, gamma)
    a = oracles.alphas(k, lam)
    L1 = hydrodynamics.near_contact_constants(lam, gamma).L1
    # the oracles carry the printed squeeze q ∝ β/ξ (κ_q = 1); the paper closure's
    # profile squeeze is q ∝ β/(κξ), and ξ enters (2.35), (2.36), (2.41) only through q
    xi_q = p.kappa * xi
    mu = math.copysign(p.mu_f, row.f_t)  # f_t = σ μf f_n, σ = −1 here
    f_n = oracles.large_slipping_fn(a, lam, gamma, L1, xi_q, beta, theta, mu)
    gravity = k[2, 0] * math.sin(theta)
    contact = k[2, 1] * mu * f_n + k[2, 2] * beta * f_n / lam
    # fast interpolants agree with the reference functions to 1e-8 (hydrodynamics issue);
    # ω is a well-conditioned rational function of them: 1e-7 relative (measured 4e-15)
    assert row.f_n == pytest.approx(f_n, rel=1e-7)
    assert row.omega == pytest.approx(gravity + contact, rel=1e-7)
    assert gravity > 0 > contact and abs(contact) > gravity
    # at θ = 0: slipping on the pivot still turns the line of centres (not a fixed point);
    # rolling would not (ω = 0 to round-off), but it needs more friction than μf
    f_n0 = oracles.large_slipping_fn(a, lam, gamma, L1, xi_q, beta, 0.0, mu)
    assert f_n0 > 0 and f_n0 * (k[2, 1] * mu + k[2, 2] * beta / lam) < -1e-3
    f_t_roll, f_n_roll = oracles.large_rolling(a, lam, gamma, L1, xi_q, beta, 0.0)
    assert abs(k[2, 1] * f_t_roll + k[2, 2] * beta * f_n_roll / lam) < 1e-14
    assert abs(f_t_roll) > p.mu_f * f_n_roll


def test_turned_back_through_vertical_ends_at_the_mirror_angle():
    """Regression: θ0 = 0.17° (REVERSAL, β0 = −0.6226) raised OverflowError in
    ``Dynamics.gap``.  Slipping on the pivot turned θ back through 0 (see the test above);
    the run is then the mirror image of an encounter, but END watched θ = +π/2 only, so it
    went on past θ = −π/2, where cosθ < 0 opens the free gap without bound (ln ξ ≈ 1300).
    END is at |θ| = θ_end now.  Checked against the mirror image: from the CS entry at
    θ ≈ −0.07°, the run equals a forward run started at (−θ, −β) of that instant."""
    p = ContactParams(**REVERSAL, closure="paper")
    result = simulate(p, 0.002986464132074513, -0.6226308964925764)
    assert result.status == "separated"
    assert_sensible(result)
    assert result.path.theta.iloc[-1] == pytest.approx(-math.pi / 2, abs=1e-12)
    events = result.events
    cs = events[events.label == "CS"].iloc[0]
    assert cs.theta < 0  # the case is what it claims to be
    mirror = simulate(p, -cs.theta, -(cs.beta1 + p.phi_L))  # the pivot, bump 1, mirrored
    tail = events.iloc[int(np.flatnonzero(events.label == "CS")[0]) + 1 :]
    assert tail.label.tolist() == mirror.events.label.iloc[1:].tolist()
    # two runs at rtol 1e-8 with different step histories: measured 3e-8 rad and 2e-7 in T
    np.testing.assert_allclose(tail.theta, -mirror.events.theta.iloc[1:], rtol=0, atol=1e-6)
    np.testing.assert_allclose(tail["T"] - cs["T"], mirror.events["T"].iloc[1:], rtol=0, atol=1e-5)


def test_dip_below_the_floor_between_step_ends_is_taken():
    """Regression: figure 15's parameters, θ0 = 17°, β0 = 0, paper closure, rtol = 1e-5.
    After CL the pivot dipped 1.5e-4 below ξS and rose again with the floor guard on its
    near side at every step end, so neither solve_ivp nor the odd-crossing check saw it:
    the CSL episode (θ = 44.8°–49.0° at tight tolerances) was skipped and ξ < ξS in
    contact.  The geometric guards are now also checked on the dense output grid."""
    p = params(FIG15)
    loose = simulate(p, D(17), 0.0, rtol=1e-5, atol=1e-8)
    tight = simulate(p, D(17), 0.0, rtol=1e-10, atol=1e-13)
    assert "CSL" in tight.events.label.tolist()  # the case is what it claims to be
    assert loose.events.label.tolist() == tight.events.label.tolist()
    # event angles at rtol 1e-5 against 1e-10: measured 1.9e-5 rad; 1e-4 as in the test above
    np.testing.assert_allclose(loose.events.theta, tight.events.theta, rtol=0.0, atol=1e-4)
    assert_sensible(loose)
