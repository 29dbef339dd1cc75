"""The motions are checked against closed forms and an independent quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sedtrack.scenes.motion import (
    PlaneFall,
    PrescribedPath,
    effective_time,
    lubrication_plane_gap,
    pair_mobility,
    plane_mobility,
)
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import truth_table
from tests.scenes.conftest import A, make


def test_plane_fall_integration_matches_lambert_w_closed_form():
    fall = PlaneFall(gap0_m=1e-5, inversion_s=0.5, law="lubrication")
    t = np.linspace(0, 200, 41)
    u0 = 5.7e-4
    got = fall.gap(t, A, u0)
    want = lubrication_plane_gap(1e-5 / A, effective_time(t, 0.5, None) * u0 / A) * A
    # ODE at rtol 1e-11 against the exact Lambert-W solution of the same law
    assert np.allclose(got, want, rtol=1e-8, atol=0)
    assert np.all(got[t <= 0.5] == 1e-5)  # at rest before the inversion


def test_exact_plane_fall_is_slower_than_lubrication():
    # Brenner's drag exceeds the lubrication a/δ term by (1/5) ln(a/δ) + 0.97, so the
    # exact mobility is below δ/(a + δ) near the wall and the exact fall lags.
    assert plane_mobility("exact")(1e-3) < 1e-3 / (1 + 1e-3)
    t = np.array([50.0])
    exact = PlaneFall(gap0_m=1e-5, inversion_s=0.0).gap(t, A, 5.7e-4)
    lub = PlaneFall(gap0_m=1e-5, inversion_s=0.0, law="lubrication").gap(t, A, 5.7e-4)
    assert exact < lub
    with pytest.raises(ValueError, match="law = 'brenner'"):
        PlaneFall(gap0_m=1e-5, inversion_s=0.0, law="brenner")


def test_finite_inversion_ramp():
    t0, tau = 1.0, 0.8
    t = np.array([0.5, 1.0, 1.3, 1.4, 1.8, 2.8])
    r = effective_time(t, t0, tau)
    assert r[0] == 0 and r[1] == 0 and r[2] == 0  # pressing on the contact until τ/2
    assert r[4] == pytest.approx(tau / math.pi)  # ∫_{τ/2}^{τ} −cos(πs/τ) ds = τ/π
    assert r[5] == pytest.approx(tau / math.pi + 1.0)
    # R is the integral of the ramp: check a point against quadrature
    ramp = quad(lambda s: max(0.0, -math.cos(math.pi * s / tau)), 0, 0.4 + 0.0)[0]
    assert effective_time(1.4, t0, tau) == pytest.approx(ramp, abs=1e-12)


def _time_to_gap(L, c, xi0, xi, n=64):
    """T(ξ) = ∫ dξ'/(c L(ξ')) = ∫ ξ'/(c L) d ln ξ' by Gauss–Legendre in ln ξ (smooth)."""
    x, w = np.polynomial.legendre.leggauss(n)
    lo, hi = math.log(xi0), math.log(xi)
    u = np.exp(lo + (hi - lo) * (x + 1) / 2)
    return (hi - lo) / 2 * np.sum(w * u / (c * L(u)))


@pytest.mark.parametrize("law", ["exact", "lubrication"])
def test_inverted_pair_gap_against_quadrature_of_the_mobility(law):
    doc = make("inverted-pair")
    doc["motion"]["law"] = law
    scene = scene_from_dict(doc)
    lam, gamma = scene.pair_scales.lam, scene.pair_scales.gamma
    L, _ = pair_mobility(lam, gamma, law)  # the direct functions, no table
    c = 2 * (1 - lam**2 * gamma) / (1 + lam)
    truth = truth_table(scene, np.array([0.0, 0.3, 1.0, 2.0]))
    xi0 = 2 * scene.motion.gap0_m / (2 * A)
    assert truth.xi.iloc[0] == pytest.approx(xi0, rel=1e-12)
    for t, xi in zip(truth.t[2:], truth.xi[2:], strict=True):
        big_t = (t - 0.3) * scene.stokes_velocity / A
        # quadrature of the direct L, independent of the ODE and of its spline table;
        # the table's error (below 1e-9) and the ODE's (rtol 1e-11) stay under 1e-8
        assert _time_to_gap(L, c, xi0, xi) == pytest.approx(big_t, rel=1e-8)
    # the heavy sphere is below and falls away: θ = π, gap growing
    assert np.allclose(np.abs(truth.theta), math.pi)
    assert np.all(np.diff(truth.gap) >= 0)


def test_inverted_pair_recovers_xi0_by_eq_3_2_under_the_leading_order_law():
    doc = make("inverted-pair")
    doc["motion"]["law"] = "lubrication"
    scene = scene_from_dict(doc)
    t = np.array([0.3, 0.8, 1.5])
    d = truth_table(scene, t)
    t1, t2 = t[1] - 0.3, t[2] - 0.3
    xi1, xi2 = d.xi.iloc[1], d.xi.iloc[2]
    # eq. (3.2) with its missing logarithm restored (docs/model.md); exact for L = L1 ξ
    xi0 = math.exp((t1 * math.log(xi2) - t2 * math.log(xi1)) / (t1 - t2))
    assert xi0 == pytest.approx(d.xi.iloc[0], rel=1e-9)


@pytest.mark.parametrize("theta_deg", [22.0, 86.0, 150.0])
def test_inverted_pair_turned_with_the_vessel_keeps_its_angle_and_its_gaps(theta_deg):
    """θ at inversion (figure 15's abscissa): a rigid rotation of the straight-below fall."""
    doc = make("inverted-pair")
    below = truth_table(scene_from_dict(doc), t := np.array([0.0, 0.3, 1.0, 2.0]))
    doc["motion"]["theta_deg"] = theta_deg
    turned = truth_table(scene_from_dict(doc), t)
    # a rotation preserves every distance: the gaps agree to round-off of the centres
    assert np.allclose(turned.gap, below.gap, rtol=0, atol=1e-15)
    assert np.allclose(turned.theta, math.radians(theta_deg), rtol=0, atol=1e-12)
    # the light sphere's rest centre is the pivot; the heavy one sits along the line
    light0 = turned[["x2", "y2", "z2"]].iloc[0].to_numpy()
    assert np.allclose(light0, below[["x2", "y2", "z2"]].iloc[0], atol=1e-15)
    with pytest.raises(ValueError, match="theta_deg"):
        doc["motion"]["theta_deg"] = 0.0
        scene_from_dict(doc)


def test_prescribed_path_interpolates_and_finds_closest_approach():
    path = PrescribedPath(
        t_s=(0.0, 1.0, 2.0),
        heavy_m=((-3.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (1.0, 0.0, -1.0)),
        light_m=((0.0, 0.0, 0.0),) * 3,
        phi1_deg=(0.0, 90.0, 180.0),
    )
    tr = path.trajectory(np.array([0.5, 1.5, 3.0]))
    assert np.allclose(tr.heavy[0], [-2.0, 0.0, 0.5])
    assert np.allclose(tr.phi1, np.radians([45.0, 135.0, 180.0]))  # holds after the end
    dist, when = path.min_distance()
    # on the second segment the relative position runs (1,0,0) → (−1,0,1): a + s·b
    # with b = (−2,0,1) is shortest at s = −a·b/|b|² = 2/5
    s = 0.4
    assert when == pytest.approx(1.0 + s)
    assert dist == pytest.approx(math.hypot(1 - 2 * s, s))


def test_prescribed_path_rejects_bad_knots():
    with pytest.raises(ValueError, match="strictly increasing"):
        PrescribedPath((0.0, 0.0), ((0, 0, 0),) * 2, ((1, 0, 0),) * 2)
    with pytest.raises(ValueError, match="heavy_m has 1 rows"):
        PrescribedPath((0.0, 1.0), ((0, 0, 0),), ((1, 0, 0),) * 2)


def test_truth_table_of_a_pair():
    scene = scene_from_dict(make())
    d = truth_table(scene, np.array([0.0, 0.2]))
    # at the end: heavy at (−2a, 0, 0.2a), light at (0, 0, −0.1a): Δ = (2a, 0, −0.3a)
    assert d.gap.iloc[1] == pytest.approx(math.hypot(2.0, 0.3) * A - 2 * A, rel=1e-12)
    assert d.theta.iloc[1] == pytest.approx(math.atan2(2.0, 0.3), rel=1e-12)
    assert d.phi1.iloc[1] == pytest.approx(math.radians(10.0))


def _contact_doc():
    doc = make(duration_s=4.0)
    # figure 4's pair (docs/model.md): ξL = 0.06, ξS = 0.012, ΦL = 45°, μf = 0.15, γ = 0.02
    doc["heavy"]["roughness"] = {"small_m": 0.012 * A, "large_m": 0.06 * A, "spacing_deg": 45.0}
    doc["heavy"]["friction"] = 0.15
    doc["light"]["density_kg_m3"] = 1112.0 + 0.02 * (2154.0 - 1112.0)
    doc["motion"] = {
        "model": "contact",
        "theta0_deg": 10.0,
        "beta0_deg": 0.0,
        "contact_s": 0.5,
        "closure": "paper",
    }
    return doc


def test_contact_path_follows_the_contact_model():
    from sedtrack.model.contact import simulate

    scene = scene_from_dict(_contact_doc())
    params = scene.contact_params()
    assert params.xi_L == pytest.approx(0.06) and params.gamma == pytest.approx(0.02)
    run = simulate(params, math.radians(10.0), 0.0)
    k = len(run.path) // 2
    row = run.path.iloc[k]
    t = 0.5 + row["T"] * A / scene.stokes_velocity
    d = truth_table(scene, np.array([0.0, t]))
    # the pair table's geometry, recomputed from the centres, is the model's state
    assert d.theta.iloc[1] == pytest.approx(row["theta"], abs=1e-9)
    assert d.xi.iloc[1] == pytest.approx(row["xi"], rel=1e-9)
    assert d.phi1.iloc[1] == pytest.approx(row["phi1"], abs=1e-9)
    assert d.phi2.iloc[1] == pytest.approx(row["phi2"], abs=1e-9)
    assert d.theta.iloc[0] == pytest.approx(math.radians(10.0))  # held before contact
    assert d.xi.iloc[0] == pytest.approx(0.06)  # first contact on a large bump's apex


def test_contact_path_needs_roughness_and_friction():
    doc = _contact_doc()
    del doc["heavy"]["friction"]
    with pytest.raises(ValueError, match="needs heavy.roughness and heavy.friction"):
        scene_from_dict(doc)
    doc = _contact_doc()
    doc["motion"]["theta0_deg"] = 95.0
    with pytest.raises(ValueError, match=r"theta0_deg = 95.0: must be in \[0, 90\)"):
        scene_from_dict(doc)
