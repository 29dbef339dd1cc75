"""Invariants of the 3D model on random topographies (property-based, hypothesis).

Each example draws a surface (Poisson or hard-core bumps, lognormal heights above a
small-bump layer), a pair (μf, γ, λ ∈ {1, 2}, closure), an orientation and θ0, runs one
encounter and checks what must hold for any of them (docs/contact3d.md).  μf stays in
[0, 0.45], the paper's range ("0.05–0.4", §2.2) and frictionless: above it Coulomb's
quasi-static problem can lose its solution at a stick/slip threshold (about 2% of such
draws at μf ~ 0.5–1), which the model reports as an error
(tests/contact3d/test_hard_cases.py).

* normal forces ≥ 0 and friction inside the cone at every path point, friction never
  feeding the slip (f·v ≥ 0): the forces are located to rounding and a guard starting
  at zero is shifted by 1e-10 of its scale (sedtrack.model.contact.events.TOL), so −1e-9
  of the normal-load scale (~0.5) leaves a margin of 10; f·v is exact to rounding inside
  a slip and −|f|·O(TOL) at the instant of a stick–slip switch, where v·û is the stick
  guard located to a few TOL (bound 10 TOL |f|);
* the contact forces do no positive work on the pair with the ``consistent`` closure,
  up to the terms of O(ξ) that the leading-order contact kinematics leave
  (``power`` ≤ ``power_order_xi``, model/contact3d/simulate.py, ``power``); with
  ``paper`` (κ = 2) the normal force of a pivot does work (1 + λ)(1 − κ)F dξ/dT/2 > 0
  while the gap closes — the closure's own inconsistency, checked as such;
* the gap is never below any bump's cap or the layer by more than the model resolves:
  a bump whose cap rises above the gap for less than one dense-output interval can go
  unseen, so the bound is that depth, (MAX_TURN/(2·SUBSTEPS))²/(κλ) (docs/contact3d.md,
  §5; measured ≤ 1.2e-8 in 240 random encounters with ``consistent``).  Held caps drift
  by the integration error and are projected back at events (the orientation jumps by
  that correction, ≲ 1e-6).  With ``paper`` the free gap can also dip below a bump just
  left (up to 1.5e-6 measured; bound 1e-5), and a bump passed through (PT, the paper
  closure's own inconsistency) sits above the gap: no bound then;
* mirror symmetry: the mirror image of surface and start through the initial plane of
  motion runs as the mirror image (same θ, ξ; azimuth and sideways offsets negated);
* the same run turned about the vertical is the same run (azimuth shifted).  Both pairs
  are compared at common times from their dense outputs, 1e-6: their solvers take
  different steps (quaternion error norms are not mirror- or turn-invariant), each
  within rtol 1e-7 of the path;
* tolerance independence: rtol 1e-6 and 1e-10 give the same stage sequence, event
  angles within 30·rtol rad (3e-6 worst in 24 measured cases) and gaps at the events
  within 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from sedtrack.model.contact.events import TOL
from sedtrack.model.contact.simulate import SUBSTEPS
from sedtrack.model.contact3d import LogNormal, PairParams, hard_core, poisson, simulate3d
from sedtrack.model.contact3d.simulate import MAX_TURN

D = math.radians
SETTINGS = settings(
    max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


@st.composite
def encounters(draw):
    seed = draw(st.integers(0, 10_000))
    xi_s = draw(st.floats(0.002, 0.012))
    heights = LogNormal(draw(st.floats(max(0.015, 1.5 * xi_s), 0.06)), draw(st.floats(0.0, 0.5)))
    if draw(st.booleans()):
        topo = poisson(draw(st.floats(0.0, 90.0)), heights, xi_s, seed=seed)
    else:
        topo = hard_core(
            draw(st.integers(0, 70)), D(draw(st.floats(5.0, 18.0))), heights, xi_s, seed=seed
        )
    lam = draw(st.sampled_from([1.0, 2.0]))
    pair = PairParams(
        gamma=draw(st.floats(-0.5, 0.9)) / lam**2,
        lam=lam,
        mu_f=draw(st.floats(0.0, 0.45)),
        closure=draw(st.sampled_from(["paper", "consistent"])),
    )
    rot = Rotation.random(random_state=seed)
    theta0 = draw(st.floats(0.05, 1.45))
    return pair, topo, rot, theta0


def _run(pair, topo, rot, theta0, **kw):
    kw.setdefault("rtol", 1e-7)
    kw.setdefault("atol", 1e-10)
    return simulate3d(pair, topo, theta0, orientation=rot, **kw)


@SETTINGS
@given(encounters())
def test_forces_work_and_gaps(case):
    pair, topo, rot, theta0 = case
    result = _run(pair, topo, rot, theta0)
    assert result.status == "separated"
    path = result.path
    held = path[path.stage != "NC"]
    tol = 1e-9
    assert np.all(held.f_n_min >= -tol)
    assert np.all(held.cone <= tol)
    # at a stick-slip switch v·û is the stick guard, located to a few TOL of its scale 1:
    # f·v there is −|f|·O(TOL) (measured −1.8e-11 with |f| = 0.086, v·û = −2e-10)
    assert np.all(held.slip_work >= -10 * TOL * np.abs(held.f_t) - 1e-14)
    # a grazing pass shallower than the dense-output resolution can go unseen
    unseen = (MAX_TURN / (2 * SUBSTEPS)) ** 2 / (pair.kappa * pair.lam)
    if pair.closure == "consistent":  # κ = 1: −f·v and the O(ξ) terms (simulate.power)
        assert np.all(held.power <= held.power_order_xi + 1e-12)
        assert np.all(path.gap_margin >= -unseen)
    elif "PT" not in set(result.events.label):  # a bump passed through sits above the gap
        assert np.all(path.gap_margin >= -max(unseen, 1e-5))
    t = path["T"].to_numpy()
    assert np.all(np.diff(t) >= 0)
    same = np.flatnonzero(np.diff(t) == 0)  # transitions: the state does not jump
    for col in ("theta_rad", "azimuth_rad", "phi1_rad", "phi2_rad"):
        v = path[col].to_numpy()
        assert np.all(np.abs(v[same + 1] - v[same]) <= 1e-9), col
    # the orientation is turned back onto the touching caps at events
    # (Dynamics3D.project): by integration error, ≲ 10·rtol
    for col in ("q1_w", "q1_x", "q1_y", "q1_z"):
        v = path[col].to_numpy()
        assert np.all(np.abs(v[same + 1] - v[same]) <= 1e-6), col


def test_paper_closure_pivot_does_the_work_of_its_cap_factor():
    """With κ = 2 a descending pivot's normal force does work (1 + λ)(1 − κ)F ξ̇/2 > 0
    (docs/contact3d.md, §9); with κ = 1 the same start does none."""
    topo = hard_core(57, 0.6 * D(29), LogNormal(0.03, 0.3), 0.0057, seed=3)
    rot = Rotation.random(random_state=3)
    for closure, positive in (("paper", True), ("consistent", False)):
        pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.25, closure=closure)
        path = _run(pair, topo, rot, 0.45).path
        pivot = path[(path.stage == "L") & (path["mode"] == "rolling")]
        assert len(pivot)
        beyond = (pivot.power - pivot.power_order_xi).max()  # rolling: no −f·v term
        assert (beyond > 1e-4) if positive else (beyond <= 1e-12)


def _mirror_case(topo, rot, theta0):
    """Surface mirrored through the body plane that the start puts in the plane of
    motion (lab x–z at azimuth 0, normal ŷ)."""
    normal = rot.as_matrix().T @ np.array([0.0, 1.0, 0.0])
    return topo.mirrored(normal)


def _at_common_times(a_run, b_run):
    """Both runs at 40 common times (their solvers take different steps: the error norms
    of mirrored or turned quaternions differ), each from its own dense output."""
    end = min(a_run().path["T"].iloc[-1], b_run().path["T"].iloc[-1])
    times = np.linspace(0.0, end, 40)
    return a_run(times=times), b_run(times=times)


@SETTINGS
@given(encounters())
def test_mirror_image_runs_as_the_mirror_image(case):
    pair, topo, rot, theta0 = case
    mirror = _mirror_case(topo, rot, theta0)
    a, b = _at_common_times(
        lambda **kw: _run(pair, topo, rot, theta0, record=False, **kw),
        lambda **kw: _run(pair, mirror, rot, theta0, record=False, **kw),
    )
    assert a.stage_sequence() == b.stage_sequence()
    # the same physical path integrated on different steps: both within rtol 1e-7 of it
    for col, sign in (
        ("theta_rad", 1),
        ("xi", 1),
        ("azimuth_rad", -1),
        ("beta1_side_rad", -1),
        ("omega_side", -1),
    ):
        assert np.allclose(a.times[col], sign * b.times[col], rtol=0, atol=1e-6, equal_nan=True), (
            col
        )
    side = ~a.events.side_rad.isna()
    assert np.allclose(np.sin(a.events.side_rad[side]), -np.sin(b.events.side_rad[side]), atol=1e-6)


@SETTINGS
@given(encounters(), st.floats(-math.pi, math.pi))
def test_turning_about_the_vertical_changes_only_the_azimuth(case, chi):
    pair, topo, rot, theta0 = case
    turn = Rotation.from_rotvec([0.0, 0.0, chi])
    a, b = _at_common_times(
        lambda **kw: _run(pair, topo, rot, theta0, record=False, **kw),
        lambda **kw: _run(pair, topo, turn * rot, theta0, record=False, azimuth0=chi, **kw),
    )
    assert a.stage_sequence() == b.stage_sequence()
    for col in ("theta_rad", "xi", "beta1_rad", "f_n"):
        assert np.allclose(a.times[col], b.times[col], rtol=0, atol=1e-6, equal_nan=True), col
    shift = np.remainder(b.times.azimuth_rad - a.times.azimuth_rad - chi + math.pi, 2 * math.pi)
    assert np.allclose(shift, math.pi, atol=1e-6)


@settings(
    max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(encounters())
def test_tolerance_independence(case):
    pair, topo, rot, theta0 = case
    loose = _run(pair, topo, rot, theta0, rtol=1e-6, atol=1e-9, record=False)
    tight = _run(pair, topo, rot, theta0, rtol=1e-10, atol=1e-13, record=False)
    assert loose.stage_sequence() == tight.stage_sequence()
    keep = lambda ev: ev[~ev.label.isin(["S", "R", "PT", "AL"])]  # noqa: E731
    a, b = keep(loose.events), keep(tight.events)
    assert np.max(np.abs(a.theta_rad.to_numpy() - b.theta_rad.to_numpy())) <= 30 * 1e-6
    assert np.max(np.abs(a.xi.to_numpy() - b.xi.to_numpy())) <= 1e-6
