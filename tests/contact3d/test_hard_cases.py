"""The hard cases of issue 20: each runs to a documented outcome or stops with a clear error.

Outcomes (docs/contact3d.md): two bumps touching at once are held together when both
press (the plane's C2L), and off the plane the pair then tips about the axis through
them; a bump exactly on the line of centres is an apex start with no offset direction
(no NaN), left along gravity; a grazing bump is met and left without a Zeno loop;
μf = 0 slides without friction; a large μf either runs or raises the quasi-static
paradox as a RuntimeError naming θ and the contact set; λ = 0.1 and 10 reduce to the
plane and run in three dimensions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact.params import RangeError
from sedtrack.model.contact3d import (
    Constant,
    LogNormal,
    PairParams,
    Topography,
    hard_core,
    simulate3d,
    simulate_axisymmetric,
)
from sedtrack.model.contact3d.geometry import frame, line_of_centres
from tests.contact.helpers import FIG6, FIG15

D = math.radians


def _sensible(result, tol=1e-9):
    path = result.path
    held = path[path.stage != "NC"]
    assert result.status == "separated"
    assert np.all(held.f_n_min >= -tol) and np.all(held.cone <= tol)
    assert np.all(np.isfinite(path[["theta_rad", "azimuth_rad", "xi", "f_n"]].to_numpy()))
    theta = result.events.theta_rad.to_numpy()
    assert all(np.sum(np.abs(theta - t) < D(0.5)) <= 8 for t in theta)  # bounded events


def _reduces(params, theta0, beta0):
    plane = simulate(params, theta0, beta0)
    space = simulate_axisymmetric(params, theta0, beta0)
    assert space.stage_sequence() == plane.stage_sequence()
    assert abs(space.path.xi.iloc[-1] - plane.path.xi.iloc[-1]) < 1e-6
    assert abs(space.path["T"].iloc[-1] - plane.path["T"].iloc[-1]) < 1e-5
    return space


def _lab_bumps(theta0, offsets, heights, xi_s):
    """A topography (identity orientation) with bumps at the given (e_θ, e_φ) offsets."""
    _, _, _, er, et, ep = frame(line_of_centres(theta0, 0.0))
    dirs = []
    for bt, bp in offsets:
        angle = math.hypot(bt, bp)
        u = -(bt * et + bp * ep) / angle if angle else 0 * er  # β = −angle·b_⊥/|b_⊥|
        dirs.append(math.cos(angle) * er + math.sin(angle) * u)
    return Topography(np.array(dirs), np.array(heights), xi_s)


def test_two_bumps_at_once_in_the_plane_start_held_together():
    params = ContactParams(**{**FIG6, "xi_L": 0.05}, closure="paper")
    space = _reduces(params, D(10), -params.phi_L / 2)  # tie: both caps at 0.0157
    assert space.events.to_stage.iloc[0] == "C2L"
    _sensible(space)


def test_two_bumps_side_by_side_tip_the_pair_symmetrically():
    """Equal bumps at ±0.08 rad sideways (caps reach 0.158 rad at κ = λ = 1): held
    together, the pair rolls over the axis through them; the mirror symmetry of the
    start keeps it in the plane."""
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="consistent")
    theta0 = D(15)
    topo = _lab_bumps(theta0, [(0.0, 0.08), (0.0, -0.08)], [0.03, 0.03], 0.005)
    r = simulate3d(pair, topo, theta0)
    assert r.events.to_stage.iloc[0] == "C2L"
    first = r.path[r.path.stage == "C2L"]
    assert np.all(first.omega.abs() > 0)  # not frozen as in the plane: it rolls
    assert np.max(np.abs(r.path.azimuth_rad)) < 1e-9
    _sensible(r)


def test_a_tilted_pair_of_bumps_tips_sideways():
    """Two equal bumps 0.09 rad from the line of centres, one ahead and aside (30°), one
    behind and to the other side (−110°): held together the pair turns about the axis
    through them, so the line of centres leaves its vertical plane."""
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="consistent")
    theta0 = D(15)
    offsets = [(0.09 * math.cos(D(a)), 0.09 * math.sin(D(a))) for a in (30.0, -110.0)]
    topo = _lab_bumps(theta0, offsets, [0.03, 0.03], 0.005)
    r = simulate3d(pair, topo, theta0)
    assert r.events.to_stage.iloc[0] == "C2L"
    assert np.max(np.abs(r.path.azimuth_rad)) > D(0.5)
    _sensible(r)


def test_bump_exactly_on_the_line_of_centres():
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="paper")
    theta0 = D(12)
    rest = hard_core(40, D(15), Constant(0.03), 0.005, seed=11)
    apex = line_of_centres(theta0, 0.0)
    keep = rest.directions @ apex < math.cos(D(20))
    topo = Topography(
        np.vstack([apex, rest.directions[keep]]),
        np.concatenate([[0.03], rest.heights[keep]]),
        0.005,
    )
    r = simulate3d(pair, topo, theta0)
    assert r.events.contacts_to.iloc[0] == "0"
    assert abs(r.path.beta1_rad.iloc[0]) < 1e-12  # rounding of the orientation
    assert abs(r.path.beta1_side_rad.iloc[0]) < 1e-12  # no offset direction, and no NaN
    _sensible(r)


def test_grazing_bump_barely_above_the_small_bumps():
    """A bump 1e-6 of ξS above the layer right in the path: its cap is 7e-5 rad wide."""
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="consistent")
    theta0 = D(20)
    topo = _lab_bumps(theta0, [(0.3, 0.01)], [0.005 * (1 + 1e-6)], 0.005)
    r = simulate3d(pair, topo, theta0)
    _sensible(r)
    assert r.events.to_stage.iloc[0] == "CS"


@pytest.mark.parametrize(("ratio", "touched"), [(1.001, True), (1.00001, True), (0.999, False)])
def test_grazing_pass_beside_the_apex(ratio, touched):
    """A bump whose path passes a distance d from the line of centres, its cap radius
    d·ratio: reached (at 1.00001 its cap is above the gap for 0.9% of d about the
    closest point, inside one output interval: found only by the dense-output screen of
    ``simulate._missed_dip``) or just missed."""
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="consistent")
    theta0, xi_s = D(20), 0.005
    probe = _lab_bumps(theta0, [(0.3, 0.1)], [xi_s * (1 + 1e-12)], xi_s)
    free = simulate3d(pair, probe, theta0, times=np.linspace(0.0, 10.0, 4001))
    q = free.times[["q1_w", "q1_x", "q1_y", "q1_z"]].to_numpy()
    er = np.array(
        [line_of_centres(t, a) for t, a in free.times[["theta_rad", "azimuth_rad"]].to_numpy()]
    )
    body = np.array(probe.directions[0])
    lab = Rotation.from_quat(np.column_stack([q[:, 1:], q[:, 0]])).apply(body)
    d = float(np.min(np.arccos(np.clip(np.sum(lab * er, axis=1), -1, 1))))
    assert 0.05 < d < 0.3  # it passes beside the apex
    height = xi_s + (ratio * d) ** 2 / (pair.kappa * pair.lam)
    r = simulate3d(pair, Topography(probe.directions, [height], xi_s), theta0)
    assert ("0" in set(r.events.contact)) == touched
    _sensible(r)
    assert r.path.gap_margin.min() > -1e-8


def test_grazing_start_on_a_cap_at_the_floor_is_small_bump_contact():
    """A cap within 1e-12 of the layer is not a pivot (sedtrack.model.contact.simulate._initial).
    The later caps of such bumps are rounding-level dips (1e-16): the run just has to
    end sensibly."""
    params = ContactParams(**{**FIG6, "xi_L": 0.008 * (1 + 1e-13)}, closure="paper")
    r = simulate_axisymmetric(params, D(10), 0.0)
    assert r.events.to_stage.iloc[0] == "CS"
    _sensible(r)


def test_frictionless():
    params = ContactParams(**{**FIG15, "mu_f": 0.0}, closure="consistent")
    _reduces(params, D(20), D(-5))
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.0, closure="consistent")
    topo = hard_core(57, 0.6 * D(29), LogNormal(0.03, 0.3), 0.0057, seed=5)
    r = simulate3d(pair, topo, D(25), orientation=Rotation.random(random_state=5))
    _sensible(r)
    assert np.all(r.path.f_t == 0.0) and set(r.path["mode"]) <= {"none", "slipping", "sliding"}


@pytest.mark.parametrize("seed", range(4))
def test_large_friction_runs_or_reports_the_paradox(seed):
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=10.0, closure="consistent")
    topo = hard_core(57, 0.6 * D(29), LogNormal(0.03, 0.3), 0.0057, seed=seed)
    try:
        r = simulate3d(
            pair,
            topo,
            D(20 + 10 * seed),
            orientation=Rotation.random(random_state=seed),
            rtol=1e-7,
            atol=1e-10,
        )
    except RuntimeError as err:
        assert "quasi-static" in str(err) and "theta" in str(err)
    else:
        _sensible(r)


@pytest.mark.parametrize("lam", [0.1, 10.0])
def test_extreme_size_ratios(lam):
    gamma = {0.1: 0.5, 10.0: 0.002}[lam]  # tests/contact/test_hard_cases.py's values
    params = ContactParams(**{**FIG6, "lam": lam, "gamma": gamma}, closure="consistent")
    _reduces(params, D(10), 0.0)
    pair = PairParams(gamma=gamma, lam=lam, mu_f=0.15, closure="consistent")
    topo = hard_core(57, 0.6 * D(29), Constant(0.03), 0.005, seed=7)
    r = simulate3d(
        pair, topo, D(30), orientation=Rotation.random(random_state=7), rtol=1e-7, atol=1e-10
    )
    _sensible(r)


def test_clear_errors():
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15)
    topo = hard_core(10, D(20), Constant(0.03), 0.005, seed=1)
    with pytest.raises(RangeError, match="theta0"):
        simulate3d(pair, topo, 1.6)
    with pytest.raises(ValueError, match="proper rotation"):
        simulate3d(pair, topo, 0.3, orientation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="reference_bump"):
        simulate3d(pair, topo, 0.3, reference_bump=10)
    with pytest.raises(ValueError, match="squeeze"):
        PairParams.from_axisymmetric(ContactParams(**FIG6, closure="paper", squeeze="printed"))
    with pytest.raises(ValueError, match="lam"):
        PairParams(gamma=0.02, lam=1000.0, mu_f=0.1)
    with pytest.raises(ValueError, match="xi0"):
        simulate3d(pair, Topography(np.empty((0, 3)), np.empty(0), None), 0.3)
    smooth = simulate3d(pair, Topography(np.empty((0, 3)), np.empty(0), None), 0.3, xi0=0.01)
    assert smooth.stage_sequence() == ["IC", "END"]


def test_theta0_zero_is_a_fixed_point():
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15)
    topo = hard_core(10, D(20), Constant(0.03), 0.005, seed=1)
    assert simulate3d(pair, topo, 0.0).status == "fixed point"
