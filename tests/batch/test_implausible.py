"""Implausible is a failure, and ranges mean it (issue 16, 4-6): a pair whose geometry
contradicts the views, an inversion instant that leaves no measurable fall, an unreadable
truth.csv (a warning naming it, the tracking kept), values too large for any lab."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sedtrack.cli import main
from sedtrack.files.experiment import read_experiment
from sedtrack.files.schema import load_pair
from sedtrack.fits.settings import find_fit_settings
from sedtrack.pipeline.batch import run_batch
from sedtrack.pipeline.steps import optional_truth
from tests.batch.steps import contact_pair_step, inverted_table_step, write_experiment_folder

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_swapped_side_and_top_videos_fail_the_folder_saying_why(tmp_path, capsys):
    # issue 16, 4: side and top files swapped gave exit 0 with θ pinned at 90° (47.9° off)
    folder = tmp_path / "pair_clean"
    shutil.copytree(REPO / "data_samples" / "pair_clean", folder)
    toml = folder / "experiment.toml"
    text = toml.read_text().replace('"side.mkv"', '"SIDE"').replace('"top.mkv"', '"side.mkv"')
    toml.write_text(text.replace('"SIDE"', '"top.mkv"'))
    assert main(["track", str(folder)]) == 1
    err = capsys.readouterr().err
    assert "turns 80° about the vertical" in err and "side and top videos swapped" in err
    assert not (folder / "sedtrack" / "pair.csv").exists()


@pytest.mark.slow
def test_an_inversion_instant_that_leaves_no_measurable_fall_fails_the_folder(tmp_path):
    # issue 16, 4: inversion_s = -1e6 gave ξ0 = 0.0 ± 0.0 and exit 0
    root = tmp_path / "root"
    folder = write_experiment_folder(root / "inv", "inverted-pair", "60 0.002")
    toml = folder / "experiment.toml"
    toml.write_text(toml.read_text().replace("inversion_s = 1.0", "inversion_s = -1000000.0"))
    res = run_batch(root, tmp_path / "out", steps={"inverted-pair": inverted_table_step}, jobs=1)
    (member,) = res.members
    assert member.status == "failed"
    assert "no estimator succeeded" in member.reason and "check t0" in member.reason


@pytest.mark.parametrize(
    "content, why",
    [
        (b"\xff\xfe\x00garbage\x00", "not a pair table CSV"),
        (b"t,x1\n0.0,1.0\n", "missing column"),
        (None, "at least two finite, increasing times"),
    ],
)
def test_a_bad_truth_csv_is_named_and_left_out(tmp_path, content, why):
    truth = tmp_path / "truth.csv"
    if content is None:  # the right columns, but one row
        load_pair(REPO / "data_samples" / "pair_clean" / "truth.csv").iloc[:1].to_csv(truth)
    else:
        truth.write_bytes(content)
    table, warnings = optional_truth(tmp_path)
    assert table is None and len(warnings) == 1
    assert str(truth) in warnings[0] and why in warnings[0]
    assert optional_truth(tmp_path / "nowhere") == (None, [])


@pytest.mark.slow
def test_a_bad_truth_csv_costs_the_pair_folder_nothing_but_the_comparison(tmp_path):
    # issue 16, 5: an unreadable optional truth.csv discarded the pair folder's tracking with
    # a raw UnicodeDecodeError or AttributeError that did not name the file
    root = tmp_path / "root"
    folder = write_experiment_folder(root / "pair", "pair", "10 -20 1")
    (folder / "truth.csv").write_bytes(b"\xff\xfe\x00garbage\x00")
    res = run_batch(root, tmp_path / "out", steps={"pair": contact_pair_step}, jobs=1)
    (member,) = res.members
    assert member.status == "ran", member.reason
    page = (tmp_path / "out" / "pair" / "report.html").read_text()
    assert str(folder / "truth.csv") in page and "comparison with the truth is left out" in page
    assert (tmp_path / "out" / "pair" / "pair.csv").exists()


def test_a_radius_no_lab_has_is_refused_naming_the_key(tmp_path):
    # issue 16, 6: radius_m = 1e308 ended in "OverflowError: cannot convert float infinity"
    folder = write_experiment_folder(tmp_path / "root" / "big", "pair", "1")
    toml = folder / "experiment.toml"
    toml.write_text(toml.read_text().replace("radius_m = 0.00318", "radius_m = 1e308", 1))
    with pytest.raises(
        ValueError, match=r"spheres\[1\].radius_m = 1e\+308: must be in \[1e-09, 1\] m"
    ):
        read_experiment(folder)
    toml.write_text(toml.read_text().replace("radius_m = 1e308", "radius_m = 0.5", 1))
    with pytest.raises(
        ValueError, match="is a radius of 5000 px, larger than the 64 × 48 px frame"
    ):
        read_experiment(folder)


def test_theta_bins_narrower_than_the_stated_minimum_are_refused(tmp_path):
    # issue 16, 6: bin_width_deg = 1e-5 was accepted and built 9e6 bins (1e-300 exhausted memory)
    fit = tmp_path / "fit.toml"
    fit.write_text(
        "schema_version = 1\n[contact]\nxi_S = 0.0057\nphi_L_deg = 29.0\n"
        "[separations]\nbin_width_deg = 1e-5\n"
    )
    with pytest.raises(ValueError, match=r"bin_width_deg = 1e-05: must be in \[0.1, 45\] degrees"):
        find_fit_settings(tmp_path)
