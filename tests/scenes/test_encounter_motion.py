"""EncounterPath: kind ``pair`` moved by ``model.encounter`` (sedtrack.scenes.motion)."""

import math
import re

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.columns import read_table
from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter import encounter
from sedtrack.scenes.motion import _smooth_pieces, piecewise_cubic
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import simulate, truth_table
from tests.scenes.conftest import A, make

MU = 0.05  # Pa s: a1/u1⁰ ≈ 6.9 ms, so a whole encounter at start s = 20 lasts ≈ 0.34 s
RHO, RHO1, RHO2, G = 1112.0, 2154.0, 1134.0, 9.80665  # conftest's fluid and spheres
ROUGH = {"small_m": 0.012 * A, "large_m": 0.06 * A, "spacing_deg": 45.0}  # figure 4's pair


def _doc(duration_s=0.2, rough=False, **motion):
    doc = make(duration_s=duration_s)
    doc["fluid"]["viscosity_Pa_s"] = MU
    if rough:
        doc["heavy"]["roughness"] = dict(ROUGH)
        doc["heavy"]["friction"] = 0.15
    doc["motion"] = {"model": "encounter", "offset": 0.5, "contact_s": 0.1, **motion}
    for cam in doc["cameras"].values():
        cam["frame_rate_hz"] = 20.0
    return doc


def _stokes(rho_s):
    """Isolated Stokes settling speed 2(ρs − ρ)g a²/(9μ) of a conftest sphere (m/s)."""
    return 2 * (rho_s - RHO) * G * A**2 / (9 * MU)


@pytest.mark.parametrize("rough", [False, True])
def test_truth_follows_the_encounters_relative_path(rough):
    scene = scene_from_dict(_doc(rough=rough, azimuth_deg=30.0, beta0_deg=-10.0))
    params = scene.contact_params()
    assert params.has_large == rough
    run = encounter(params, 0.5, math.radians(-10.0))
    assert run.status == ("separated" if rough else "no contact")
    p = run.path
    t = 0.1 + p["T"].to_numpy() * A / _stokes(RHO1)  # T = (t − contact_s)·u1⁰/a1
    d = truth_table(scene, t)
    # at the model's own output points the splines are exact: θ, ξ recomputed from the
    # SI centres match to rounding (metres of order 1e-2 carry ~1e-18 m of error, so
    # ξ = 2δ/(a1+a2) ~ 1e-2 is good to ~1e-12 relative; 1e-9 leaves margin)
    assert np.abs(d.theta.to_numpy() - p.theta.to_numpy()).max() < 1e-9
    assert np.abs(d.xi.to_numpy() / p.xi.to_numpy() - 1).max() < 1e-9
    assert np.abs(d.phi1.to_numpy() - p.phi1.to_numpy()).max() < 1e-12
    assert np.abs(d.phi2.to_numpy() - p.phi2.to_numpy()).max() < 1e-12
    # the light sphere sits at light_centre_m (default origin) at T = 0
    at0 = truth_table(scene, np.array([0.1]))
    assert np.abs(at0[["x2", "y2", "z2"]].to_numpy()).max() < 1e-15


@pytest.mark.parametrize("rough", [False, True])
def test_interpolation_between_output_points(rough):
    """Leave-one-out: splines through every other output point, checked at the others.

    This is the error at twice the spacing the scene uses; the not-a-knot cubic's error
    is O(h⁴), so the scene's own is about 16 times smaller.  Measured at 2h (smooth,
    rough): θ 9.9e-7, 7.0e-7 rad; ξ 2.5e-6, 1.3e-6.  Bounds: θ < 5e-6 rad, ξ < 1e-5
    (≈ 16 nm at a = 3.18 mm, far below a pixel); linear interpolation misses by
    4.5e-4, 1.9e-4 rad, so the test can fail.
    """
    params = (
        ContactParams(
            xi_L=0.06,
            xi_S=0.012,
            phi_L=math.radians(45.0),
            gamma=0.02,
            lam=1.0,
            mu_f=0.15,
            closure="paper",
        )
        if rough
        else ContactParams(xi_L=None, xi_S=None, phi_L=None, gamma=0.02, lam=1.0, mu_f=0.0)
    )
    p = encounter(params, 0.5, 0.0).path
    big_t = p["T"].to_numpy()
    keep = np.zeros(len(big_t), dtype=bool)
    for piece in _smooth_pieces(big_t):
        idx = np.arange(piece.start, piece.stop)
        keep[idx[::2]] = keep[idx[-1]] = True
    cols = p[["x1", "z1", "x2", "z2"]].to_numpy()
    x1, z1, x2, z2 = piecewise_cubic(big_t[keep], cols[keep])(big_t[~keep]).T
    theta = np.arctan2(x1 - x2, z1 - z2)  # x1 − x2 = r̂ (sin θ, cos θ)
    xi = np.hypot(x1 - x2, z1 - z2) - 2.0  # λ = 1: r̂ = s over a1
    assert np.abs(theta - p.theta[~keep]).max() < 5e-6
    assert np.abs(xi - p.xi[~keep]).max() < 1e-5


def test_centre_of_mass_settles_at_the_far_field_speed():
    """Far apart each sphere moves with its isolated Stokes velocity plus the Stokeslet
    of the other's force, u_i = u_i⁰ĝ + (3 a_j u_j⁰/4r)(ĝ + (ĝ·e)e) (Happel & Brenner's
    method of reflections), independent of the model's mobility functions; the next
    terms are O((a/r)³) = 1e-6 at r = 100 a (measured: 1.8e-7 u1⁰ on the centre of mass).
    The bound 1e-5 u1⁰ also covers the finite difference; the Stokeslet itself is
    5.4e-3 u1⁰ on the centre of mass there, so isolated speeds alone would fail it."""
    scene = scene_from_dict(
        _doc(duration_s=0.2, offset=2.0, azimuth_deg=30.0, start_distance_m=100 * A, contact_s=0.7)
    )
    lo, hi, status = scene.motion.time_span(scene.pair_scales, scene.contact_params())
    assert status == "no contact"
    dt = 1e-4 * (hi - lo)
    tr = scene.trajectory(np.array([lo, lo + dt]))
    v1 = (tr.heavy[1] - tr.heavy[0]) / dt
    v2 = (tr.light[1] - tr.light[0]) / dt
    u1, u2 = _stokes(RHO1), _stokes(RHO2)
    down = np.array([0.0, 0.0, -1.0])
    r = tr.light[0] - tr.heavy[0]
    dist = np.linalg.norm(r)
    e = r / dist
    assert dist == pytest.approx(100 * A, rel=1e-9)

    def stokeslet(a_u):
        return 3 * a_u / (4 * dist) * (down + (down @ e) * e)

    m1, m2 = RHO1, RHO2  # equal radii: masses in proportion to densities
    v_cm = (m1 * v1 + m2 * v2) / (m1 + m2)
    far = (m1 * (u1 * down + stokeslet(A * u2)) + m2 * (u2 * down + stokeslet(A * u1))) / (m1 + m2)
    assert np.abs(v_cm - far).max() < 1e-5 * u1
    assert np.abs(v1 - u1 * down - stokeslet(A * u2)).max() < 1e-5 * u1
    assert np.abs(v2 - u2 * down - stokeslet(A * u1)).max() < 1e-5 * u1


def test_azimuth_rotates_the_motion_about_the_vertical():
    t = np.linspace(0.0, 0.2, 7)
    base = truth_table(scene_from_dict(_doc(azimuth_deg=0.0)), t)
    psi = math.radians(70.0)
    turned = truth_table(scene_from_dict(_doc(azimuth_deg=70.0)), t)
    rot = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    for k in ("1", "2"):
        xy = base[[f"x{k}", f"y{k}"]].to_numpy() @ rot.T
        assert np.abs(turned[[f"x{k}", f"y{k}"]].to_numpy() - xy).max() < 1e-15
        assert np.array_equal(turned[f"z{k}"], base[f"z{k}"])
    assert np.abs(base.y1).max() == 0.0 and np.abs(base.x1).max() > A  # ψ = 0: the x–z plane
    for col in ("theta", "xi", "phi1", "phi2"):
        assert np.abs(turned[col] - base[col]).max() < 1e-9


def test_offset_in_metres_is_the_scaled_offset():
    t = np.linspace(0.0, 0.2, 5)
    doc = _doc()
    del doc["motion"]["offset"]
    doc["motion"]["offset_m"] = 0.5 * A  # Δŷ0 = 2Δy0/(a1 + a2) = 0.5 for a1 = a2 = A
    a = truth_table(scene_from_dict(doc), t)
    b = truth_table(scene_from_dict(_doc()), t)
    assert np.abs(a.theta - b.theta).max() < 1e-12


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"ofset": 0.5}, r"unknown key\(s\) \['ofset'\]; valid keys: .*'offset_m'"),
        ({"offset": -0.5}, r"motion.offset = -0.5: must be ≥ 0 .*azimuth_deg"),
        ({"offset_m": 1e-3}, r"exactly one of offset_m \(m\) and offset"),
        ({"start_distance_m": 2 * A}, r"motion.start_distance_m = 0.00636: must be in"),
        ({"offset": 11.0}, r"motion.offset = 11.0: must be below half the start distance"),
        ({"contact_s": 5.0}, r"the cameras need .* shift motion.contact_s"),
        (
            {"model": "encounters"},
            r"model = 'encounters': must be one of \['contact', 'encounter'\]",
        ),
        ({"closure": "nope"}, r"closure = 'nope'"),
    ],
)
def test_bad_keys_are_refused_by_name(change, message):
    with pytest.raises(ValueError, match=message):
        scene_from_dict(_doc(**change))


@pytest.mark.parametrize("beta0_deg", [-50.0, 85.0])
def test_beta0_of_any_value_is_folded_by_the_bump_spacing(beta0_deg):
    # the bumps repeat every ΦL = 45°: −50° and +85° are the bump at −5° (issue 15),
    # so the truth is that scene's, exactly
    t = np.linspace(0.0, 0.2, 9)
    got = truth_table(scene_from_dict(_doc(rough=True, beta0_deg=beta0_deg)), t)
    ref = truth_table(scene_from_dict(_doc(rough=True, beta0_deg=-5.0)), t)
    pd.testing.assert_frame_equal(got, ref, check_exact=False, rtol=1e-12, atol=1e-15)


def test_a_head_on_smooth_pair_that_never_separates_is_refused():
    # offset 0, no roughness: θ stays 0 and the gap closes forever (a fixed point), so
    # the path ends at the approach and frames after it have no truth
    with pytest.raises(ValueError, match=r"stopped early with status 'fixed point'"):
        scene_from_dict(_doc(offset=0.0, contact_s=0.0))


def test_the_light_spheres_roughness_is_refused():
    doc = _doc()
    doc["light"]["roughness"] = dict(ROUGH)
    with pytest.raises(ValueError, match=r"light.roughness: .* give heavy.roughness"):
        scene_from_dict(doc)


def test_simulated_truth_is_the_motion(tmp_path):
    doc = _doc(duration_s=0.1, contact_s=0.05)
    for cam in doc["cameras"].values():
        cam["resolution"] = [48, 32]
    scene = scene_from_dict(doc)
    out = simulate(scene, tmp_path / "enc")
    truth = read_table(out / "truth.csv")
    ref = truth_table(scene, truth.t.to_numpy())
    assert np.abs(truth.theta - ref.theta).max() < 1e-12
    assert (
        np.abs(
            truth[["x1", "z1", "x2", "z2"]].to_numpy() - ref[["x1", "z1", "x2", "z2"]].to_numpy()
        ).max()
        < 1e-15
    )
    lab = (out / "experiment.toml").read_text()
    assert not re.search(r"^\s*(offset|offset_m|beta0_deg|start_distance_m) =", lab, re.M)
