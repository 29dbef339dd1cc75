"""experiment.toml values a lab could type that no experiment can have are refused, each
with a message naming the field, the value and what is allowed."""

import re
from dataclasses import replace

import pytest

from sedtrack.files.experiment import read_experiment, write_experiment
from sedtrack.scenes.scene import experiment_from_scene, scene_from_dict
from tests.scenes.conftest import make


def experiment(kind="pair"):
    return experiment_from_scene(scene_from_dict(make(kind)))


def test_sphere_ids_are_distinct_and_pairs_have_two_spheres():
    exp = experiment()
    heavy = exp.sphere(1)
    with pytest.raises(ValueError, match=r"spheres.id = \[1, 1\]: each id .* at most once"):
        replace(exp, spheres=(heavy, heavy))
    for kind in ("pair", "inverted-pair"):
        exp = experiment(kind)
        with pytest.raises(
            ValueError,
            match=rf"spheres: 1 sphere\(s\) for kind '{kind}': "
            "must be exactly 2",
        ):
            replace(exp, spheres=(exp.sphere(1),))


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), 1e300])
def test_times_must_be_finite_and_within_a_lab_s_range(value):
    # within 1e9 s of zero a double still resolves 1e-7 s, far below a frame
    exp = experiment("inverted-pair")
    with pytest.raises(
        ValueError,
        match=rf"inversion_s = {re.escape(repr(value))}: must be in \[-1e\+09, 1e\+09\] s",
    ):
        replace(exp, inversion_s=value)
    side = exp.camera("side")
    with pytest.raises(
        ValueError,
        match=rf"time_offset_s = {re.escape(repr(value))}: must be in \[-1e\+09, 1e\+09\] s",
    ):
        replace(side, time_offset_s=value)


def test_camera_centre_is_three_finite_metres():
    side = experiment().camera("side")
    with pytest.raises(
        ValueError,
        match=r"cameras.side.centre_m = \(0.001,\): must be "
        r"\[x, y, z\] in m",
    ):
        replace(side, centre_m=(0.001,))
    with pytest.raises(
        ValueError, match=r"cameras.side.centre_m = nan: must be in \[-1000, 1000\] m"
    ):
        replace(side, centre_m=(0.0, float("nan"), 0.0))


def test_a_nan_in_the_file_is_refused_on_reading(tmp_path):
    write_experiment(tmp_path, experiment("inverted-pair"))
    path = tmp_path / "experiment.toml"
    text = path.read_text()
    key = next(line for line in text.splitlines() if line.startswith("inversion_s"))
    path.write_text(text.replace(key, "inversion_s = nan"))
    with pytest.raises(ValueError, match="inversion_s = nan: must be in"):
        read_experiment(tmp_path)
