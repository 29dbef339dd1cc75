"""``sedtrack compare``: a tracked sample against its own simulation, and against wrong ones."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.commands.simulate import truth_table
from sedtrack.compare import (
    REPORT_FILE,
    load_inputs,
    overlap,
    residual_table,
    write_compare_report,
)
from sedtrack.io import write_csv, write_json
from sedtrack.scene import scene_from_dict

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
SAMPLE = SAMPLES / "pair_contact"
SCENE = SAMPLES / "pair_contact.toml"

#: The tracker's noise on this sample is θ 0.0005°, ξ 9e-5, φ 0.13°, r1 − r2 0.29 µm RMS
#: (measured against its truth.csv); the bounds leave a factor of about 4 for codec and
#: platform differences and are still 10–1000× below what a wrong scene leaves (below).
NOISE_BOUND = {"theta": 0.005, "xi": 5e-4, "phi1": 0.5, "phi2": 0.5, "gap": 1.5,
               "r1 - r2": 1.5}


@pytest.fixture(scope="module")
def tracked(tmp_path_factory) -> Path:
    """pair_contact tracked into a temporary output root; its output folder."""
    out = tmp_path_factory.mktemp("tracked")
    assert main(["track", str(SAMPLE), "-o", str(out)]) == 0
    return out / SAMPLE.name


def scene_truth(folder: Path, t: np.ndarray, **changes) -> Path:
    """A simulation folder holding the truth table of pair_contact's scene at ``t``
    (the table ``sedtrack simulate`` writes, without rendering video), with
    ``changes`` = {"table.key": value} applied to the scene file first."""
    data = tomllib.loads(SCENE.read_text())
    for where, value in changes.items():
        table, key = where.split(".")
        data[table][key] = value
    folder.mkdir()
    write_csv(folder / "truth.csv", truth_table(scene_from_dict(data), t))
    return folder


def rms(table: pd.DataFrame) -> dict[str, float]:
    return dict(zip(table["quantity"], table["rms"], strict=True))


def test_the_sample_against_its_own_truth_is_at_tracking_noise(tracked, tmp_path, capsys):
    out = tmp_path / "own.html"
    assert main(["compare", str(tracked), str(SAMPLE), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"report: {out}" in printed and "r1 - r2" in printed
    inputs = load_inputs(tracked, SAMPLE)
    (ref,) = inputs.references
    table = residual_table(*overlap(inputs.pair, ref.table))
    got = rms(table)
    for quantity, bound in NOISE_BOUND.items():
        assert got[quantity] < bound, (quantity, got[quantity])
    assert (table["rows"] > 300).all()  # 385 frames, nearly all usable
    page = out.read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert page.count("data:image/png;base64,") == 4
    assert "http://" not in page and "https://" not in page and "<script" not in page


def test_a_simulation_of_the_scene_matches_and_a_wrong_one_does_not(tracked, tmp_path):
    t = load_inputs(tracked, SAMPLE).references[0].table["t"].to_numpy()
    same = rms(write_compare_report(tmp_path / "same.html", load_inputs(
        tracked, scene_truth(tmp_path / "same", t)))["simulation"])
    for quantity, bound in NOISE_BOUND.items():
        assert same[quantity] < bound, (quantity, same[quantity])
    for name, change in (("beta0", {"motion.beta0_deg": -20.0}),
                         ("friction", {"heavy.friction": 0.3})):
        sim = scene_truth(tmp_path / name, t, **change)
        wrong = rms(write_compare_report(tmp_path / f"{name}.html",
                                         load_inputs(tracked, sim))["simulation"])
        # a wrong contact scene moves θ by degrees and the pair by hundreds of µm (β0 −20°:
        # θ 6.2°, φ1 9.0°, φ2 4.7°, r1 − r2 700 µm; μf 0.3: θ 4.0°, φ1 2.1°, φ2 3.4°,
        # 450 µm RMS): every one more than 4× the noise bound, so ≥ 16× the noise itself
        for quantity in ("theta", "phi1", "phi2", "r1 - r2"):
            assert wrong[quantity] > 4 * NOISE_BOUND[quantity], (name, quantity, wrong)


def test_the_default_report_sits_beside_the_pair_table_and_is_never_overwritten(tracked):
    default = tracked / REPORT_FILE
    try:
        assert main(["compare", str(tracked), str(SAMPLE / "truth.csv")]) == 0
        assert default.is_file()
        before = default.read_bytes()
        assert main(["compare", str(tracked), str(SAMPLE)]) == 2  # exists: refused
        assert default.read_bytes() == before
        assert main(["compare", str(tracked), str(SAMPLE), "--force"]) == 0
    finally:
        default.unlink(missing_ok=True)


def test_bad_input_gives_messages(tracked, tmp_path, capsys):
    cases = [
        ([str(tmp_path / "nowhere"), str(SAMPLE)], "not a folder"),
        ([str(tmp_path), str(SAMPLE)], "no pair table"),
        ([str(tracked), str(tmp_path)], "no truth.csv"),
        ([str(tracked), str(tmp_path / "missing.csv")], "no such simulation"),
        ([str(tracked), str(SAMPLE / "experiment.toml")], "experiment.toml"),
        ([str(tracked), str(SAMPLE), "--time-offset", "1000", "-o", str(tmp_path / "x.html")],
         "no measured instant"),
        ([str(tracked)], "nothing to compare with"),
        ([str(tracked), "--model"], "no fit results"),
    ]
    for argv, message in cases:
        assert main(["compare", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (argv, err)
    assert not (tmp_path / "x.html").exists()


def test_help_teaches(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    text = capsys.readouterr().out
    for needed in ("sedtrack track", "sedtrack simulate", "truth.csv", "--time-offset",
                   "--force", "Examples"):
        assert needed in text


def fits_json(outdir: Path, status: str = "converged", **values) -> None:
    """A fits.json as `sedtrack run` writes it (sedtrack.steps), with fit (b)'s values."""
    est = {"beta0_deg": 0.0, "mu_f": 0.15, "xi_L": 0.06, "theta0_deg": 10.0, "c1_deg": 0.0,
           "c2_deg": 0.0, **values}
    write_json(outdir / "fits.json", {
        "settings": {"schema_version": 1, "source": "fit.toml",
                     "contact": {"xi_S": 0.012, "phi_L_deg": 45.0, "closure": "paper"}},
        "theta0_deg": est["theta0_deg"],
        "fits": {"rotations": {"status": status, "estimates": [
            {"name": k, "value": v} for k, v in est.items()]}}})


def test_the_model_with_the_true_parameters_matches_and_with_wrong_ones_does_not(tracked,
                                                                                 tmp_path):
    # pair_contact was rendered from the contact model with figure 4's pair (its scene
    # file): fit (b)'s values set to that truth must reproduce the track to tracking
    # noise, once the clock is aligned by θ (the scene holds the pair still at θ0 for
    # its first second: t_c = 1 s)
    out = tmp_path / "out"
    out.mkdir()
    for name in ("pair.csv", "track.json"):
        shutil.copy(tracked / name, out / name)
    fits_json(out)
    inputs = load_inputs(out, model=True)
    (ref,) = inputs.references
    assert ref.label == "contact model" and "t_c = 1 s" in ref.note
    good = rms(write_compare_report(tmp_path / "model.html", inputs)["contact model"])
    for quantity, bound in NOISE_BOUND.items():
        assert good[quantity] < bound, (quantity, good[quantity])
    fits_json(out, beta0_deg=-20.0)
    bad = rms(write_compare_report(tmp_path / "bad.html",
                                   load_inputs(out, model=True))["contact model"])
    for quantity in ("theta", "phi1", "r1 - r2"):
        assert bad[quantity] > 4 * NOISE_BOUND[quantity], (quantity, bad)
    fits_json(out, status="at bound: xi_L")
    with pytest.raises(ValueError, match="not converged"):
        load_inputs(out, model=True)
