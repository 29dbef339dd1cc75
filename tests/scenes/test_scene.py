"""Scene files are validated with messages that name the key; impossible scenes refused."""

import math

import pytest

from sedtrack.files.experiment import experiment_toml, read_experiment, write_experiment
from sedtrack.files.units import G_STANDARD
from sedtrack.scenes.motion import InvertedPairFall, PlaneFall
from sedtrack.scenes.render import scene_background
from sedtrack.scenes.scene import experiment_from_scene, read_scene, scene_from_dict
from tests.scenes.conftest import A, make


@pytest.mark.parametrize("kind", ["pair", "plane", "inverted-pair"])
def test_each_kind_builds(kind):
    scene = scene_from_dict(make(kind))
    assert scene.kind == kind
    assert (scene.light is None) == (kind == "plane")


def test_unknown_key_lists_valid_keys():
    doc = make()
    doc["heavy"]["radius"] = 1e-3
    with pytest.raises(ValueError, match=r"heavy.*unknown key\(s\) \['radius'\].*radius_m"):
        scene_from_dict(doc)
    doc = make(colour="red")
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['colour'\]; valid keys: .*seed"):
        scene_from_dict(doc)


def test_missing_key_is_named():
    doc = make()
    del doc["light"]["density_kg_m3"]
    with pytest.raises(ValueError, match=r"light.*missing key\(s\) \['density_kg_m3'\]"):
        scene_from_dict(doc)


def test_wrong_type_is_named():
    doc = make()
    doc["cameras"]["side"]["frame_rate_hz"] = "fast"
    with pytest.raises(ValueError, match=r"cameras.side: frame_rate_hz = 'fast': must be a number"):
        scene_from_dict(doc)


def test_unknown_effect_lists_kinds():
    doc = make()
    doc["cameras"]["side"]["effects"] = [{"kind": "bloom"}]
    with pytest.raises(ValueError, match=r"unknown effect kind 'bloom'.*noise"):
        scene_from_dict(doc)
    doc["cameras"]["side"]["effects"] = [{"kind": "noise", "sigma": -1.0}]
    with pytest.raises(ValueError, match=r"noise.sigma = -1.0: must be > 0"):
        scene_from_dict(doc)
    doc["cameras"]["side"]["effects"] = [{"kind": "noise", "sigma": 1.0, "seed": 2}]
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['seed'\]; valid keys: \['sigma'\]"):
        scene_from_dict(doc)


def test_overlapping_spheres_are_refused():
    doc = make()
    doc["motion"]["heavy_m"][1] = [-1.9 * A, 0.0, 0.0]  # 1.9 a < a1 + a2 = 2 a
    with pytest.raises(ValueError, match=r"overlap.*centre distance"):
        scene_from_dict(doc)


def test_light_faster_than_heavy_is_refused():
    doc = make()
    doc["light"]["radius_m"] = 2 * A  # λ = 2, γ = 22/1042: λ²γ = 0.084 < 1: fine
    doc["motion"]["light_m"] = [[0.0, 0.0, -3 * A], [0.0, 0.0, -3 * A]]
    scene_from_dict(doc)
    doc["light"]["radius_m"] = 8 * A  # λ²γ = 64·0.0211 = 1.35 ≥ 1
    doc["motion"]["light_m"] = [[0.0, 0.0, -20 * A], [0.0, 0.0, -20 * A]]
    # named by the scene file's keys, not PairScales' fields
    with pytest.raises(
        ValueError,
        match=r"light.radius_m = 0.02544 and light.density_kg_m3 = "
        r".* heavy.radius_m = .* give λ²γ = 1.35.* ≥ 1.*swap \[heavy\] and "
        r"\[light\]",
    ):
        scene_from_dict(doc)


def test_pair_scales_of_a_plane_scene_is_a_value_error_naming_the_kind():
    with pytest.raises(ValueError, match=r"kind 'plane' has one sphere"):
        _ = scene_from_dict(make("plane")).pair_scales


@pytest.mark.parametrize("kind", ["pair", "plane", "inverted-pair"])
def test_scales_come_from_the_spheres_and_standard_gravity(kind):
    scene = scene_from_dict(make(kind))
    a1, rho1 = scene.heavy.radius_m, scene.heavy.density_kg_m3
    rho, mu = scene.fluid.density_kg_m3, scene.fluid.viscosity
    # Stokes drag balances buoyant weight in standard gravity, eq. (2.6); a few roundings
    # of numbers of order 1 apart, so 1e-14
    weight = 4.0 / 3.0 * math.pi * a1**3 * (rho1 - rho) * G_STANDARD
    assert 6.0 * math.pi * mu * a1 * scene.stokes_velocity == pytest.approx(weight, rel=1e-14)
    if scene.light is None:
        return
    scales = scene.pair_scales  # λ, γ: the definitions, equal up to one rounding
    assert scales.u10_m_s == scene.stokes_velocity and scales.gravity_m_s2 == G_STANDARD
    assert scales.lam == pytest.approx(scene.light.radius_m / a1, rel=1e-15)
    assert scales.gamma == pytest.approx(
        (scene.light.density_kg_m3 - rho) / (rho1 - rho), rel=1e-15
    )


@pytest.mark.parametrize(
    "where, key, value, pattern",
    [
        ("heavy", "radius_m", -1e-3, r"radius_m = -0.001: must be > 0 m"),
        ("light", "radius_m", 0.0, r"radius_m = 0.0: must be > 0 m"),
        ("fluid", "density_kg_m3", -5.0, r"fluid.density_kg_m3 = -5.0: must be > 0"),
        ("fluid", "viscosity_Pa_s", -1.0, r"fluid.viscosity_Pa_s = -1.0: must be > 0"),
        (None, "duration_s", -1.0, r"duration_s = -1.0: must be in"),
    ],
)
def test_negative_sizes_are_refused(where, key, value, pattern):
    doc = make()
    (doc[where] if where else doc)[key] = value
    with pytest.raises(ValueError, match=pattern):
        scene_from_dict(doc)


def test_negative_resolution_and_scale_are_refused():
    doc = make()
    doc["cameras"]["side"]["resolution"] = [-64, 48]
    with pytest.raises(ValueError, match=r"cameras.side.resolution = \(-64, 48\)"):
        scene_from_dict(doc)
    doc = make()
    doc["cameras"]["top"]["scale_px_per_m"] = -3.0
    with pytest.raises(ValueError, match=r"cameras.top.scale_px_per_m = -3.0: must be > 0"):
        scene_from_dict(doc)


def test_sphere_lighter_than_fluid_cannot_settle():
    doc = make("plane")
    doc["heavy"]["density_kg_m3"] = 1000.0
    with pytest.raises(ValueError, match=r"heavy.density_kg_m3 = 1000.0: must exceed"):
        scene_from_dict(doc)


def test_gap_must_be_positive():
    doc = make("inverted-pair")
    doc["motion"]["gap0_m"] = -1e-6
    with pytest.raises(ValueError, match=r"\[?motion.*gap0_m = -1e-06: must be > 0"):
        scene_from_dict(doc)


def test_viscosity_table_interpolates_in_log_and_checks_range():
    doc = make()
    doc["fluid"] = {
        "density_kg_m3": 1112.0,
        "temperature_C": 23.5,
        "viscosity_table": {"temperature_C": [22.0, 25.0], "viscosity_Pa_s": [40.37, 34.22]},
    }
    mu = scene_from_dict(doc).fluid.viscosity
    assert mu == pytest.approx(math.sqrt(40.37 * 34.22), rel=1e-12)  # midpoint in ln μ
    # at a node, the node's value to the last digit (exp(ln 40.37) is 40.370000000000005)
    for node, value in ((22.0, 40.37), (25.0, 34.22)):
        doc["fluid"]["temperature_C"] = node
        assert scene_from_dict(doc).fluid.viscosity == value
    doc["fluid"]["temperature_C"] = 30.0
    with pytest.raises(ValueError, match=r"temperature_C = 30.0: must be in \[22, 25\]"):
        scene_from_dict(doc)


def test_unknown_camera_and_kind():
    doc = make()
    doc["cameras"]["front"] = doc["cameras"]["side"]
    with pytest.raises(ValueError, match=r"camera\(s\) \['front'\]; valid: \['side', 'top'\]"):
        scene_from_dict(doc)
    with pytest.raises(ValueError, match=r"kind = 'triple'"):
        scene_from_dict({**make(), "kind": "triple"})


def test_read_scene_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("kind = 'pair'\nseed = [\n")
    with pytest.raises(ValueError, match="bad.toml: not valid TOML"):
        read_scene(bad)


@pytest.mark.parametrize("kind", ["pair", "plane", "inverted-pair"])
def test_experiment_toml_round_trip_and_holds_only_lab_knowledge(tmp_path, kind):
    doc = make(kind)
    doc["heavy"]["roughness"] = {"small_m": 1e-5, "large_m": 9.5e-5, "spacing_deg": 29.0}
    doc["heavy"]["friction"] = 0.15
    doc["cameras"]["side"]["effects"] = [
        {"kind": "pixel_aspect", "ratio": 0.9},
        {"kind": "interlacing", "field_order": "bottom"},
    ]
    scene = scene_from_dict(doc)
    exp = experiment_from_scene(scene)
    write_experiment(tmp_path, exp)
    back = read_experiment(tmp_path)
    assert back == exp
    text = experiment_toml(exp)
    for secret in (
        "roughness",
        "friction",
        "spacing",
        "gap0",
        "beta",
        "offset_m",
        "phi",
        "heavy_m",
        "small_m",
    ):
        assert secret not in text
    side = back.camera("side")
    assert side.scale_px_per_m == (0.9 * 3000.0, 3000.0)
    assert side.field_order == "bottom"
    if kind == "pair":
        assert back.inversion_s is None
    else:
        assert back.inversion_s == scene.motion.inversion_s
    assert (back.plane_z_m is not None) == isinstance(scene.motion, PlaneFall)
    assert isinstance(scene.motion, InvertedPairFall) == (kind == "inverted-pair")
    assert back.sphere(1).radius_m == A


def test_read_experiment_refuses_unknown_keys(tmp_path):
    write_experiment(tmp_path, experiment_from_scene(scene_from_dict(make())))
    path = tmp_path / "experiment.toml"
    path.write_text(path.read_text().replace("[fluid]", "[fluid]\ncolour = 'amber'"))
    with pytest.raises(ValueError, match=r"fluid: unknown key\(s\) \['colour'\]; valid keys"):
        read_experiment(tmp_path)
    with pytest.raises(ValueError, match="no experiment.toml"):
        read_experiment(tmp_path / "nowhere")


def test_seed_must_be_a_non_negative_integer():
    with pytest.raises(ValueError, match=r"seed = -2: must be an integer ≥ 0"):
        scene_from_dict(make(seed=-2))


def test_plane_band_has_an_exact_edge():
    scene = scene_from_dict(make("plane"))
    spec = scene.camera("side")
    bg = scene_background(scene, spec)
    _, edge, _ = spec.project([0.0, 0.0, scene.motion.plane_z_m])
    # the band covers rows above the face: its area per column is the edge row + ½
    covered = (bg[:, 0] - scene.background.grey) / (
        scene.background.plane_grey - scene.background.grey
    )
    assert covered.sum() == pytest.approx(float(edge) + 0.5, abs=1e-12)
    pair = scene_from_dict(make())
    assert scene_background(pair, pair.camera("side")) == 20


@pytest.mark.parametrize(
    ("module", "forbidden"),
    [
        # sedtrack.tracking reads experiment.toml with read_experiment (docs/architecture.md:
        # tracking imports neither model nor the renderer), nor the scene machinery
        (
            "sedtrack.files.experiment",
            (
                "model",
                "cv2",
                "scipy",
                "sedtrack.scenes.render",
                "sedtrack.scenes.motion",
                "sedtrack.scenes.scene",
            ),
        ),
        # the scene file's schema does not draw: the renderer is imported only to render
        ("sedtrack.scenes.scene", ("model", "cv2", "sedtrack.scenes.render")),
    ],
)
def test_what_reading_a_file_imports(module, forbidden):
    import subprocess
    import sys

    code = (
        f"import sys, {module}; "
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {forbidden!r} "
        f"or m in {forbidden!r}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_read_experiment_checks_values(tmp_path):
    write_experiment(tmp_path, experiment_from_scene(scene_from_dict(make())))
    path = tmp_path / "experiment.toml"
    text = path.read_text()
    path.write_text(text.replace("frame_rate_hz = 29.97", "frame_rate_hz = -29.97", 1))
    with pytest.raises(
        ValueError, match=r"cameras.side.frame_rate_hz = -29.97: must be in \[0.001"
    ):
        read_experiment(tmp_path)
    path.write_text(text.replace("radius_m = 0.00318", "radius_m = -0.00318", 1))
    with pytest.raises(
        ValueError, match=r"spheres\[1\].radius_m = -0.00318: must be in \[1e-09, 1\] m"
    ):
        read_experiment(tmp_path)
