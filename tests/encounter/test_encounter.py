"""Whole encounters: approach, contact, separation (model.encounter.encounter)."""

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from sedtrack.model.contact import ContactParams
from sedtrack.model.contact.hydro import Hydro
from sedtrack.model.encounter import encounter, free
from sedtrack.model.encounter.lab_frame import contact_velocities, lab_velocity, pair_velocities
from sedtrack.model.hydrodynamics import near_contact_constants, relative_mobility

FIG15 = dict(xi_L=0.036, xi_S=0.0057, phi_L=math.radians(29), gamma=0.02, lam=1.0, mu_f=0.25)
SMOOTH = dict(xi_L=None, xi_S=None, phi_L=None, gamma=0.02, lam=1.0, mu_f=0.25)


def _state(row) -> np.ndarray:
    return np.array([math.log(row.xi), row.theta, 0.0, 0.0, 0.0, 0.0])


def _split(path, stage):
    """Index of the last row before, and the first row of, ``stage``."""
    first = int(np.flatnonzero(path.stage.to_numpy() == stage)[0])
    return first - 1, first


@pytest.fixture(scope="module")
def rough():
    return encounter(ContactParams(**FIG15, closure="paper"), 0.28, math.radians(-6))


def test_xi_and_rate_continuous_at_first_contact_consistent_closure():
    params = ContactParams(**FIG15, closure="consistent")
    enc = encounter(params, 0.6, -0.3)
    last, first = _split(enc.path, "NC")
    a, b = enc.path.iloc[last], enc.path.iloc[first]
    assert a.xi == pytest.approx(params.xi_L, rel=1e-12) and b.xi == pytest.approx(a.xi, rel=1e-12)
    approach_rate = free.rates(params.lam, params.gamma, _state(a))[free.U] * a.xi
    local = Hydro(params).at(b.xi, contact=False)  # the contact model's own NC rate (2.12)
    contact_rate = -2.0 * local.approach * b.xi * math.cos(b.theta) / (1.0 + params.lam)
    # both sides are the full (2.12) from the same interpolants: agree to their 1e-8
    assert approach_rate == pytest.approx(contact_rate, rel=1e-7)


def test_paper_closure_rate_jump_is_the_leading_order_error():
    """With closure="paper" the contact model's NC uses L = L1ξ (2.16): dξ/dT jumps at the
    hand-over by exactly L(ξL)/(L1 ξL), computed here from the reference mobilities."""
    params = ContactParams(**FIG15, closure="paper")
    enc = encounter(params, 0.6, -0.3)
    last, first = _split(enc.path, "NC")
    a, b = enc.path.iloc[last], enc.path.iloc[first]
    approach_rate = free.rates(params.lam, params.gamma, _state(a))[free.U] * a.xi
    local = Hydro(params).at(b.xi, contact=False)
    contact_rate = -2.0 * local.approach * b.xi * math.cos(b.theta) / (1.0 + params.lam)
    big_l, _ = relative_mobility(params.lam, params.gamma, 2.0 + params.xi_L)
    l1 = near_contact_constants(params.lam, params.gamma).L1
    assert approach_rate / contact_rate == pytest.approx(big_l / (l1 * params.xi_L), rel=1e-7)


def _hand_over(params, enc):
    """Rows either side of the hand-over to the separation, and dξ/dT on each side: the
    contact model's own NC rate (2.12) before, the free motion's after."""
    last, first = _split(enc.path, "separation")
    a, b = enc.path.iloc[last], enc.path.iloc[first]
    local = Hydro(params).at(a.xi, contact=False)
    before = -2.0 * local.approach * a.xi * math.cos(a.theta) / (1.0 + params.lam)
    after = free.rates(params.lam, params.gamma, _state(b))[free.U] * b.xi
    return a, b, before, after


@pytest.mark.parametrize("offset, beta0", [(0.28, math.radians(-6)), (0.5, -0.25)])
def test_xi_and_rate_continuous_at_the_hand_over_past_90_degrees(offset, beta0):
    """Contact runs past π/2 until the pair is free with the gap back at ξL (the mirror
    of the hand-over at first contact); with the consistent closure both sides are the
    full (2.12) from the same interpolants: agree to their 1e-8."""
    params = ContactParams(**FIG15, closure="consistent")
    enc = encounter(params, offset, beta0)
    a, b, before, after = _hand_over(params, enc)
    assert a.stage == "NC" and a.theta > math.pi / 2
    assert a.xi == pytest.approx(params.xi_L, rel=1e-12) and b.xi == pytest.approx(a.xi, rel=1e-14)
    assert after > 0.0  # past π/2 the gap opens
    assert after == pytest.approx(before, rel=1e-7)


def test_paper_closure_hand_over_jump_is_the_leading_order_error(rough):
    """As at first contact: the contact model's NC uses L = L1ξ, so dξ/dT jumps at the
    hand-over by exactly L(ξL)/(L1 ξL)."""
    params = ContactParams(**FIG15, closure="paper")
    a, b, before, after = _hand_over(params, rough)
    assert a.stage == "NC" and a.theta > math.pi / 2 and b.xi == pytest.approx(a.xi, rel=1e-14)
    big_l, _ = relative_mobility(params.lam, params.gamma, 2.0 + params.xi_L)
    l1 = near_contact_constants(params.lam, params.gamma).L1
    assert after / before == pytest.approx(big_l / (l1 * params.xi_L), rel=1e-7)


def test_xi_rate_continuous_at_90_degrees_on_a_pivot(rough):
    """This pair pivots on a large bump at θ = π/2 with dξ/dT ≈ 1.5e-2; the contact model
    now continues through π/2 (no event, no hand-over there) until lift-off past it."""
    path, events = rough.path, rough.events
    i = int(np.flatnonzero(path.theta.to_numpy() >= math.pi / 2)[0])
    assert path.stage.iloc[i - 1] == path.stage.iloc[i] == "L"
    t, xi = path["T"].to_numpy()[i - 2 : i + 2], path.xi.to_numpy()[i - 2 : i + 2]
    slopes = np.diff(xi) / np.diff(t)  # one-sided differences just before and after π/2
    assert np.all(slopes > 1e-2)
    # the output points are ~0.04 apart in T and ξ'' ≈ −0.02 here: the difference
    # quotients of neighbouring intervals may differ by ~1e-3, a jump of 1.5e-2 may not
    assert np.all(np.abs(np.diff(slopes)) < 2e-3)
    assert not np.any(np.abs(events.theta - math.pi / 2) < 1e-6)
    lift = events[(events.label == "LC") & (events.theta > math.pi / 2)]
    assert len(lift) and events.label.iloc[-1] == "END"


def test_smooth_spheres_are_fore_aft_symmetric():
    """Batchelor (1982): no net displacement; ρ = s sinθ depends on s alone."""
    params = ContactParams(**SMOOTH)
    enc = encounter(params, 1.0)
    assert enc.status == "no contact"
    assert abs(enc.lateral_displacement) < 1e-7  # solver tolerance 1e-8 over ~40 time units
    path = enc.path
    s = 2.0 + path.xi.to_numpy()
    # ρ(s)/ρ∞ is the quadrature of (M/L − 1)/s (free.tail_factor), the same on the way in
    # (dz > 0) and out (dz < 0): independent of the time integration
    for i in list(range(0, len(path), 25)) + [int(np.argmin(s))]:
        assert path.dx.iloc[i] == pytest.approx(free.tail_factor(1.0, 0.02, s[i]), rel=1e-6)
    assert path.dz.iloc[0] > 15 and path.dz.iloc[-1] < -15


def test_rough_spheres_break_the_symmetry(rough):
    assert rough.status == "separated"
    assert rough.lateral_displacement > 0.1  # carried out to ξ ≈ ξL instead of back in
    assert rough.path.dz.iloc[-1] < -15 and rough.path.dx.iloc[-1] > 0.28 + 0.1


def test_negative_offset_mirrors_the_encounter(rough):
    params = ContactParams(**FIG15, closure="paper")
    mirror = encounter(params, -0.28, math.radians(-6))
    a, b = rough.path, mirror.path
    for col in ("T", "dz", "xi", "theta", "z1", "z2", "phi1", "phi2"):
        np.testing.assert_array_equal(a[col], b[col])
    for col in ("dx", "x1", "x2"):
        np.testing.assert_array_equal(a[col], -b[col])
    assert mirror.lateral_displacement == -rough.lateral_displacement


def test_head_on_is_a_fixed_point():
    enc = encounter(ContactParams(**FIG15, closure="paper"), 0.0, -0.2)
    assert enc.status == "fixed point" and math.isnan(enc.lateral_displacement)
    assert np.all(enc.path.theta == 0.0) and np.all(enc.path.dx == 0.0)
    smooth = encounter(ContactParams(**SMOOTH), 0.0)
    assert smooth.status == "fixed point" and smooth.path.xi.iloc[-1] < 1e-9


def test_tiny_offset_still_separates():
    enc = encounter(ContactParams(**FIG15, closure="paper"), 1e-3, -0.2)
    assert enc.status == "separated"
    assert enc.path.theta.iloc[-1] > math.pi / 2
    # the approach ends where ρ = s sinθ = ρ∞ · tail(s) at s = 2 + ξL (quadrature)
    s_c = 2.0 + FIG15["xi_L"]
    expected = math.asin(1e-3 * free.tail_factor(1.0, 0.02, s_c) / s_c)
    assert enc.theta_contact == pytest.approx(expected, rel=1e-6)


def test_large_offset_never_touches():
    params = ContactParams(**FIG15, closure="paper")
    enc = encounter(params, 1.2)
    assert enc.status == "no contact" and len(enc.events) == 0
    assert enc.path.xi.min() > params.xi_L
    assert set(enc.path.stage) == {"approach", "separation"}


@pytest.mark.parametrize("lam", [0.5, 2.0])
def test_other_size_ratios(lam):
    params = ContactParams(**{**FIG15, "lam": lam}, closure="paper")
    enc = encounter(params, 0.4, -0.2)
    assert enc.status == "separated"
    assert enc.path.xi.min() >= params.xi_S * (1 - 1e-12)
    assert np.all(np.diff(enc.path.theta) >= 0.0)
    # sphere 1 ends below sphere 2 (it overtook it), and the gap is open again
    assert enc.path.dz.iloc[-1] < -15 and enc.path.z1.iloc[-1] < enc.path.z2.iloc[-1]


def test_lab_frame_consistent_with_eq_2_8(rough):
    """x1 − x2 = r̂(sinθ, cosθ) by construction; integrating (2.8) for sphere 1
    independently over the approach must give the same motion."""
    path = rough.path[rough.path.stage == "approach"]
    v1 = np.array(
        [
            lab_velocity(*pair_velocities(1.0, 0.02, 2.0 + x, t)[:2], t)
            for x, t in zip(path.xi, path.theta, strict=True)
        ]
    )
    x1 = path.x1.iloc[0] + cumulative_trapezoid(v1[:, 0], path["T"], initial=0.0)
    z1 = path.z1.iloc[0] + cumulative_trapezoid(v1[:, 1], path["T"], initial=0.0)
    # trapezoid on 8 dense points per step: error ~1e-5 over a fall of ~20 radii
    np.testing.assert_allclose(x1, path.x1, atol=1e-4)
    np.testing.assert_allclose(z1, path.z1, atol=1e-4)
    # both spheres sink all the way through, contact included (2.25)–(2.26)
    assert np.all(np.diff(rough.path.z2) <= 0.0) and np.all(np.diff(rough.path.z1) <= 0.0)
    # far apart sphere 1 falls at about u1⁰ and sphere 2 at λ²γ u1⁰ (O(1/s) corrections)
    u = pair_velocities(1.0, 0.02, 200.0, 0.0)
    assert u[0] == pytest.approx(1.0, abs=0.01) and u[2] == pytest.approx(0.02, abs=0.01)


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(offset=math.nan), "offset"),
        (dict(offset=30.0), "offset"),
        (dict(offset=0.3, beta0=0.1), "beta0"),
        (dict(offset=0.3, start=2.5), "start"),
    ],
)
def test_bad_input_names_the_argument(kw, name):
    with pytest.raises(ValueError, match=name):
        encounter(ContactParams(**FIG15, closure="paper"), **kw)
    with pytest.raises(ValueError, match="params"):
        encounter("not params", 0.3)


@pytest.mark.parametrize("s", [2.01, 2.5, 6.0])
def test_contact_velocities_give_back_the_rotation_they_were_given(s):
    """The lever recovered from ω̂1 (eq. 2.27) and fed to (2.25)–(2.26) returns that ω̂1 and
    the velocities of :func:`pair_velocities` with the lever that made it."""
    theta, f_t, b = 0.7, 0.03, 0.05
    u = pair_velocities(1.0, 0.02, s, theta, f_t, b)
    got = contact_velocities(1.0, 0.02, s, theta, f_t, u[4])
    # one round trip through a 3-term linear combination: a few ulps of its largest term
    np.testing.assert_allclose(got, u, rtol=1e-12, atol=1e-14)
    # any ω̂1 comes back, not only one that a lever of pair_velocities made
    assert contact_velocities(1.0, 0.02, s, theta, f_t, u[4] + 1e-3)[4] == pytest.approx(
        u[4] + 1e-3, rel=1e-12
    )
