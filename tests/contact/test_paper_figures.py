"""Acceptance against the paper's §4 (closure "paper"): stage sequences and printed angles.

Every simulation here is also checked to be physically sensible (helpers.assert_sensible).
"""

from __future__ import annotations

import math
import sys

import pytest

from sedtrack.model.contact import simulate
from tests.contact.helpers import FIG4, FIG6, D, assert_sensible, first, params
from tests.contact.oracles import theta_slip_small

#: Printed θ of the figure-4 events (§4.1); the acceptance is 3 degrees.
FIG4_PRINTED = {"S": 14.6, "LC": 29.0, "CS": 30.0, "CSL": 47.6, "CL": 51.2}
#: Printed (θ, β1, ξ) triples of figure 4 (β1 of CSL with the sign misprint corrected).
FIG4_TRIPLES = {
    "S": (14.6, -2.3, 0.059),
    "LC": (29.0, -17.3, 0.015),
    "CS": (30.0, -17.9, 0.012),
    "CSL": (47.6, -27.3, 0.012),
    "CL": (51.2, -27.3, 0.012),
}


def run(base=FIG6, theta0=10.0, beta0=0.0, **changes):
    result = simulate(params(base, **changes), D(theta0), D(beta0))
    assert result.status == "separated"
    assert_sensible(result)
    return result


@pytest.fixture(scope="module")
def fig4():
    return run(FIG4)


def test_fig4_sequence(fig4):
    assert fig4.stage_sequence() == ["IC", "LC", "CS", "CSL", "CL", "END"]
    assert list(fig4.events.label[:2]) == ["IC", "S"]  # slipping begins on the first bump
    assert "AL" not in fig4.events.label.values  # the apex is not reached before 90°


@pytest.mark.parametrize("label", list(FIG4_PRINTED))
def test_fig4_event_angles_within_3_degrees(fig4, label):
    assert abs(first(fig4.events, label) - FIG4_PRINTED[label]) <= 3.0


@pytest.mark.parametrize("label", list(FIG4_TRIPLES))
def test_fig4_printed_triples(fig4, label):
    """With the squeeze derived from the κ = 2 profile the printed β1 and ξ follow too.

    Tolerances: the printed values have 3 significant digits in θ and β1 (0.1°) and 2
    in ξ; 1° and 0.001 cover that rounding plus the paper's unknown solver accuracy.
    """
    theta, beta1, xi = FIG4_TRIPLES[label]
    row = fig4.events[fig4.events.label == label].iloc[0]
    assert abs(math.degrees(row.theta) - theta) <= 1.0
    assert abs(math.degrees(row.beta1) - beta1) <= 1.0
    assert abs(row.xi - xi) <= 0.001


def test_fig4_squeeze_as_printed_misses_the_printed_triples():
    """The squeeze of (2.32) as printed (κ = 1 kinematics on a κ = 2 profile) loses
    contact 2.5° of β1 and 0.01 of ξ away from the printed LC: our reason to derive the
    squeeze from the profile in the paper closure."""
    result = simulate(params(FIG4).with_(squeeze="printed"), D(10), 0.0)
    row = result.events[result.events.label == "LC"].iloc[0]
    assert abs(math.degrees(row.beta1) - (-17.3)) > 2.0
    assert abs(row.xi - 0.015) > 0.008


def test_fig4_free_flight(fig4):
    """Figure 4's one free flight (LC → CS) spans the printed Δθ = 1.0° and Δβ1 = −0.6°.

    This is the only printed check of the NC rates (eq. 2.12 and ω̂1 − ω̂), which decide
    figure 12's threshold.  Tolerance: each printed angle is rounded to 0.1°, so a
    difference of two carries up to 0.1°; 0.05° more for the paper's integration.
    """
    ev = fig4.events.set_index("label")
    d_theta = math.degrees(ev.theta["CS"] - ev.theta["LC"])
    d_beta = math.degrees(ev.beta1["CS"] - ev.beta1["LC"])
    assert abs(d_theta - 1.0) <= 0.15
    assert abs(d_beta - (-0.6)) <= 0.15


def test_fig4_omega1_negative_band(fig4):
    """§4.1: ω1 < 0 for 17.6° < θ < 26.4°; within 1° (read from a printed figure)."""
    path = fig4.path
    negative = path[(path.omega1 < 0)]
    assert abs(math.degrees(negative.theta.min()) - 17.6) <= 1.0
    assert abs(math.degrees(negative.theta.max()) - 26.4) <= 1.0


def test_small_bump_slip_angle_is_20_degrees_and_tan_theta_s():
    """§4.1: on the small bumps alone slipping begins at about 20°, and this is the
    closed form tanθs = 2λ²(1−λ²γ)L1 μf α2/((1+λ)³α1) of docs/model.md."""
    from sedtrack.model.contact.coefficients import k_coefficients
    from sedtrack.model.contact.hydro import Hydro
    from tests.contact.oracles import alphas

    p = params(FIG4, xi_L=None, phi_L=None)
    hydro = Hydro(p)
    coef = k_coefficients(hydro.mobility(p.xi_S), p.lam, p.gamma)
    closed = math.degrees(theta_slip_small(alphas(coef.k, p.lam), p.lam, p.gamma, hydro.L1, p.mu_f))
    assert abs(closed - 20.0) <= 2.0
    result = run(FIG4, xi_L=None, phi_L=None)
    assert result.stage_sequence() == ["IC", "END"]
    # event location is exact to the solver tolerance (rtol 1e-8): 1e-5 degree is ample
    assert abs(first(result.events, "S") - closed) <= 1e-5


def test_fig6_five_stages_and_apex_before_90():
    seq = run().stage_sequence()
    stages = [s for s in seq if s not in ("IC", "END")]
    assert stages[:4] == ["LC", "CS", "CSL", "CL"] and "AL" in stages


def test_fig6_friction_raises_every_transition():
    """§4.2: increasing μf generally increases θ at each transition point."""
    runs = [run(mu_f=m).events for m in (0.10, 0.15, 0.20)]
    for label in ("LC", "CS", "CSL", "CL"):
        angles = [first(ev, label) for ev in runs]
        assert angles == sorted(angles), label


@pytest.mark.parametrize("mu_f", [0.15, 0.20])
def test_fig6_held_slip_angle_is_corrected_2_51(mu_f):
    """The rigid → sliding angle of CSL is (2.51) with numerator C, not C·μf.

    (2.51) has no β1, so it holds wherever the bump is held; figure 6's slip inside CSL
    must sit at the corrected closed form evaluated at ξS with the paper closure's own
    k's (an independent formula, not the stage solve), while the printed form puts it
    some 30° too early (6.5° at μf = 0.15, before CSL begins at 34°).  Event location
    is exact to the solver tolerance (rtol 1e-8): 1e-6 degree is ample.
    """
    from sedtrack.model.contact.hydro import Hydro
    from tests.contact.oracles import alphas, theta_slip_held

    result = run(mu_f=mu_f)
    ev = result.events
    slip = ev[(ev.label == "S") & (ev.from_stage == "CSL")]
    assert len(slip) == 1
    p = result.params
    hydro = Hydro(p)
    a = alphas(hydro.at(p.xi_S).coef.k, p.lam)
    closed = math.degrees(theta_slip_held(a, p.lam, p.gamma, hydro.L1, p.mu_f))
    printed = math.degrees(theta_slip_held(a, p.lam, p.gamma, hydro.L1, p.mu_f, printed=True))
    assert abs(math.degrees(slip.theta.iloc[0]) - closed) <= 1e-6
    assert closed - printed > 25.0


def test_fig8_large_bump_height():
    small = run(xi_L=0.02).stage_sequence()
    assert "CSL" not in small and "CS" in small
    assert first(run(xi_L=0.02).events, "CS") < first(run().events, "CS")
    tall = run(xi_L=0.05)
    assert "C2L" in tall.stage_sequence() and "CS" not in tall.events.to_stage.values
    labels = tall.events.label.tolist()
    after = labels[labels.index("C2L") :]
    assert after[:3] == ["C2L", "S", "CL"]  # rigid, then sliding, then over the bump


def test_fig9_small_bump_height():
    tall = run(xi_S=0.024).stage_sequence()
    assert tall.index("CS") < tall.index("LC")  # no LC before the small bumps...
    assert "LC" in tall  # ...but after descending from the second bump
    low = run(xi_S=0.002).stage_sequence()
    assert low.index("LC") < low.index("CL") < low.index("CSL")
    assert "CS" not in low[: low.index("CL")]
    assert low.count("CL") == 2  # over the second bump after CSL


def test_fig10_bump_spacing():
    dense = run(phi_L=D(24)).events.to_stage.values
    assert "CS" not in dense and "CSL" not in dense
    sparse = run(phi_L=D(36)).events.to_stage.values
    assert "CS" in sparse and "CSL" not in sparse


@pytest.mark.parametrize("beta0", [0, -5, -10, -15, -20, -25])
def test_fig11_initial_bump_position(beta0):
    result = run(beta0=beta0)
    starts_small = result.events.to_stage.iloc[0] == "CS"
    assert starts_small == (beta0 == -15)
    reaches_small = bool({"CS", "CSL"} & set(result.events.to_stage))
    assert reaches_small == (beta0 != -25)


def _small_bump_contact(theta0):
    stages = set(run(theta0=theta0).events.to_stage)
    return bool({"CS", "CSL"} & stages)


@pytest.mark.xfail(
    strict=True,
    reason=(
        "figure 12: the paper closure loses small-bump contact above θ0 = 36.2°, not 46° "
        "(42° fails): after LC the next bump meets the free pair before the gap reaches ξS "
        "(least ξ = 1.11 ξS at θ0 = 40°, 1.18 at 42°; the gap would have to close 20% "
        "faster in ln ξ at 42°). No reading that keeps figures 4, 6, 8-11 reaches 42-50°: "
        "μf 0.10-0.20 gives 35.5-36.6°, full lubrication order 33.8° (breaks fig 4), the "
        "printed squeeze 39.9° (breaks figs 4, 6, 8), κ = 1.75 41.3° (breaks fig 4), "
        "κ = 1.5 45.1° (breaks figs 4, 8, 9, 10), ignoring bumps met from NC ≈ 49° (bump "
        "inside sphere 2; breaks fig 9); 'ξ within 20% of ξS' 42.6° is no contact. "
        "reports/paper/README.md, 'Figure 12's threshold'."
    ),
)
def test_fig12_threshold_46_degrees():
    assert _small_bump_contact(42.0) and not _small_bump_contact(50.0)


def test_fig12_ignoring_bumps_met_from_nc_is_not_a_reading(monkeypatch):
    """Dropping the NC → bump exit would let figure 12 keep small-bump contact to θ0 ≈ 49°,
    but only by passing the approaching bump through the light sphere: at θ0 = 46° the
    pair lands on the small bumps (CS) where that bump's profile is ≈ 3 ξS, and figure
    9's ξS = 0.002 run (LC, then a bump met from NC: CL) loses its CL."""
    module = sys.modules["sedtrack.model.contact.simulate"]
    exits = module.guards
    monkeypatch.setattr(
        module, "guards", lambda *a, **k: [g for g in exits(*a, **k) if g.kind != "touch"]
    )
    result = simulate(params(), D(46), 0.0)
    p = result.params
    cs = result.events[result.events.label == "CS"]
    assert len(cs) == 1  # small-bump contact now, where the closure has none
    inside = p.profile(cs.beta1.iloc[0] + p.phi_L)  # the next bump, at β1 + ΦL
    assert inside > 2.5 * p.xi_S  # ≈ 0.025 against ξS = 0.008
    low = simulate(params(xi_S=0.002), D(10), 0.0).stage_sequence()
    assert "CL" not in low[: low.index("CS")]


def test_fig12_small_bump_contact_disappears_with_theta0():
    """The qualitative statement of figure 12: small-bump contact for small θ0 only."""
    flags = [_small_bump_contact(t) for t in (10, 20, 30, 50, 60, 70)]
    assert flags == [True, True, True, False, False, False]
