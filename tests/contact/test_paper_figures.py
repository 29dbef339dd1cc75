"""Acceptance against the paper's §4 (closure "paper"): stage sequences and printed angles.

Every simulation here is also checked to be physically sensible (helpers.assert_sensible).
"""

from __future__ import annotations

import math

import pytest

from model.contact import simulate
from tests.contact.helpers import FIG4, FIG6, D, assert_sensible, first, params
from tests.contact.oracles import theta_slip_small

#: Printed θ of the figure-4 events (§4.1); the acceptance is 3 degrees.
FIG4_PRINTED = {"S": 14.6, "LC": 29.0, "CS": 30.0, "CSL": 47.6, "CL": 51.2}
#: Printed (θ, β1, ξ) triples of figure 4 (β1 of CSL with the sign misprint corrected).
FIG4_TRIPLES = {"S": (14.6, -2.3, 0.059), "LC": (29.0, -17.3, 0.015),
                "CS": (30.0, -17.9, 0.012), "CSL": (47.6, -27.3, 0.012),
                "CL": (51.2, -27.3, 0.012)}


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


def test_fig4_omega1_negative_band(fig4):
    """§4.1: ω1 < 0 for 17.6° < θ < 26.4°; within 1° (read from a printed figure)."""
    path = fig4.path
    negative = path[(path.omega1 < 0)]
    assert abs(math.degrees(negative.theta.min()) - 17.6) <= 1.0
    assert abs(math.degrees(negative.theta.max()) - 26.4) <= 1.0


def test_small_bump_slip_angle_is_20_degrees_and_tan_theta_s():
    """§4.1: on the small bumps alone slipping begins at about 20°, and this is the
    closed form tanθs = 2λ²(1−λ²γ)L1 μf α2/((1+λ)³α1) of model.md."""
    from model.contact.coefficients import k_coefficients
    from model.contact.hydro import Hydro
    from tests.contact.oracles import alphas

    p = params(FIG4, xi_L=None, phi_L=None)
    hydro = Hydro(p)
    coef = k_coefficients(hydro.mobility(p.xi_S), p.lam, p.gamma)
    closed = math.degrees(theta_slip_small(alphas(coef.k, p.lam), p.lam, p.gamma, hydro.L1,
                                           p.mu_f))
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


def test_fig8_large_bump_height():
    small = run(xi_L=0.02).stage_sequence()
    assert "CSL" not in small and "CS" in small
    assert first(run(xi_L=0.02).events, "CS") < first(run().events, "CS")
    tall = run(xi_L=0.05)
    assert "C2L" in tall.stage_sequence() and "CS" not in tall.events.to_stage.values
    labels = tall.events.label.tolist()
    after = labels[labels.index("C2L"):]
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


@pytest.mark.xfail(strict=True, reason=(
    "figure 12: the paper closure loses small-bump contact above θ0 ≈ 36°, not 46°: "
    "after LC the approaching second bump is met from NC at ξ just above ξS (0.0089 "
    "at θ0 = 40°); ignoring that bump in NC would give ≈ 46–50° but lets it pass "
    "through sphere 2, and figure 9's ξS = 0.002 case shows the paper does meet bumps "
    "from NC. See reports/paper/README.md."))
def test_fig12_threshold_46_degrees():
    assert _small_bump_contact(42.0) and not _small_bump_contact(50.0)


def test_fig12_small_bump_contact_disappears_with_theta0():
    """The qualitative statement of figure 12: small-bump contact for small θ0 only."""
    flags = [_small_bump_contact(t) for t in (10, 20, 30, 50, 60, 70)]
    assert flags == [True, True, True, False, False, False]
