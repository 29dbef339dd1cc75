"""``sedtrack compare``: a tracked sample against its own simulation, and against wrong ones."""

from __future__ import annotations

import re
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.files.columns import read_table
from sedtrack.files.io import write_csv, write_json
from sedtrack.files.names import COMPARE_REPORT
from sedtrack.files.quality import Quality
from sedtrack.reporting.compare import (
    contact_time,
    load_inputs,
    overlap,
    residual_table,
    write_compare_report,
)
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import truth_table

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
SAMPLE = SAMPLES / "pair_contact"
SCENE = SAMPLES / "pair_contact.toml"

#: The tracker's noise on this sample is θ 0.0005°, ξ 9e-5, φ 0.13°, r1 − r2 0.29 µm RMS
#: (measured against its truth.csv); the bounds leave a factor of about 4 for codec and
#: platform differences and are still 10–1000× below what a wrong scene leaves (below).
NOISE_BOUND = {"theta": 0.005, "xi": 5e-4, "phi1": 0.5, "phi2": 0.5, "gap": 1.5, "r1 - r2": 1.5}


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


@pytest.mark.slow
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


@pytest.mark.slow
def test_a_simulation_of_the_scene_matches_and_a_wrong_one_does_not(tracked, tmp_path):
    t = load_inputs(tracked, SAMPLE).references[0].table["t"].to_numpy()
    same = rms(
        write_compare_report(
            tmp_path / "same.html", load_inputs(tracked, scene_truth(tmp_path / "same", t))
        )["simulation"]
    )
    for quantity, bound in NOISE_BOUND.items():
        assert same[quantity] < bound, (quantity, same[quantity])
    for name, change in (
        ("beta0", {"motion.beta0_deg": -20.0}),
        ("friction", {"heavy.friction": 0.3}),
    ):
        sim = scene_truth(tmp_path / name, t, **change)
        wrong = rms(
            write_compare_report(tmp_path / f"{name}.html", load_inputs(tracked, sim))["simulation"]
        )
        # a wrong contact scene moves θ by degrees and the pair by hundreds of µm (β0 −20°:
        # θ 6.2°, φ1 9.0°, φ2 4.7°, r1 − r2 700 µm; μf 0.3: θ 4.0°, φ1 2.1°, φ2 3.4°,
        # 450 µm RMS): every one more than 4× the noise bound, so ≥ 16× the noise itself
        for quantity in ("theta", "phi1", "phi2", "r1 - r2"):
            assert wrong[quantity] > 4 * NOISE_BOUND[quantity], (name, quantity, wrong)


@pytest.mark.slow
def test_the_default_report_sits_beside_the_pair_table_and_is_never_overwritten(tracked):
    default = tracked / COMPARE_REPORT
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
        (
            [str(tracked), str(SAMPLE), "--time-offset", "1000", "-o", str(tmp_path / "x.html")],
            "no measured instant",
        ),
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
    for needed in (
        "sedtrack track",
        "sedtrack simulate",
        "truth.csv",
        "--time-offset",
        "--force",
        "Examples",
        "SIM only",
    ):
        assert needed in text
    # `sedtrack run ROOT` reads ROOT/fit.toml itself; there is no ./fit.toml to name
    assert "--fit-settings fit.toml" not in text
    assert "sedtrack run data_samples -o demo" in text


def fits_json(
    outdir: Path, status: str = "converged", xi_S: float = 0.012, drop: str | None = None, **values
) -> None:
    """A fits.json as `sedtrack run` writes it (sedtrack.pipeline.steps), with fit (b)'s values
    (data_samples/fit.toml's [contact] and contact_xi), the estimate ``drop`` left out."""
    est = {
        "beta0_deg": 0.0,
        "mu_f": 0.15,
        "xi_L": 0.06,
        "theta0_deg": 10.0,
        "c1_deg": 0.0,
        "c2_deg": 0.0,
        **values,
    }
    est.pop(drop, None)
    write_json(
        outdir / "fits.json",
        {
            "settings": {
                "schema_version": 1,
                "source": "fit.toml",
                "contact": {"xi_S": xi_S, "phi_L_deg": 45.0, "closure": "paper"},
                "rotations": {"contact_xi": 0.065},
            },
            "theta0_deg": est["theta0_deg"],
            "fits": {
                "rotations": {
                    "status": status,
                    "estimates": [{"name": k, "value": v} for k, v in est.items()],
                }
            },
        },
    )


def model_folder(tracked: Path, out: Path) -> Path:
    """An output folder holding the tracked pair table and a fits.json of its truth."""
    out.mkdir()
    for name in ("pair.csv", "track.json"):
        shutil.copy(tracked / name, out / name)
    fits_json(out)
    return out


@pytest.mark.slow
def test_the_model_with_the_true_parameters_matches_and_with_wrong_ones_does_not(tracked, tmp_path):
    # pair_contact was rendered from the contact model with figure 4's pair (its scene
    # file): fit (b)'s values set to that truth must reproduce the track to tracking
    # noise, once the clock is aligned by θ (the scene holds the pair still at θ0 for
    # its first second: t_c = 1 s)
    out = model_folder(tracked, tmp_path / "out")
    inputs = load_inputs(out, model=True)
    (ref,) = inputs.references
    assert ref.label == "contact model" and "t_c = 1 s" in ref.note
    good = rms(write_compare_report(tmp_path / "model.html", inputs)["contact model"])
    for quantity, bound in NOISE_BOUND.items():
        assert good[quantity] < bound, (quantity, good[quantity])
    fits_json(out, beta0_deg=-20.0)
    bad = rms(
        write_compare_report(tmp_path / "bad.html", load_inputs(out, model=True))["contact model"]
    )
    for quantity in ("theta", "phi1", "r1 - r2"):
        assert bad[quantity] > 4 * NOISE_BOUND[quantity], (quantity, bad)
    fits_json(out, status="at bound: xi_L")
    with pytest.raises(ValueError, match="not converged"):
        load_inputs(out, model=True)


@pytest.mark.slow
def test_rows_without_y_are_counted_and_the_plane_comes_from_the_rows_with_y(tracked, tmp_path):
    # a DEPTH row (no top view at that frame: y NaN) used to make the plane's direction
    # NaN and refuse --model; now the direction comes from the rows with y, and r1 − r2
    # leaves that row out and the report says so
    out = model_folder(tracked, tmp_path / "out")
    pair = read_table(out / "pair.csv")
    before = load_inputs(out, model=True)
    truth = before.references[0]
    rows_before = write_compare_report(tmp_path / "before.html", before)["contact model"]
    t_ref = truth.table["t"]
    inside = np.flatnonzero(
        np.isfinite(pair["y1"]) & (pair["t"] > t_ref.iloc[0]) & (pair["t"] < t_ref.iloc[-1])
    )
    mid = int(inside[inside.size // 2])  # a row with y, in the middle of the contact
    pair.loc[mid, ["y1", "y2"]] = np.nan
    pair.loc[mid, "quality"] = int(Quality.DEPTH)
    write_csv(out / "pair.csv", pair)
    inputs = load_inputs(out, model=True)
    (ref,) = inputs.references
    assert "mean horizontal r2 − r1" in ref.note
    # one row in 385 moves the mean direction by well under 1e-3 rad, so the model's
    # table is the same to 1e-9 m (a 6 mm sphere: 1e-3 rad would be 6 µm)
    for col in ("x1", "y1", "z1"):
        assert np.allclose(ref.table[col], truth.table[col], atol=1e-9, rtol=0)
    report = tmp_path / "depth.html"
    stats = write_compare_report(report, inputs)["contact model"]

    def rows(table):
        return dict(zip(table["quantity"], table["rows"], strict=True))

    assert rows(stats)["r1 - r2"] == rows(rows_before)["r1 - r2"] - 1
    assert rows(stats)["theta"] == rows(rows_before)["theta"]  # θ is still measured there

    def no_y(page: Path) -> int:  # the report's count of rows left out of r1 − r2
        found = re.search(
            r"(\d+) of \d+ compared rows have no y \(no top view: DEPTH\)", page.read_text()
        )
        return int(found.group(1)) if found else 0

    assert no_y(report) == no_y(tmp_path / "before.html") + 1
    # a side-only folder (no y anywhere): the side view's plane, +x, is stated
    pair.loc[:, ["y1", "y2"]] = np.nan
    pair["quality"] = pair["quality"] | int(Quality.DEPTH)
    write_csv(out / "pair.csv", pair)
    (ref,) = load_inputs(out, model=True).references
    assert "along +x" in ref.note and np.all(ref.table["y1"] == 0)


def test_the_model_clock_is_aligned_on_the_contact_rows_only():
    # a model running 0.2 → 1.4 rad in T = 0..12, on a clock of 0.5 s per unit, in contact
    # from t_c = 3 s; before it 300 approach rows (ξ > contact_xi) sweep the same θ range
    # at other instants.  A median over every row in the θ range is theirs (t ≈ 0.4 s)
    path = pd.DataFrame({"theta": np.linspace(0.2, 1.4, 50), "T": np.linspace(0, 12, 50)})
    approach_theta = np.linspace(0.25, 1.35, 300)
    contact_T = np.linspace(0, 12, 40)
    theta = np.concatenate([approach_theta, np.interp(contact_T, path["T"], path["theta"])])
    t = np.concatenate([np.linspace(0.0, 2.9, 300), 3.0 + 0.5 * contact_T])
    xi = np.concatenate([np.full(300, 0.5), np.full(40, 0.01)])
    zero = np.zeros(t.size)
    pair = pd.DataFrame(
        {
            "t": t,
            "theta": theta,
            "xi": xi,
            "phi1": zero,
            "phi2": zero,
            "quality": np.zeros(t.size, dtype=np.int64),
        }
    )
    # exact data: the aligned instant is exact to round-off
    assert contact_time(pair, path, 0.5, contact_xi=0.065) == pytest.approx(3.0, abs=1e-9)


def test_fits_json_problems_name_the_file_and_the_key(tracked, tmp_path):
    out = model_folder(tracked, tmp_path / "out")
    fits_json(out, drop="c2_deg")
    with pytest.raises(ValueError, match=r"fits\.json: fit \(b\)'s estimates lack 'c2_deg'"):
        load_inputs(out, model=True)
    fits_json(out, xi_S=0.7)  # validated as fit.toml's [contact] is
    with pytest.raises(ValueError, match=r"fits\.json: settings \[contact\]: xi_S = 0.7"):
        load_inputs(out, model=True)


def test_requests_are_refused_before_the_model_runs(tracked, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("pair.csv", "track.json"):  # no fits.json: loading would fail
        shutil.copy(tracked / name, out / name)
    report = tmp_path / "exists.html"
    report.write_text("kept")
    cases = [
        (["-o", str(report), "--model"], "exists"),
        (["--model", "--time-offset", "0.5"], "shifts a simulation (SIM) only"),
    ]
    for argv, message in cases:
        assert main(["compare", str(out), *argv]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and "no fit results" not in err, (argv, err)
    assert report.read_text() == "kept"


def test_no_overlap_blames_the_offset_only_for_a_simulation():
    pair = pd.DataFrame({"t": [10.0, 11.0]})
    ref = pd.DataFrame({"t": [0.0, 1.0]})
    with pytest.raises(ValueError, match="--time-offset"):
        overlap(pair, ref)
    with pytest.raises(ValueError, match="aligned with the track by θ") as err:
        overlap(pair, ref, label="contact model")
    assert "--time-offset" not in str(err.value)


def test_the_report_names_the_experiment_not_the_folder_it_was_written_in(tracked, tmp_path):
    """The pipeline writes into a temporary folder that is renamed when the step ends: the
    title, the text and the provenance name the experiment folder and its pair table."""
    partial = tmp_path / ".sedtrack-partial-x1y2"
    partial.mkdir()
    shutil.copy(tracked / "pair.csv", partial / "pair.csv")
    inputs = load_inputs(SAMPLE, SAMPLE, partial / "pair.csv")
    write_compare_report(partial / COMPARE_REPORT, inputs)
    page = (partial / COMPARE_REPORT).read_text(encoding="utf-8")
    title = re.search(r"<title>(.*?)</title>", page).group(1)
    assert title.startswith(f"{SAMPLE.name}:")
    assert f"{SAMPLE.name}/pair.csv" in page
    assert "sedtrack-partial" not in page
